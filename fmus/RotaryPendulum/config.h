/*
 * config.h - RotaryPendulum: the rotational inverted pendulum of [P97] Sec. II, model (3)
 * (models.md A.2) or the Furuta rig with its tip-load disturbances (models.md A.10-A.12).
 * Equations and their derivation: docs/plants/rotary_pendulum.md.
 */
#ifndef ROTARY_PENDULUM_CONFIG_H
#define ROTARY_PENDULUM_CONFIG_H

#include <stdint.h>

#include "prng.h"

/* x[0] alpha = pend_angle (rad, 0 upright), x[1] its rate, x[2] theta = base_angle (rad),
 * x[3] its rate, x[4] q = tip_offset (m, the moving tip mass), x[5] its rate. */
#define N_STATES 6

/* Model (3)'s six constants (models.md A.2). */
typedef struct {
    double a1, a2, a3, a4, b1, b2;
} Model3Coefficients;

/* The rig's constants, tip load included (models.md A.12; see model.c, rig_coefficients). */
typedef struct {
    double arm_inertia, Jp, ml, ml_r, m_m, mm_r, mm_L, r, r2, L, L2, C, g, b0;
    double motor_gain, k_a, emf, coulomb;
    int32_t disturbance;
    double spring, damper, stop;                  /* water */
    double wc2, filter_damping, wobble_variance_h; /* bolts' wobble filter */
    double impact_rate, impact_dv;                /* bolts' impacts */
} RigCoefficients;

typedef struct {
    Model3Coefficients k3;
    RigCoefficients rig;
    Prng prng;            /* the bolts' random draws */
    int32_t seeded_with;  /* the `seed` the PRNG was last seeded from */
    double drive;         /* the bolts' held wobble drive of the current substep (m) */
    uint32_t impacts;     /* bolt impacts so far */
    uint32_t stop_hits;   /* water's hits on its end stop so far */
} ModelExtra;

#endif

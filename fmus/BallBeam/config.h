/*
 * config.h - BallBeam: the ball and beam of [P97] Sec. IV, eq. (26), with the dc motor of
 * models.md C.2 and its current-limited servo PID (C.3) inside the plant.
 *
 * State: x[0] ball position x1 (photodiode units from the left end), x[1] ball velocity x2
 * (units/s), x[2] motor-shaft angle phi = gear_ratio * theta (rad), x[3] motor-shaft rate
 * (rad/s), x[4] PID integrator (integral of the shaft error, rad s).
 */
#ifndef BALL_BEAM_CONFIG_H
#define BALL_BEAM_CONFIG_H

#define N_STATES 5

/* Photodiode pitch: one unit of eq. (26) in metres (0.75 in). [seed] (models.md C.1) */
#define DIODE_PITCH_M 0.01905

/* No non-ODE state; the anti-windup gain K_aw of the fixed servo gains, computed once at
 * initialization (model_initialize) instead of in every derivative evaluation. */
typedef struct {
    double k_aw; /* antiwindup_gain(K_P, K_I, K_D) (A/rad) */
} ModelExtra;

#endif

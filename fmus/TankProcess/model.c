/*
 * model.c - TankProcess: the fill tank of [P97] Sec. III, eqs. (24)-(25) (models.md B.1-B.2).
 *
 * The twin of plant_emulators/models/tank_process.py: the same functions with the same
 * expressions in the same order, so that both back ends agree to rounding.
 *
 *   dV/dt = f(u) - d(V) - w                                        (24)
 *   f(u)  = k1 (min(u, 10) - delta1) if u > delta1; -q2 if u < -delta2; else 0   (25)
 *   d(V)  = k3 (u3 - delta3) if u3 > delta3, else 0;  u3 = u3_offset + u3_gain V
 *
 * with d only while P3 runs (pump_degraded = 1), and 0 <= V <= 10 gal: an empty tank is not
 * drained further, a full one overflows.
 */
#include <math.h>

#include "framework.h"

/* f(u) of eq. (25): the combined flow of the dc fill pump P1 and the on/off ac pump P2 (gal/s). */
static double pump_flow(double u_V, double delta1, double k1, double delta2, double q2) {
    if (u_V > delta1) {
        const double u_sat_V = u_V < PUMP_SATURATION_V ? u_V : PUMP_SATURATION_V;
        return k1 * (u_sat_V - delta1);
    }
    if (u_V < -delta2) return -q2;
    return 0.0;
}

/* d(V) of eq. (24): the outflow of the disturbance pump P3 at u3 = u3_offset + u3_gain V (gal/s). */
static double disturbance_flow(double volume_gal, double delta3, double k3, double u3_offset,
                               double u3_gain) {
    const double u3_V = u3_offset + u3_gain * volume_gal;
    if (u3_V > delta3) return k3 * (u3_V - delta3);
    return 0.0;
}

/* dV/dt bounded by the walls: no drain below empty, overflow above full (models.md B.1). */
static double volume_rate(double volume_gal, double net_flow) {
    if (volume_gal <= 0.0 && net_flow < 0.0) return 0.0;
    if (volume_gal >= TANK_CAPACITY_GAL && net_flow > 0.0) return 0.0;
    return net_flow;
}

Status model_validate(ModelInstance *m) {
    /* Signs and ranges of the table's bounds are checked by the framework. */
    if (!(m->v.delta1 < PUMP_SATURATION_V)) {
        logError(m, "TankProcess: parameter delta1 = %.17g V must be below the pump's saturation "
                    "voltage %.17g V", m->v.delta1, PUMP_SATURATION_V);
        return Error;
    }
    return OK;
}

void model_initialize(ModelInstance *m) {
    m->x[0] = m->v.volume_0;
}

void model_parameters_changed(ModelInstance *m) {
    (void)m; /* nothing depends on the tunable parameters beyond their values */
}

void model_begin_substep(ModelInstance *m, double t, double h) {
    (void)m; (void)t; (void)h;
}

void model_derivatives(ModelInstance *m, double t, const double x[], double dx[]) {
    const Variables *p = &m->v;
    const double volume_gal = x[0];
    const double f_in = pump_flow(p->voltage, p->delta1, p->k1, p->delta2, p->q2);
    double d_out = 0.0;
    double net_flow;
    (void)t;
    if (p->pump_degraded == 1) {
        d_out = disturbance_flow(volume_gal, p->delta3, p->k3, p->u3_offset, p->u3_gain);
    }
    net_flow = f_in - d_out - p->leak;
    dx[0] = volume_rate(volume_gal, net_flow);
}

void model_end_substep(ModelInstance *m, double t, double h) {
    (void)t; (void)h;
    if (m->x[0] < 0.0) {
        m->x[0] = 0.0;
    } else if (m->x[0] > TANK_CAPACITY_GAL) {
        m->x[0] = TANK_CAPACITY_GAL;
    }
}

void model_update_outputs(ModelInstance *m) {
    m->v.volume = m->x[0];
}

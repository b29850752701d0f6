/*
 * model.c - BallBeam: eq. (26) of [P97] for the ball, the dc motor of models.md C.2 and the
 * current-limited servo PID of C.3 (gains per radian of motor shaft, reference
 * gear_ratio * theta_r, as retuned in C.7).
 *
 * The twin of plant_emulators/models/ball_beam.py: the same functions with the same
 * expressions in the same order, so that both back ends agree to rounding.
 *
 *   x1' = x2,  x2' = a (phi/N + level_offset) - b tanh(x2/eps)          (26), photodiode units
 *   phi' = w,  w' = -c_m w + d_m i_a                                    (C.2), motor shaft
 *   e = N theta_r - phi,  i_u = K_P e + K_I z - K_D w,  i_a = clip(i_u, +-i_max)     (C.3)
 *   z' = e + (i_a - i_u) / K_aw,  K_aw = sqrt(K_I K_D)  (back-calculation, T_t = sqrt(T_i T_d))
 *
 * Inelastic stops (model_end_substep): the beam at +-beam_angle_max, the ball at 0 and
 * beam_length.
 */
#include <math.h>

#include "framework.h"

/* i_a of the servo PID, limited to +-i_max; *i_unlimited receives the PID output (A). */
static double servo_current(double shaft_error_rad, double integral_rad_s, double shaft_rate_rad_s,
                            double K_P, double K_I, double K_D, double i_max, double *i_unlimited) {
    const double i_u = K_P * shaft_error_rad + K_I * integral_rad_s - K_D * shaft_rate_rad_s;
    *i_unlimited = i_u;
    if (i_u > i_max) return i_max;
    if (i_u < -i_max) return -i_max;
    return i_u;
}

/* K_aw = K_I T_t with T_t = sqrt(T_i T_d) = sqrt(K_D / K_I); T_t = T_i without a D term (A/rad). */
static double antiwindup_gain(double K_P, double K_I, double K_D) {
    if (K_D > 0.0) return sqrt(K_I * K_D);
    return K_P;
}

/* z' with back-calculation anti-windup: e + (i_a - i_u) / K_aw. */
static double integrator_rate(double shaft_error_rad, double i_a, double i_unlimited, double K_aw) {
    return shaft_error_rad + (i_a - i_unlimited) / K_aw;
}

/* Eq. (26): x2' = a (theta + level_offset) - b tanh(x2 / eps), photodiode units. */
static double ball_acceleration(double beam_angle_rad, double ball_velocity, double a, double b,
                                double eps, double level_offset) {
    return a * (beam_angle_rad + level_offset) - b * tanh(ball_velocity / eps);
}

/* Clamp *position to [lower, upper]; at a stop, zero a velocity pointing outwards. */
static void inelastic_stop(double *position, double *velocity, double lower, double upper) {
    if (*position < lower) {
        *position = lower;
        if (*velocity < 0.0) *velocity = 0.0;
    } else if (*position > upper) {
        *position = upper;
        if (*velocity > 0.0) *velocity = 0.0;
    }
}

static Status refuse_non_positive(ModelInstance *m, const char *name, double value) {
    if (value > 0.0) return OK;
    logError(m, "BallBeam: parameter %s = %.17g must be > 0", name, value);
    return Error;
}

Status model_validate(ModelInstance *m) {
    const Variables *p = &m->v;
    /* Signs and the table's bounds are checked by the framework; these must be strictly > 0. */
    if (refuse_non_positive(m, "eps", p->eps) != OK || refuse_non_positive(m, "d_m", p->d_m) != OK ||
        refuse_non_positive(m, "i_max", p->i_max) != OK ||
        refuse_non_positive(m, "beam_angle_max", p->beam_angle_max) != OK ||
        refuse_non_positive(m, "beam_length", p->beam_length) != OK ||
        refuse_non_positive(m, "gear_ratio", p->gear_ratio) != OK) {
        return Error;
    }
    if (!(0.0 <= p->ball_position_0 && p->ball_position_0 <= p->beam_length)) {
        logError(m, "BallBeam: parameter ball_position_0 = %.17g m is off the beam [0, beam_length = %.17g]",
                 p->ball_position_0, p->beam_length);
        return Error;
    }
    if (!(antiwindup_gain(p->K_P, p->K_I, p->K_D) > 0.0)) {
        logError(m, "BallBeam: parameters K_P = %.17g, K_D = %.17g: a pure integral servo (K_P = K_D = 0) "
                    "cannot hold the beam and leaves the anti-windup gain undefined", p->K_P, p->K_D);
        return Error;
    }
    if (!(fabs(p->beam_angle_0) <= p->beam_angle_max)) {
        logError(m, "BallBeam: parameter beam_angle_0 = %.17g rad is beyond the stops +-beam_angle_max = %.17g",
                 p->beam_angle_0, p->beam_angle_max);
        return Error;
    }
    return OK;
}

void model_initialize(ModelInstance *m) {
    const Variables *p = &m->v;
    m->x[0] = p->ball_position_0 / DIODE_PITCH_M;
    m->x[1] = p->ball_velocity_0 / DIODE_PITCH_M;
    m->x[2] = p->beam_angle_0 * p->gear_ratio;
    m->x[3] = p->beam_rate_0 * p->gear_ratio;
    m->x[4] = 0.0;
    m->extra.k_aw = antiwindup_gain(p->K_P, p->K_I, p->K_D); /* K_P, K_I, K_D are fixed */
}

void model_parameters_changed(ModelInstance *m) {
    (void)m; /* nothing depends on the tunable parameters beyond their values */
}

void model_begin_substep(ModelInstance *m, double t, double h) {
    (void)m; (void)t; (void)h;
}

void model_derivatives(ModelInstance *m, double t, const double x[], double dx[]) {
    const Variables *p = &m->v;
    const double beam_angle_rad = x[2] / p->gear_ratio;
    const double shaft_error_rad = p->gear_ratio * p->beam_angle_ref - x[2];
    double i_unlimited;
    const double i_a = servo_current(shaft_error_rad, x[4], x[3], p->K_P, p->K_I, p->K_D, p->i_max,
                                     &i_unlimited);
    (void)t;
    dx[0] = x[1];
    dx[1] = ball_acceleration(beam_angle_rad, x[1], p->a, p->b, p->eps, p->level_offset);
    dx[2] = x[3];
    dx[3] = -p->c_m * x[3] + p->d_m * i_a;
    dx[4] = integrator_rate(shaft_error_rad, i_a, i_unlimited, m->extra.k_aw);
}

void model_end_substep(ModelInstance *m, double t, double h) {
    const double shaft_max_rad = m->v.gear_ratio * m->v.beam_angle_max;
    (void)t; (void)h;
    inelastic_stop(&m->x[2], &m->x[3], -shaft_max_rad, shaft_max_rad);
    inelastic_stop(&m->x[0], &m->x[1], 0.0, m->v.beam_length / DIODE_PITCH_M);
}

void model_update_outputs(ModelInstance *m) {
    const double n = m->v.gear_ratio;
    m->v.ball_position = m->x[0] * DIODE_PITCH_M;
    m->v.ball_velocity = m->x[1] * DIODE_PITCH_M;
    m->v.beam_angle = m->x[2] / n;
    m->v.beam_rate = m->x[3] / n;
}

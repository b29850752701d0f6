/*
 * model.c - the cart-pole of Hamdy (2013), eq. (45) [H13], models.md D.1, with the cart's
 * own equation of motion added (docs/plants/cart_pole.md).
 *
 * Pole (eq. (45) of [H13], as printed; x1 = pole_angle, x2 = pole_rate, u = force):
 *   x1' = x2
 *   x2' = [g sin x1 - m l x2^2 cos x1 sin x1/(m_c+m)] / [l (4/3 - m cos^2 x1/(m_c+m))]
 *         + [cos x1/(m_c+m)] / [l (4/3 - m cos^2 x1/(m_c+m))] u
 * Cart (Lagrange's equation of the cart coordinate, with the angle convention that (45)
 * implies for a force positive towards +x: the pole's centre of mass is at x - l sin x1,
 * i.e. x1 > 0 when the pole leans towards -x):
 *   x'' = (u - m l (x1'^2 sin x1 - x1'' cos x1)) / (m_c + m)
 *
 * The Python emulator (plant_emulators/models/cart_pole.py) evaluates the same expressions
 * in the same order, so the two agree to rounding.
 */
#include <math.h>

#include "framework.h"

enum { POLE_ANGLE = 0, POLE_RATE = 1, CART_POSITION = 2, CART_VELOCITY = 3 };

static Status require_positive(ModelInstance *m, const char *name, double value, const char *what) {
    if (value > 0.0) return OK;
    logError(m, "CartPole: %s = %.17g must be > 0 (%s)", name, value, what);
    return Error;
}

/* m_c, m, l > 0 (a zero or negative mass or length has no physical meaning), g >= 0. */
Status model_validate(ModelInstance *m) {
    if (require_positive(m, "m_c", m->v.m_c, "cart mass, kg") != OK) return Error;
    if (require_positive(m, "m", m->v.m, "pole mass, kg") != OK) return Error;
    if (require_positive(m, "l", m->v.l, "pole half-length, m") != OK) return Error;
    if (!(m->v.g >= 0.0)) {
        logError(m, "CartPole: g = %.17g must be >= 0 (gravitational acceleration, m/s2)", m->v.g);
        return Error;
    }
    return OK;
}

void model_initialize(ModelInstance *m) {
    m->x[POLE_ANGLE] = m->v.pole_angle_0;
    m->x[POLE_RATE] = m->v.pole_rate_0;
    m->x[CART_POSITION] = m->v.cart_position_0;
    m->x[CART_VELOCITY] = m->v.cart_velocity_0;
}

void model_parameters_changed(ModelInstance *m) {
    (void)m; /* nothing depends on the tunable parameters beyond their values */
}

void model_begin_substep(ModelInstance *m, double t, double h) {
    (void)m, (void)t, (void)h;
}

/* Eq. (45) of [H13] for the pole, then the cart's equation (see the header comment). */
void model_derivatives(ModelInstance *m, double t, const double x[], double dx[]) {
    const double u = m->v.force;
    const double m_c = m->v.m_c, m_p = m->v.m, l = m->v.l, g = m->v.g;
    const double total_mass = m_c + m_p;
    const double sin_x1 = sin(x[POLE_ANGLE]);
    const double cos_x1 = cos(x[POLE_ANGLE]);
    const double x2 = x[POLE_RATE];
    const double denominator = l * (4.0 / 3.0 - m_p * cos_x1 * cos_x1 / total_mass);
    const double pole_acc = (g * sin_x1 - m_p * l * x2 * x2 * cos_x1 * sin_x1 / total_mass) / denominator
                            + (cos_x1 / total_mass) / denominator * u;
    const double cart_acc = (u - m_p * l * (x2 * x2 * sin_x1 - pole_acc * cos_x1)) / total_mass;
    (void)t;
    dx[POLE_ANGLE] = x2;
    dx[POLE_RATE] = pole_acc;
    dx[CART_POSITION] = x[CART_VELOCITY];
    dx[CART_VELOCITY] = cart_acc;
}

void model_end_substep(ModelInstance *m, double t, double h) {
    (void)m, (void)t, (void)h;
}

void model_update_outputs(ModelInstance *m) {
    m->v.pole_angle = m->x[POLE_ANGLE];
    m->v.pole_rate = m->x[POLE_RATE];
    m->v.cart_position = m->x[CART_POSITION];
    m->v.cart_velocity = m->x[CART_VELOCITY];
}

/*
 * model.c - the rotational inverted pendulum of [P97] Sec. II (docs/plants/rotary_pendulum.md).
 *
 * model = 1: state form (3) of [P97] (models.md A.2)
 *   x1' = x2,  x2' = -a1 x2 + a2 sin x1 + s(x1) (a3 x4 - a4 u),  x3' = x4,  x4' = -b1 x4 + b2 u
 *   s(x1) = +1 if cos x1 >= 0 else -1.
 * model = 2: the Furuta rig of models.md A.12 with a DC motor, viscous (and optional Coulomb)
 *   friction and a tip load (bolts: prescribed seeded motion q(t); water: a slosh mode in q),
 *   Lagrange's equations M(alpha, q) [theta'', alpha'', q''] = f (see rig_derivatives).
 *
 * The Python emulator (plant_emulators/models/rotary_pendulum.py) evaluates the same
 * expressions in the same order, so the two agree to rounding.
 */
#include <math.h>

#include "framework.h"
#include "prng.h"

enum { ALPHA = 0, ALPHA_RATE = 1, THETA = 2, THETA_RATE = 3, Q = 4, Q_RATE = 5 };
enum { MODEL3 = 1, RIG = 2 };
enum { NO_DISTURBANCE = 0, BOLTS = 1, WATER = 2 };

#define TWO_PI 6.283185307179586
/* Velocity scale of the smoothed Coulomb friction tanh(theta_rate / 0.05) (rad/s). [proposed] (models.md A.12) */
#define COULOMB_RATE_SCALE 0.05
/* Damping ratio of the 2nd-order Butterworth filter that shapes the bolts' wobble. [proposed] */
#define BOLT_FILTER_DAMPING 0.7071067811865476

static const char *DISTURBANCE_NAMES[] = {"none", "bolts", "water"};

/* ---- parameters ---------------------------------------------------------------------------- */

static Status require_positive(ModelInstance *m, const char *name, double value, const char *what) {
    if (value > 0.0) return OK;
    logError(m, "RotaryPendulum: parameter %s (%s) = %.17g must be > 0", name, what, value);
    return Error;
}

static Status validate_model3(ModelInstance *m) {
    const Variables *v = &m->v;
    if (require_positive(m, "J", v->J, "pendulum inertia") != OK) return Error;
    if (require_positive(m, "tau", v->tau, "motor time constant") != OK) return Error;
    if (v->disturbance != NO_DISTURBANCE) {
        logError(m, "RotaryPendulum: disturbance = %d (%s) acts on the rig only; model = 1 (the "
                 "paper's model (3)) has no tip load: set model = 2", (int)v->disturbance,
                 DISTURBANCE_NAMES[v->disturbance]);
        return Error;
    }
    return OK;
}

static Status validate_rig(ModelInstance *m) {
    const Variables *v = &m->v;
    if (require_positive(m, "Jp0", v->Jp0, "pendulum inertia") != OK) return Error;
    if (require_positive(m, "L", v->L, "tip distance") != OK) return Error;
    if (require_positive(m, "J0", v->J0, "arm inertia") != OK) return Error;
    if (require_positive(m, "r", v->r, "arm radius") != OK) return Error;
    if (require_positive(m, "R_m", v->R_m, "armature resistance") != OK) return Error;
    if (require_positive(m, "N", v->N, "gear ratio") != OK) return Error;
    if (require_positive(m, "slosh_freq", v->slosh_freq, "slosh frequency") != OK) return Error;
    if (require_positive(m, "slosh_stop", v->slosh_stop, "slosh end stop") != OK) return Error;
    if (require_positive(m, "bolt_wobble_cutoff", v->bolt_wobble_cutoff, "bolt wobble cutoff") != OK) return Error;
    if (v->Jp0 < v->m_p * v->l_p * v->l_p) {
        logError(m, "RotaryPendulum: parameter Jp0 = %.17g kg m^2 is below m_p l_p^2 = %.17g (a "
                 "pendulum's inertia about its pivot cannot be less: parallel-axis theorem)",
                 v->Jp0, v->m_p * v->l_p * v->l_p);
        return Error;
    }
    return OK;
}

/* Masses, lengths, inertias, time constant, resistance, gear ratio, the disturbance's
 * frequencies and stop > 0; Jp0 >= m_p l_p^2; disturbances on the rig only. The table's
 * bounds (min/max) and finiteness are checked by the framework when a value is set. */
Status model_validate(ModelInstance *m) {
    if (require_positive(m, "m_p", m->v.m_p, "pendulum mass") != OK) return Error;
    if (require_positive(m, "l_p", m->v.l_p, "pendulum CoM distance") != OK) return Error;
    return m->v.model == MODEL3 ? validate_model3(m) : validate_rig(m);
}

/* Model (3)'s constants (models.md A.2). */
static void model3_coefficients(const Variables *p, Model3Coefficients *k) {
    const double J = p->J, tau = p->tau;
    k->a1 = p->C / J;
    k->a2 = p->m_p * p->g * p->l_p / J;
    k->a3 = p->K / (J * tau);
    k->a4 = p->K * p->K_m / (J * tau);
    k->b1 = 1.0 / tau;
    k->b2 = p->K_m / tau;
}

/* The rig's constants (models.md A.12): tip load m_t split into m_m (moving) and m_r (rigid)
 * at L; arm_inertia = J0 + (m_p + m_r) r^2, ml = m_p l_p + m_r L, Jp = Jp0 + m_r L^2;
 * tau_m = motor_gain (k_a u - emf theta') with motor_gain = N K_t / R_m, emf = N K_b; water:
 * k_s = m_m w^2, c_s = 2 zeta m_m w; bolts: q'' = wc^2 (drive - q) - 2 zeta_f wc q'. */
static void rig_coefficients(const Variables *p, RigCoefficients *k) {
    const int32_t disturbance = p->disturbance;
    const double m_t = disturbance != NO_DISTURBANCE ? p->tip_mass : 0.0;
    const double m_m = p->tip_moving_fraction * m_t;
    const double m_r = m_t - m_m;
    const double r = p->r, L = p->L;
    const double ml = p->m_p * p->l_p + m_r * L;
    const double slosh_w = TWO_PI * p->slosh_freq;
    const double wc = TWO_PI * p->bolt_wobble_cutoff;
    const double rms = p->bolt_wobble_rms;
    k->arm_inertia = p->J0 + (p->m_p + m_r) * r * r;
    k->Jp = p->Jp0 + m_r * L * L;
    k->ml = ml;
    k->ml_r = ml * r;
    k->m_m = m_m;
    k->mm_r = m_m * r;
    k->mm_L = m_m * L;
    k->r = r;
    k->r2 = r * r;
    k->L = L;
    k->L2 = L * L;
    k->C = p->C;
    k->g = p->g;
    k->b0 = p->b0;
    k->motor_gain = p->N * p->K_t / p->R_m;
    k->k_a = p->k_a;
    k->emf = p->N * p->K_b;
    k->coulomb = p->coulomb_friction;
    k->disturbance = disturbance;
    k->spring = m_m * slosh_w * slosh_w;
    k->damper = 2.0 * p->slosh_damping * m_m * slosh_w;
    k->stop = p->slosh_stop;
    k->wc2 = wc * wc;
    k->filter_damping = 2.0 * BOLT_FILTER_DAMPING * wc;
    k->wobble_variance_h = 4.0 * BOLT_FILTER_DAMPING * rms * rms / wc;
    k->impact_rate = p->bolt_impact_rate;
    k->impact_dv = p->bolt_impact_dv;
}

/* The constants from the current parameters (at initialization and after a tuning). */
static void update_coefficients(ModelInstance *m) {
    if (m->v.model == MODEL3) {
        model3_coefficients(&m->v, &m->extra.k3);
    } else {
        rig_coefficients(&m->v, &m->extra.rig);
    }
}

/* x[] from the *_0 parameters (A.3: hanging at rest by default); seed the PRNG. The framework
 * has zeroed m->extra (drive, impacts, stop_hits) just before. */
void model_initialize(ModelInstance *m) {
    const Variables *v = &m->v;
    m->x[ALPHA] = v->pend_angle_0;
    m->x[ALPHA_RATE] = v->pend_rate_0;
    m->x[THETA] = v->base_angle_0;
    m->x[THETA_RATE] = v->base_rate_0;
    m->x[Q] = 0.0;
    m->x[Q_RATE] = 0.0;
    if (v->model == RIG && v->disturbance != NO_DISTURBANCE) m->x[Q] = v->tip_offset_0;
    prng_seed(&m->extra.prng, v->seed);
    m->extra.seeded_with = v->seed;
    update_coefficients(m);
}

/* ---- the equations ------------------------------------------------------------------------- */

static void solve_sym2(double a11, double a12, double a22, double b1, double b2, double *y1, double *y2) {
    const double det = a11 * a22 - a12 * a12;
    *y1 = (a22 * b1 - a12 * b2) / det;
    *y2 = (a11 * b2 - a12 * b1) / det;
}

/* The symmetric 3x3 system A y = b, with the adjugate (cofactors) of A. */
static void solve_sym3(double a11, double a12, double a13, double a22, double a23, double a33,
                       double b1, double b2, double b3, double *y1, double *y2, double *y3) {
    const double c11 = a22 * a33 - a23 * a23;
    const double c12 = a13 * a23 - a12 * a33;
    const double c13 = a12 * a23 - a13 * a22;
    const double c22 = a11 * a33 - a13 * a13;
    const double c23 = a12 * a13 - a11 * a23;
    const double c33 = a11 * a22 - a12 * a12;
    const double det = a11 * c11 + a12 * c12 + a13 * c13;
    *y1 = (c11 * b1 + c12 * b2 + c13 * b3) / det;
    *y2 = (c12 * b1 + c22 * b2 + c23 * b3) / det;
    *y3 = (c13 * b1 + c23 * b2 + c33 * b3) / det;
}

/* State form (3) of [P97] (models.md A.2); q and q' stay 0. */
static void model3_derivatives(const Model3Coefficients *k, double u, const double x[], double dx[]) {
    const double x1 = x[ALPHA], x2 = x[ALPHA_RATE], x4 = x[THETA_RATE];
    const double sign = cos(x1) >= 0.0 ? 1.0 : -1.0;
    dx[ALPHA] = x2;
    dx[ALPHA_RATE] = -k->a1 * x2 + k->a2 * sin(x1) + sign * (k->a3 * x4 - k->a4 * u);
    dx[THETA] = x4;
    dx[THETA_RATE] = -k->b1 * x4 + k->b2 * u;
    dx[Q] = 0.0;
    dx[Q_RATE] = 0.0;
}

/* The configuration terms of the rig's mass matrix (models.md A.12) at alpha and the tip
 * offset q: s = sin alpha, c = cos alpha, P = L s + q c, Z = L c - q s,
 *   M11 = J_a + Jp s^2 + m_m (r^2 + P^2), M12 = ml r c + m_m r Z, M22 = Jp + m_m (L^2 + q^2),
 *   M13 = m_m r c (M23 = m_m L and M33 = m_m are constants).
 * Shared by the equations of motion and the impulsive velocity jump. */
typedef struct {
    double s, c, P, Z, M11, M12, M22, M13;
} RigMass;

static void rig_mass(const RigCoefficients *k, double alpha, double q, RigMass *M) {
    const double s = sin(alpha);
    const double c = cos(alpha);
    const double m_m = k->m_m;
    M->s = s;
    M->c = c;
    M->P = k->L * s + q * c;
    M->Z = k->L * c - q * s;
    M->M11 = k->arm_inertia + k->Jp * s * s + m_m * (k->r2 + M->P * M->P);
    M->M12 = k->ml_r * c + k->mm_r * M->Z;
    M->M22 = k->Jp + m_m * (k->L2 + q * q);
    M->M13 = k->mm_r * c;
}

/* Lagrange's equations of the rig with a moving tip mass (models.md A.12). With s = sin alpha,
 * c = cos alpha, P = L s + q c, Z = L c - q s, G = Jp s c + m_m P Z, H = ml s + m_m P:
 *   M11 = J_a + Jp s^2 + m_m (r^2 + P^2), M12 = ml r c + m_m r Z, M22 = Jp + m_m (L^2 + q^2),
 *   M13 = m_m r c, M23 = m_m L, M33 = m_m;
 *   f1 = tau_m - b0 theta' - tau_c tanh(theta'/0.05)
 *        - (2 G theta' alpha' + 2 m_m P c theta' q' - r alpha'^2 H - 2 m_m r s alpha' q'),
 *   f2 = -C alpha' + G theta'^2 - 2 m_m q alpha' q' + g H,
 *   f3 = -k_s q - c_s q' + m_m (P c theta'^2 + q alpha'^2) + m_m g s   (water).
 * Water solves M [theta'', alpha'', q''] = f; bolts prescribe q'' and solve the first two rows;
 * without a disturbance m_m = 0 and q stays 0. */
static void rig_derivatives(const RigCoefficients *k, double u, const double x[], double drive, double dx[]) {
    const double alpha = x[ALPHA], alpha_rate = x[ALPHA_RATE], theta_rate = x[THETA_RATE];
    const double q = x[Q], q_rate = x[Q_RATE];
    RigMass M;
    rig_mass(k, alpha, q, &M);
    const double s = M.s, c = M.c, P = M.P, Z = M.Z;
    const double M11 = M.M11, M12 = M.M12, M22 = M.M22, M13 = M.M13;
    const double m_m = k->m_m;
    const double M23 = k->mm_L;
    const double G = k->Jp * s * c + m_m * P * Z;
    const double H = k->ml * s + m_m * P;
    double torque = k->motor_gain * (k->k_a * u - k->emf * theta_rate) - k->b0 * theta_rate;
    double f1, f2, theta_acc, alpha_acc, q_acc;
    if (k->coulomb != 0.0) torque = torque - k->coulomb * tanh(theta_rate / COULOMB_RATE_SCALE);
    f1 = torque - (2.0 * G * theta_rate * alpha_rate
                   + 2.0 * m_m * P * c * theta_rate * q_rate
                   - k->r * alpha_rate * alpha_rate * H
                   - 2.0 * k->mm_r * s * alpha_rate * q_rate);
    f2 = -k->C * alpha_rate + G * theta_rate * theta_rate - 2.0 * m_m * q * alpha_rate * q_rate + k->g * H;
    if (k->disturbance == WATER && m_m > 0.0) {
        const double f3 = -k->spring * q - k->damper * q_rate
                          + m_m * (P * c * theta_rate * theta_rate + q * alpha_rate * alpha_rate) + m_m * k->g * s;
        solve_sym3(M11, M12, M13, M22, M23, m_m, f1, f2, f3, &theta_acc, &alpha_acc, &q_acc);
    } else if (k->disturbance == BOLTS) {
        q_acc = k->wc2 * (drive - q) - k->filter_damping * q_rate;
        solve_sym2(M11, M12, M22, f1 - M13 * q_acc, f2 - M23 * q_acc, &theta_acc, &alpha_acc);
    } else {
        q_acc = 0.0;
        solve_sym2(M11, M12, M22, f1, f2, &theta_acc, &alpha_acc);
    }
    dx[ALPHA] = alpha_rate;
    dx[ALPHA_RATE] = alpha_acc;
    dx[THETA] = theta_rate;
    dx[THETA_RATE] = theta_acc;
    dx[Q] = q_rate;
    dx[Q_RATE] = q_acc;
}

void model_derivatives(ModelInstance *m, double t, const double x[], double dx[]) {
    (void)t;
    if (m->v.model == MODEL3) {
        model3_derivatives(&m->extra.k3, m->v.voltage, x, dx);
    } else {
        rig_derivatives(&m->extra.rig, m->v.voltage, x, m->extra.drive, dx);
    }
}

/* ---- substep boundaries: random draws, end stop, impacts ------------------------------------- */

/* Change q' by dq_rate impulsively, conserving p_theta and p_alpha (the impulse acts between
 * the tip mass and its container, on q only):
 *   [M11 M12; M12 M22] [d theta'; d alpha'] = -[M13; M23] dq'. */
static void tip_velocity_jump(const RigCoefficients *k, double x[], double dq_rate) {
    RigMass M;
    double d_theta_rate, d_alpha_rate;
    rig_mass(k, x[ALPHA], x[Q], &M);
    solve_sym2(M.M11, M.M12, M.M22, -M.M13 * dq_rate, -k->mm_L * dq_rate, &d_theta_rate, &d_alpha_rate);
    x[ALPHA_RATE] = x[ALPHA_RATE] + d_alpha_rate;
    x[THETA_RATE] = x[THETA_RATE] + d_theta_rate;
    x[Q_RATE] = x[Q_RATE] + dq_rate;
}

/* Tunable parameters were set during a run: reseed if `seed` changed; recompute the constants. */
void model_parameters_changed(ModelInstance *m) {
    if (m->v.seed != m->extra.seeded_with) {
        prng_seed(&m->extra.prng, m->v.seed);
        m->extra.seeded_with = m->v.seed;
    }
    update_coefficients(m);
}

/* Bolts: draw the held wobble drive sqrt(4 zeta rms^2 / (wc h)) N(0, 1) of this substep. */
void model_begin_substep(ModelInstance *m, double t, double h) {
    (void)t;
    if (m->v.model == RIG && m->extra.rig.disturbance == BOLTS) {
        m->extra.drive = sqrt(m->extra.rig.wobble_variance_h / h) * prng_normal(&m->extra.prng);
    }
}

/* Water: past the stop, q is put back on it and q' stopped (a perfectly inelastic hit). */
static void end_stop(ModelInstance *m, const RigCoefficients *k) {
    double *x = m->x;
    if (x[Q] > k->stop || x[Q] < -k->stop) {
        x[Q] = x[Q] > 0.0 ? k->stop : -k->stop;
        if (x[Q] * x[Q_RATE] > 0.0) {
            tip_velocity_jump(k, x, -x[Q_RATE]);
            m->extra.stop_hits++;
        }
    }
}

/* Bolts: with probability 1 - exp(-rate h) a jump of q' by +dv (draw < p/2) or -dv. */
static void impact(ModelInstance *m, const RigCoefficients *k, double h) {
    const double chance = 1.0 - exp(-k->impact_rate * h);
    const double draw = prng_uniform(&m->extra.prng);
    if (draw < chance) {
        const double dv = draw < 0.5 * chance ? k->impact_dv : -k->impact_dv;
        tip_velocity_jump(k, m->x, dv);
        m->extra.impacts++;
    }
}

void model_end_substep(ModelInstance *m, double t, double h) {
    const RigCoefficients *k = &m->extra.rig;
    (void)t;
    if (m->v.model != RIG) return;
    if (k->disturbance == WATER && k->m_m > 0.0) {
        end_stop(m, k);
    } else if (k->disturbance == BOLTS) {
        impact(m, k, h);
    }
}

/* pend_angle etc. from x[] (pend_angle not wrapped); the tip mass's q and q' as locals. */
void model_update_outputs(ModelInstance *m) {
    m->v.pend_angle = m->x[ALPHA];
    m->v.pend_rate = m->x[ALPHA_RATE];
    m->v.base_angle = m->x[THETA];
    m->v.base_rate = m->x[THETA_RATE];
    m->v.tip_offset = m->x[Q];
    m->v.tip_offset_rate = m->x[Q_RATE];
}

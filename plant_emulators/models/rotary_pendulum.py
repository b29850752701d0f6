"""The rotational inverted pendulum of [P97] Sec. II in Python: the paper's identified model
(3) (``model = 1``, models.md A.2) and the Furuta rig of models.md A.12 (``model = 2``) with
its tip-load disturbances (A.10-A.12). Equations and derivation: docs/plants/rotary_pendulum.md.

The twin of ``fmus/RotaryPendulum/model.c``: the same functions with the same expressions in
the same order, so that both back ends agree to rounding.

State ``x = [alpha, alpha_rate, theta, theta_rate, q, q_rate]``: pendulum angle x1 (rad, 0
upright), its rate x2, base angle x3, base rate x4, and the tangential offset q (m) of the
moving tip mass with its rate (bolts: a prescribed, seeded motion; water: a slosh mode).
q stays 0 for model (3) and for the rig without a disturbance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from ..plant import PlantError
from ..prng import Xoshiro256
from ..variables import plant_spec
from . import PYTHON_MODELS
from .base import PythonPlant

_sin, _cos, _tanh, _exp, _sqrt = math.sin, math.cos, math.tanh, math.exp, math.sqrt

TWO_PI = 6.283185307179586  # as TWO_PI in model.c
#: Velocity scale of the smoothed Coulomb friction tanh(theta_rate / 0.05) (rad/s). [proposed] (models.md A.12)
COULOMB_RATE_SCALE = 0.05
#: Damping ratio of the 2nd-order Butterworth filter that shapes the bolts' wobble. [proposed]
BOLT_FILTER_DAMPING = 0.7071067811865476

MODEL3, RIG = 1, 2
NO_DISTURBANCE, BOLTS, WATER = 0, 1, 2
DISTURBANCE_NAMES = {NO_DISTURBANCE: "none", BOLTS: "bolts", WATER: "water"}


# --- model (3), models.md A.2 ---------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Model3Coefficients:
    """The six constants of state form (3) of [P97] (models.md A.2).

    a1 = C/J, a2 = m_p g l_p/J, a3 = K/(J tau), a4 = K K_m/(J tau), b1 = 1/tau, b2 = K_m/tau.
    """

    a1: float
    a2: float
    a3: float
    a4: float
    b1: float
    b2: float

    @classmethod
    def from_parameters(cls, p) -> Model3Coefficients:
        """The constants from the parameter values ``p`` (a mapping by name)."""
        J, tau = p["J"], p["tau"]
        return cls(
            a1=p["C"] / J,
            a2=p["m_p"] * p["g"] * p["l_p"] / J,
            a3=p["K"] / (J * tau),
            a4=p["K"] * p["K_m"] / (J * tau),
            b1=1.0 / tau,
            b2=p["K_m"] / tau,
        )


def model3_derivatives(k: Model3Coefficients, u: float, x: Sequence[float]) -> list[float]:
    """State form (3) of [P97] (models.md A.2) with the sign rule of the coupling.

    .. math::

        \\dot x_1 = x_2,\\quad \\dot x_2 = -a_1 x_2 + a_2 \\sin x_1 + s(x_1)(a_3 x_4 - a_4 u),
        \\quad \\dot x_3 = x_4,\\quad \\dot x_4 = -b_1 x_4 + b_2 u,

    s(x1) = +1 if cos x1 >= 0 (inverted half-plane), -1 otherwise. q and dq/dt stay 0.
    """
    x1, x2, x4 = x[0], x[1], x[3]
    sign = 1.0 if _cos(x1) >= 0.0 else -1.0
    x2_dot = -k.a1 * x2 + k.a2 * _sin(x1) + sign * (k.a3 * x4 - k.a4 * u)
    x4_dot = -k.b1 * x4 + k.b2 * u
    return [x2, x2_dot, x4, x4_dot, 0.0, 0.0]


# --- the rig, models.md A.12 ----------------------------------------------------------------
class RigCoefficients(NamedTuple):
    """Constants of the Furuta rig's equations of motion (models.md A.12), tip load included.

    With a tip load m_t = ``tip_mass`` (disturbance != 0) split into a moving part
    m_m = f m_t and a rigid part m_r = m_t - m_m at distance L:
    arm_inertia = J0 + (m_p + m_r) r^2, ml = m_p l_p + m_r L, Jp = Jp0 + m_r L^2;
    motor torque tau_m = motor_gain (k_a u - emf theta_rate) with motor_gain = N K_t / R_m and
    emf = N K_b; water spring k_s = m_m w^2 and damper c_s = 2 zeta m_m w (w = 2 pi slosh_freq);
    bolts' filter q'' = wc2 (drive - q) - filter_damping q' (wc = 2 pi bolt_wobble_cutoff).
    A named tuple (immutable), so that the derivative function can unpack it at once.
    """

    arm_inertia: float
    Jp: float
    ml: float
    ml_r: float
    m_m: float
    mm_r: float
    mm_L: float
    r: float
    r2: float
    L: float
    L2: float
    C: float
    g: float
    b0: float
    motor_gain: float
    k_a: float
    emf: float
    coulomb: float
    disturbance: int
    spring: float
    damper: float
    stop: float
    wc2: float
    filter_damping: float
    wobble_variance_h: float
    impact_rate: float
    impact_dv: float

    @classmethod
    def from_parameters(cls, p) -> RigCoefficients:
        """The constants from the parameter values ``p`` (a mapping by name)."""
        disturbance = p["disturbance"]
        m_t = p["tip_mass"] if disturbance != NO_DISTURBANCE else 0.0
        m_m = p["tip_moving_fraction"] * m_t
        m_r = m_t - m_m
        r, L = p["r"], p["L"]
        ml = p["m_p"] * p["l_p"] + m_r * L
        slosh_w = TWO_PI * p["slosh_freq"]
        wc = TWO_PI * p["bolt_wobble_cutoff"]
        rms = p["bolt_wobble_rms"]
        return cls(
            arm_inertia=p["J0"] + (p["m_p"] + m_r) * r * r,
            Jp=p["Jp0"] + m_r * L * L,
            ml=ml,
            ml_r=ml * r,
            m_m=m_m,
            mm_r=m_m * r,
            mm_L=m_m * L,
            r=r,
            r2=r * r,
            L=L,
            L2=L * L,
            C=p["C"],
            g=p["g"],
            b0=p["b0"],
            motor_gain=p["N"] * p["K_t"] / p["R_m"],
            k_a=p["k_a"],
            emf=p["N"] * p["K_b"],
            coulomb=p["coulomb_friction"],
            disturbance=disturbance,
            spring=m_m * slosh_w * slosh_w,
            damper=2.0 * p["slosh_damping"] * m_m * slosh_w,
            stop=p["slosh_stop"],
            wc2=wc * wc,
            filter_damping=2.0 * BOLT_FILTER_DAMPING * wc,
            # drive variance times h: sigma_w^2 h = 4 zeta rms^2 / wc (white noise of the
            # same PSD as the held draws gives the filter's output the variance rms^2)
            wobble_variance_h=4.0 * BOLT_FILTER_DAMPING * rms * rms / wc,
            impact_rate=p["bolt_impact_rate"],
            impact_dv=p["bolt_impact_dv"],
        )


def solve_sym2(a11: float, a12: float, a22: float, b1: float, b2: float) -> tuple[float, float]:
    """Solve [[a11, a12], [a12, a22]] y = b by Cramer's rule."""
    det = a11 * a22 - a12 * a12
    return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det


def solve_sym3(a11, a12, a13, a22, a23, a33, b1, b2, b3) -> tuple[float, float, float]:
    """Solve the symmetric 3x3 system A y = b with the adjugate (cofactors) of A."""
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    det = a11 * c11 + a12 * c12 + a13 * c13
    return (
        (c11 * b1 + c12 * b2 + c13 * b3) / det,
        (c12 * b1 + c22 * b2 + c23 * b3) / det,
        (c13 * b1 + c23 * b2 + c33 * b3) / det,
    )


def rig_mass_matrix(k: RigCoefficients, s: float, c: float, q: float) -> tuple[float, float, float, float, float]:
    """The configuration terms of the rig's mass matrix at s = sin alpha, c = cos alpha and
    the tip offset q (models.md A.12), with P = L s + q c, Z = L c - q s:

    M11 = J_a + Jp s^2 + m_m (r^2 + P^2),  M12 = ml r c + m_m r Z,  M22 = Jp + m_m (L^2 + q^2)

    (M13 = m_m r c, M23 = m_m L, M33 = m_m). Returns (P, Z, M11, M12, M22), as
    ``rig_mass`` in fmus/RotaryPendulum/model.c. :func:`rig_derivatives` writes the same
    expressions inline, because there a call costs measurably: the nominal rig's 10 ms step
    (40 evaluations) took 75 us inline against 82-85 us with this call (against its
    <= 100 us target). The FMU-vs-emulator tests hold both to the C code's single function.
    """
    m_m = k.m_m
    P = k.L * s + q * c
    Z = k.L * c - q * s
    return P, Z, k.arm_inertia + k.Jp * s * s + m_m * (k.r2 + P * P), k.ml_r * c + k.mm_r * Z, k.Jp + m_m * (k.L2 + q * q)


def rig_derivatives(k: RigCoefficients, u: float, x: Sequence[float], drive: float) -> list[float]:
    """Lagrange's equations of the Furuta rig with a moving tip mass (models.md A.12).

    With s = sin alpha, c = cos alpha, P = L s + q c, Z = L c - q s, G = Jp s c + m_m P Z,
    H = ml s + m_m P, the mass matrix in (theta, alpha, q) is

    .. math::

        M = \\begin{bmatrix} J_a + J_p s^2 + m_m (r^2 + P^2) & ml\\,r c + m_m r Z & m_m r c \\\\
            \\cdot & J_p + m_m (L^2 + q^2) & m_m L \\\\ \\cdot & \\cdot & m_m \\end{bmatrix}

    and M [theta'', alpha'', q''] = f with

    f1 = tau_m - b0 theta' - tau_c tanh(theta'/0.05)
         - (2 G theta' alpha' + 2 m_m P c theta' q' - r alpha'^2 H - 2 m_m r s alpha' q'),
    f2 = -C alpha' + G theta'^2 - 2 m_m q alpha' q' + g H,
    f3 = -k_s q - c_s q' + m_m (P c theta'^2 + q alpha'^2) + m_m g s   (water),

    tau_m = (N K_t/R_m)(k_a u - N K_b theta'). Water solves all three rows; the bolts
    prescribe q'' = wc^2 (drive - q) - 2 zeta wc q' and solve the first two rows with it;
    without a disturbance m_m = 0 and q stays 0 (the rigid rig of A.12).
    """
    (arm_inertia, Jp, ml, ml_r, m_m, mm_r, mm_L, r, r2, L, L2, C, g, b0, motor_gain, k_a, emf, coulomb,
     disturbance, spring, damper, _stop, wc2, filter_damping, _wv, _ir, _idv) = k
    alpha, alpha_rate, theta_rate, q, q_rate = x[0], x[1], x[3], x[4], x[5]
    s = _sin(alpha)
    c = _cos(alpha)
    P = L * s + q * c
    Z = L * c - q * s
    M11 = arm_inertia + Jp * s * s + m_m * (r2 + P * P)
    M12 = ml_r * c + mm_r * Z
    M22 = Jp + m_m * (L2 + q * q)
    M13 = mm_r * c
    M23 = mm_L
    G = Jp * s * c + m_m * P * Z
    H = ml * s + m_m * P
    torque = motor_gain * (k_a * u - emf * theta_rate) - b0 * theta_rate
    if coulomb != 0.0:
        torque = torque - coulomb * _tanh(theta_rate / COULOMB_RATE_SCALE)
    f1 = torque - (
        2.0 * G * theta_rate * alpha_rate
        + 2.0 * m_m * P * c * theta_rate * q_rate
        - r * alpha_rate * alpha_rate * H
        - 2.0 * mm_r * s * alpha_rate * q_rate
    )
    f2 = -C * alpha_rate + G * theta_rate * theta_rate - 2.0 * m_m * q * alpha_rate * q_rate + g * H
    if disturbance == WATER and m_m > 0.0:
        f3 = -spring * q - damper * q_rate + m_m * (P * c * theta_rate * theta_rate + q * alpha_rate * alpha_rate) + m_m * g * s
        theta_acc, alpha_acc, q_acc = solve_sym3(M11, M12, M13, M22, M23, m_m, f1, f2, f3)
    elif disturbance == BOLTS:
        q_acc = wc2 * (drive - q) - filter_damping * q_rate
        theta_acc, alpha_acc = solve_sym2(M11, M12, M22, f1 - M13 * q_acc, f2 - M23 * q_acc)
    else:
        q_acc = 0.0
        theta_acc, alpha_acc = solve_sym2(M11, M12, M22, f1, f2)
    return [alpha_rate, alpha_acc, theta_rate, theta_acc, q_rate, q_acc]


def tip_velocity_jump(k: RigCoefficients, x: list[float], dq_rate: float) -> None:
    """Change q' by ``dq_rate`` impulsively (an impact or the end stop), in place.

    The impulse acts between the tip mass and its container, i.e. on the q coordinate only,
    so the momenta p_theta and p_alpha are conserved (models.md A.12, docs):

    .. math::

        \\begin{bmatrix} M_{11} & M_{12} \\\\ M_{12} & M_{22} \\end{bmatrix}
        \\begin{bmatrix} \\Delta\\dot\\theta \\\\ \\Delta\\dot\\alpha \\end{bmatrix}
        = -\\begin{bmatrix} M_{13} \\\\ M_{23} \\end{bmatrix} \\Delta\\dot q
    """
    s = _sin(x[0])
    c = _cos(x[0])
    _, _, M11, M12, M22 = rig_mass_matrix(k, s, c, x[4])
    d_theta_rate, d_alpha_rate = solve_sym2(M11, M12, M22, -(k.mm_r * c) * dq_rate, -k.mm_L * dq_rate)
    x[1] = x[1] + d_alpha_rate
    x[3] = x[3] + d_theta_rate
    x[5] = x[5] + dq_rate


# --- parameter checks -----------------------------------------------------------------------
#: Parameters that must be strictly positive, per model, with what they are.
_POSITIVE = {
    MODEL3: {"m_p": "pendulum mass", "l_p": "pendulum CoM distance", "J": "pendulum inertia", "tau": "motor time constant"},
    RIG: {
        "m_p": "pendulum mass",
        "l_p": "pendulum CoM distance",
        "Jp0": "pendulum inertia",
        "L": "tip distance",
        "J0": "arm inertia",
        "r": "arm radius",
        "R_m": "armature resistance",
        "N": "gear ratio",
        "slosh_freq": "slosh frequency",
        "slosh_stop": "slosh end stop",
        "bolt_wobble_cutoff": "bolt wobble cutoff",
    },
}


def check_parameters(p) -> None:
    """Raise PlantError naming the first parameter the physics refuses.

    (Finiteness and the table's bounds are checked when a value is set, by
    ``PythonPlant._checked``.) Masses, lengths, inertias, the motor's time
    constant and resistance, gear ratio and the disturbance's frequencies and stop must be
    > 0; the rig's pendulum inertia obeys the parallel-axis theorem Jp0 >= m_p l_p^2; the
    disturbances act on the rig only (model (3) has no tip load).
    """
    model = p["model"]
    for name, what in _POSITIVE[model].items():
        if not p[name] > 0.0:
            raise PlantError(f"RotaryPendulum: parameter {name} ({what}) = {p[name]!r} must be > 0")
    if model == MODEL3 and p["disturbance"] != NO_DISTURBANCE:
        raise PlantError(
            f"RotaryPendulum: disturbance = {p['disturbance']} ({DISTURBANCE_NAMES[p['disturbance']]}) acts on the rig only; "
            "model = 1 (the paper's model (3)) has no tip load: set model = 2"
        )
    if model == RIG and p["Jp0"] < p["m_p"] * p["l_p"] * p["l_p"]:
        raise PlantError(
            f"RotaryPendulum: parameter Jp0 = {p['Jp0']!r} kg m^2 is below m_p l_p^2 = {p['m_p'] * p['l_p'] ** 2!r} "
            "(a pendulum's inertia about its pivot cannot be less: parallel-axis theorem)"
        )


# --- the plant ------------------------------------------------------------------------------
@PYTHON_MODELS.register("RotaryPendulum")
class RotaryPendulum(PythonPlant):
    """Rotary pendulum: input ``voltage`` (V), outputs ``pend_angle``, ``pend_rate``,
    ``base_angle``, ``base_rate`` (rad, rad/s); ``model`` 1 = model (3), 2 = the rig.

    Parameters come from ``fmus/RotaryPendulum/variables.toml``. Extra attributes (for tests
    and logging): ``tip_offset`` and ``tip_offset_rate`` (q and q', the table's locals),
    ``impacts`` (number of bolt impacts so far), ``stop_hits`` (water's hits on its stop).
    """

    spec = plant_spec("RotaryPendulum")

    def validate(self) -> None:
        super().validate()
        check_parameters(self.p)

    def initialize(self) -> None:
        """x from the ``*_0`` parameters (A.3: hanging at rest by default); seed the PRNG."""
        p = self.p
        self.x = [p["pend_angle_0"], p["pend_rate_0"], p["base_angle_0"], p["base_rate_0"], 0.0, 0.0]
        if p["model"] == RIG and p["disturbance"] != NO_DISTURBANCE:
            self.x[4] = p["tip_offset_0"]
        self.prng = Xoshiro256(p["seed"])
        self._seeded_with = p["seed"]
        self.drive = 0.0
        self.impacts = 0
        self.stop_hits = 0
        self._update_coefficients()

    def parameters_changed(self, names: Sequence[str]) -> None:
        """Reseed if ``seed`` changed; recompute the constants (as model_parameters_changed)."""
        if self.p["seed"] != self._seeded_with:
            self.prng.seed(self.p["seed"])
            self._seeded_with = self.p["seed"]
        self._update_coefficients()

    def _update_coefficients(self) -> None:
        if self.p["model"] == MODEL3:
            self._k3 = Model3Coefficients.from_parameters(self.p)
            self.derivatives = self._model3_derivatives
        else:
            self._rig = RigCoefficients.from_parameters(self.p)
            self.derivatives = self._rig_derivatives

    def _model3_derivatives(self, t: float, x: Sequence[float]) -> list[float]:
        return model3_derivatives(self._k3, self.u, x)

    def _rig_derivatives(self, t: float, x: Sequence[float]) -> list[float]:
        return rig_derivatives(self._rig, self.u, x, self.drive)

    def begin_substep(self, t: float, h: float) -> None:
        """Bolts: draw the held wobble drive of this substep.

        drive = sqrt(4 zeta rms^2 / (wc h)) N(0, 1): held white noise whose PSD makes the
        Butterworth filter's output q have the rms ``bolt_wobble_rms`` (for wc h << 1).
        """
        if self.p["model"] == RIG and self._rig.disturbance == BOLTS:
            self.drive = _sqrt(self._rig.wobble_variance_h / h) * self.prng.normal()

    def end_substep(self, t: float, h: float) -> None:
        """Water: the inelastic end stop at |q| = slosh_stop; bolts: a Poisson impact."""
        if self.p["model"] != RIG:
            return
        k = self._rig
        if k.disturbance == WATER and k.m_m > 0.0:
            self._end_stop(k)
        elif k.disturbance == BOLTS:
            self._impact(k, h)

    def _end_stop(self, k: RigCoefficients) -> None:
        """Past the stop, q is put back on it and q' stopped (a perfectly inelastic hit)."""
        x = self.x
        if x[4] > k.stop or x[4] < -k.stop:
            x[4] = k.stop if x[4] > 0.0 else -k.stop
            if x[4] * x[5] > 0.0:
                tip_velocity_jump(k, x, -x[5])
                self.stop_hits += 1

    def _impact(self, k: RigCoefficients, h: float) -> None:
        """With probability 1 - exp(-rate h) a jump of q' by +dv (u < p/2) or -dv."""
        chance = 1.0 - _exp(-k.impact_rate * h)
        draw = self.prng.uniform()
        if draw < chance:
            dv = k.impact_dv if draw < 0.5 * chance else -k.impact_dv
            tip_velocity_jump(k, self.x, dv)
            self.impacts += 1

    @property
    def tip_offset(self) -> float:
        return self.x[4]

    @property
    def tip_offset_rate(self) -> float:
        return self.x[5]

    def output_values(self) -> tuple[float, float, float, float]:
        """(pend_angle, pend_rate, base_angle, base_rate): x1..x4, pend_angle not wrapped."""
        x = self.x
        return (x[0], x[1], x[2], x[3])

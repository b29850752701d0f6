"""The ball and beam of [P97] Sec. IV (models.md C.1-C.4, C.7), in Python: eq. (26) for the
ball, the dc motor of C.2 and its current-limited servo PID of C.3 inside the plant.

The twin of ``fmus/BallBeam/model.c``: the same functions with the same expressions in the
same order, so that both back ends agree to rounding.

State ``x`` (as in the C model):

====  ==============================================  ===============
x[0]  ball position x1 from the left end               photodiode units
x[1]  ball velocity x2                                 units/s
x[2]  motor-shaft angle phi = gear_ratio * theta       rad
x[3]  motor-shaft rate                                 rad/s
x[4]  PID integrator: integral of the shaft error      rad s
====  ==============================================  ===============

One photodiode unit is the diode pitch, 0.75 in = 0.01905 m; the outputs are in metres and
in radians of the beam.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..plant import PlantError
from ..variables import plant_spec
from . import PYTHON_MODELS
from .base import PythonPlant

#: Photodiode pitch: one unit of eq. (26) in metres (0.75 in). [seed] (models.md C.1)
DIODE_PITCH_M = 0.01905


def servo_current(shaft_error_rad: float, integral_rad_s: float, shaft_rate_rad_s: float,
                  K_P: float, K_I: float, K_D: float, i_max: float) -> tuple[float, float]:
    """Armature current of the inner PID (models.md C.3) and the unlimited PID output.

    .. math::

        i_u = K_P e + K_I \\int e \\, dt - K_D \\dot\\phi, \\qquad
        i_a = \\mathrm{clip}(i_u, -i_{max}, i_{max}),

    with e = N theta_r - phi the motor-shaft error. The reference is held over a
    communication step, so between steps de/dt = -dphi/dt: the derivative acts on the
    measurement (no derivative kick at reference changes).

    Returns
    -------
    (i_a, i_u) : tuple of float
        Limited and unlimited current (A).
    """
    i_unlimited = K_P * shaft_error_rad + K_I * integral_rad_s - K_D * shaft_rate_rad_s
    if i_unlimited > i_max:
        return i_max, i_unlimited
    if i_unlimited < -i_max:
        return -i_max, i_unlimited
    return i_unlimited, i_unlimited


def antiwindup_gain(K_P: float, K_I: float, K_D: float) -> float:
    """Current per radian K_aw = K_I T_t of the back-calculation anti-windup (A/rad).

    The tracking time constant is Astrom and Hagglund's rule T_t = sqrt(T_i T_d), with
    T_i = K_P/K_I, T_d = K_D/K_P, so K_aw = sqrt(K_I K_D); without a derivative term,
    T_t = T_i and K_aw = K_P. (docs/plants/ball_beam.md)
    """
    if K_D > 0.0:
        return math.sqrt(K_I * K_D)
    return K_P


def integrator_rate(shaft_error_rad: float, i_a: float, i_unlimited: float, K_aw: float) -> float:
    """d/dt of the PID integrator with back-calculation anti-windup (models.md C.3).

    .. math:: \\dot z = e + (i_a - i_u) / K_{aw}

    Inside the current limit i_a = i_u and the integrator integrates e; at the limit the
    excess current bleeds the integrator back with time constant T_t. The right-hand side
    stays continuous, so the fixed-step RK4 keeps its accuracy through saturation.
    """
    return shaft_error_rad + (i_a - i_unlimited) / K_aw


def ball_acceleration(beam_angle_rad: float, ball_velocity: float, a: float, b: float,
                      eps: float, level_offset: float) -> float:
    """Eq. (26) of [P97] (models.md C.2, C.7): x2' = a (theta + level_offset) - b tanh(x2/eps).

    Units are photodiode units; ``level_offset`` is the beam's unmodelled levelling error.
    """
    return a * (beam_angle_rad + level_offset) - b * math.tanh(ball_velocity / eps)


@PYTHON_MODELS.register("BallBeam")
class BallBeam(PythonPlant):
    """Ball and beam with its servo: input ``beam_angle_ref`` (rad), outputs
    ``ball_position`` (m), ``ball_velocity`` (m/s), ``beam_angle`` (rad), ``beam_rate`` (rad/s).

    Parameters come from ``fmus/BallBeam/variables.toml``.
    """

    spec = plant_spec("BallBeam")

    def validate(self) -> None:
        """Refuse zero or negative sizes, an initial state outside the stops."""
        super().validate()
        p = self.p
        for name in ("eps", "d_m", "i_max", "beam_angle_max", "beam_length", "gear_ratio"):
            if not p[name] > 0.0:
                raise PlantError(f"BallBeam: parameter {name} = {p[name]!r} must be > 0")
        if not 0.0 <= p["ball_position_0"] <= p["beam_length"]:
            raise PlantError(
                f"BallBeam: parameter ball_position_0 = {p['ball_position_0']!r} m is off the beam "
                f"[0, beam_length = {p['beam_length']!r}]"
            )
        if not antiwindup_gain(p["K_P"], p["K_I"], p["K_D"]) > 0.0:
            raise PlantError(
                f"BallBeam: parameters K_P = {p['K_P']!r}, K_D = {p['K_D']!r}: a pure integral servo "
                "(K_P = K_D = 0) cannot hold the beam and leaves the anti-windup gain undefined"
            )
        if not abs(p["beam_angle_0"]) <= p["beam_angle_max"]:
            raise PlantError(
                f"BallBeam: parameter beam_angle_0 = {p['beam_angle_0']!r} rad is beyond the stops "
                f"+-beam_angle_max = {p['beam_angle_max']!r}"
            )

    def initialize(self) -> None:
        """x from the ``*_0`` parameters (metres to units, beam to shaft); integrator 0; the
        anti-windup gain of the (fixed) servo gains."""
        p = self.p
        self.x = [
            p["ball_position_0"] / DIODE_PITCH_M,
            p["ball_velocity_0"] / DIODE_PITCH_M,
            p["beam_angle_0"] * p["gear_ratio"],
            p["beam_rate_0"] * p["gear_ratio"],
            0.0,
        ]
        self._k_aw = antiwindup_gain(p["K_P"], p["K_I"], p["K_D"])  # K_P, K_I, K_D are fixed

    def derivatives(self, t: float, x: Sequence[float]) -> list[float]:
        """Eq. (26) for the ball, models.md C.2 for the motor, C.3 for the servo.

        x1' = x2, x2' = a (phi/N + level_offset) - b tanh(x2/eps),
        phi' = phi_rate, phi_rate' = -c_m phi_rate + d_m i_a, z' = e + (i_a - i_u)/K_aw.
        """
        p = self.p
        beam_angle_rad = x[2] / p["gear_ratio"]
        shaft_error_rad = p["gear_ratio"] * self.u - x[2]
        i_a, i_unlimited = servo_current(shaft_error_rad, x[4], x[3], p["K_P"], p["K_I"], p["K_D"], p["i_max"])
        return [
            x[1],
            ball_acceleration(beam_angle_rad, x[1], p["a"], p["b"], p["eps"], p["level_offset"]),
            x[3],
            -p["c_m"] * x[3] + p["d_m"] * i_a,
            integrator_rate(shaft_error_rad, i_a, i_unlimited, self._k_aw),
        ]

    def end_substep(self, t: float, h: float) -> None:
        """Inelastic stops: the beam at +-beam_angle_max, the ball at both ends of the beam.

        A state past a stop is put back on it and its outward velocity is zeroed.
        """
        x = self.x
        shaft_max_rad = self.p["gear_ratio"] * self.p["beam_angle_max"]
        x[2], x[3] = inelastic_stop(x[2], x[3], -shaft_max_rad, shaft_max_rad)
        x[0], x[1] = inelastic_stop(x[0], x[1], 0.0, self.p["beam_length"] / DIODE_PITCH_M)

    def output_values(self) -> tuple[float, float, float, float]:
        """(ball_position m, ball_velocity m/s, beam_angle rad, beam_rate rad/s)."""
        n = self.p["gear_ratio"]
        x = self.x
        return (x[0] * DIODE_PITCH_M, x[1] * DIODE_PITCH_M, x[2] / n, x[3] / n)


def inelastic_stop(position: float, velocity: float, lower: float, upper: float) -> tuple[float, float]:
    """Clamp ``position`` to [lower, upper]; at a stop, zero a velocity pointing outwards."""
    if position < lower:
        return lower, (0.0 if velocity < 0.0 else velocity)
    if position > upper:
        return upper, (0.0 if velocity > 0.0 else velocity)
    return position, velocity

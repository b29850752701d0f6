"""The cart-pole of Hamdy (2013), eq. (45) [H13] (models.md D.1), in Python.

The twin of ``fmus/CartPole/model.c``: the same functions with the same expressions in the
same order, so that both back ends agree to rounding.

State ``x = [pole_angle, pole_rate, cart_position, cart_velocity]`` (rad, rad/s, m, m/s).
The pole angle is 0 upright and positive when the pole leans towards −x; the force is
positive towards +x. That is the convention eq. (45) implies: a push towards +x makes the
pole's angular acceleration positive (its g(x) = cos x1/((m_c+m) l (4/3 − …)) > 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..plant import PlantError
from ..variables import plant_spec
from . import PYTHON_MODELS
from .base import PythonPlant


@PYTHON_MODELS.register("CartPole")
class CartPole(PythonPlant):
    """Cart-pole, eq. (45) of [H13]: input ``force`` (N), outputs ``pole_angle`` (rad),
    ``pole_rate`` (rad/s), ``cart_position`` (m), ``cart_velocity`` (m/s).

    Parameters come from ``fmus/CartPole/variables.toml``: ``m_c``, ``m``, ``l``, ``g``
    (Hamdy's 10 kg, 1 kg, 3 m, 9.8 m/s² by default [seed]; the classic benchmark is
    m_c = 1, m = 0.1, l = 0.5), ``substep`` and the ``<output>_0`` initial values.
    """

    spec = plant_spec("CartPole")

    def validate(self) -> None:
        """Refuse m_c, m, l <= 0 and g < 0 (as ``model_validate`` in model.c)."""
        super().validate()
        for name, what in (("m_c", "cart mass, kg"), ("m", "pole mass, kg"), ("l", "pole half-length, m")):
            if not self.p[name] > 0.0:
                raise PlantError(f"CartPole: {name} = {self.p[name]!r} must be > 0 ({what})")
        if not self.p["g"] >= 0.0:
            raise PlantError(f"CartPole: g = {self.p['g']!r} must be >= 0 (gravitational acceleration, m/s2)")

    def initialize(self) -> None:
        """x from the ``<output>_0`` parameters."""
        p = self.p
        self.x = [p["pole_angle_0"], p["pole_rate_0"], p["cart_position_0"], p["cart_velocity_0"]]

    def derivatives(self, t: float, x: Sequence[float]) -> list[float]:
        """[ẋ1, ẍ1, ẋ, ẍ]: eq. (45) of [H13] for the pole plus the cart's equation.

        .. math::

            \\ddot x_1 = \\frac{g \\sin x_1 - m l x_2^2 \\cos x_1 \\sin x_1/(m_c+m)}
                             {l (4/3 - m \\cos^2 x_1/(m_c+m))}
                       + \\frac{\\cos x_1/(m_c+m)}{l (4/3 - m \\cos^2 x_1/(m_c+m))} u

            \\ddot x = \\frac{u - m l (x_2^2 \\sin x_1 - \\ddot x_1 \\cos x_1)}{m_c + m}

        The second is Lagrange's equation of the cart coordinate with the pole's centre of
        mass at ``x − l sin x1`` (the angle convention (45) implies; docs/plants/cart_pole.md).
        ``u`` is the held ``force`` (N); written inline (no helper call) for speed, in the
        order of ``model_derivatives`` in model.c.
        """
        p = self.p
        u = self.u
        m_c, m, l, g = p["m_c"], p["m"], p["l"], p["g"]
        total_mass = m_c + m
        sin_x1 = math.sin(x[0])
        cos_x1 = math.cos(x[0])
        x2 = x[1]
        denominator = l * (4.0 / 3.0 - m * cos_x1 * cos_x1 / total_mass)
        pole_acc = (g * sin_x1 - m * l * x2 * x2 * cos_x1 * sin_x1 / total_mass) / denominator + (
            cos_x1 / total_mass
        ) / denominator * u
        cart_acc = (u - m * l * (x2 * x2 * sin_x1 - pole_acc * cos_x1)) / total_mass
        return [x2, pole_acc, x[3], cart_acc]

    def output_values(self) -> tuple[float, float, float, float]:
        """(pole_angle, pole_rate, cart_position, cart_velocity)."""
        return (self.x[0], self.x[1], self.x[2], self.x[3])

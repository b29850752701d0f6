"""The controllers' prior: the identified model (3) of [P97] that every pendulum design uses.

Model (3) of [P97] (models.md A.2), upright branch s(x1) = +1::

    x1' = x2
    x2' = -a1 x2 + a2 sin x1 + a3 x4 - a4 u
    x3' = x4
    x4' = -b1 x4 + b2 u

The default constants are the exact linearization at upright of the emulated rig
(models.md A.12) [proposed, A.12]. They are the controllers' own knowledge, kept apart from
the plant's true parameters: nothing here reads the plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from ..base import ConfigError


@dataclass(frozen=True)
class PendulumPrior:
    """Constants a1..a4, b1, b2 of model (3) of [P97] (models.md A.2, A.12).

    Parameters
    ----------
    a1 : float
        C/J, pendulum friction over inertia (1/s). 0.85 [proposed, A.12].
    a2 : float
        m_p g l_p / J, gravity term (1/s^2). 62.2 [proposed, A.12].
    a3 : float
        K/(J tau), base-rate coupling (1/s^2 per rad/s). 4.90 [proposed, A.12].
    a4 : float
        K K_m/(J tau), input gain on the pendulum (rad/s^2 per V). 41.3 [proposed, A.12].
    b1 : float
        1/tau, motor pole (1/s). 7.00 [proposed, A.12].
    b2 : float
        K_m/tau, motor input gain (rad/s^2 per V). 59.0 [proposed, A.12].
    """

    a1: float = 0.85  # [proposed, A.12]
    a2: float = 62.2  # [proposed, A.12]
    a3: float = 4.90  # [proposed, A.12]
    a4: float = 41.3  # [proposed, A.12]
    b1: float = 7.00  # [proposed, A.12]
    b2: float = 59.0  # [proposed, A.12]

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"prior constant {f.name} must be a finite number, got {value!r}")
        for name in ("a2", "a4", "b1", "b2"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"prior constant {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("a1", "a3"):
            if getattr(self, name) < 0:
                raise ConfigError(f"prior constant {name} must be >= 0, got {getattr(self, name)!r}")

    @classmethod
    def from_physical(cls, m_p: float, l_p: float, J: float, C: float, K: float, tau: float,
                      K_m: float, g: float = 9.81) -> "PendulumPrior":
        """Constants of model (3) from the physical ones of eqs. (1)-(2) (models.md A.2).

        a1 = C/J, a2 = m_p g l_p/J, a3 = K/(J tau), a4 = K K_m/(J tau), b1 = 1/tau,
        b2 = K_m/tau.
        """
        if not (J > 0 and tau > 0):
            raise ConfigError(f"J and tau must be > 0, got J={J!r}, tau={tau!r}")
        return cls(a1=C / J, a2=m_p * g * l_p / J, a3=K / (J * tau), a4=K * K_m / (J * tau),
                   b1=1.0 / tau, b2=K_m / tau)

    def alpha(self, x1: float, x2: float, x4: float) -> float:
        """alpha(x) = -a1 x2 + a2 sin x1 + a3 x4, eq. (9)/(19) of [P97] (models.md A.8)."""
        return -self.a1 * x2 + self.a2 * math.sin(x1) + self.a3 * x4

    def alpha_bound(self, sin_x1: float, x2: float, x4: float, offset: float) -> float:
        """F_alpha = a2 |sin x1| + a1 |x2| + a3 |x4| + F_0 >= |alpha(x)| + F_0, the bound of the
        adaptive laws' bounding terms (models.md A.8, A.9); ``sin_x1`` is sin x1, already computed."""
        return self.a2 * abs(sin_x1) + self.a1 * abs(x2) + self.a3 * abs(x4) + offset

    @property
    def beta(self) -> float:
        """beta = -a4, eq. (10)/(20) of [P97] (models.md A.8): d(y'')/du upright."""
        return -self.a4

    def linear_model(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of model (3) linearized at upright (sin x1 ~ x1), x = [x1, x2, x3, x4].

        Returns
        -------
        A : ndarray (4, 4)
        B : ndarray (4, 1)
        """
        A = np.array([[0.0, 1.0, 0.0, 0.0],
                      [self.a2, -self.a1, 0.0, self.a3],
                      [0.0, 0.0, 0.0, 1.0],
                      [0.0, 0.0, 0.0, -self.b1]])
        B = np.array([[0.0], [-self.a4], [0.0], [self.b2]])
        return A, B

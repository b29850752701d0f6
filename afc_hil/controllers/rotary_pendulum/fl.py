"""rip_fl: the feedback-linearizing controller, eq. (4) of [P97] (models.md A.6).

With y = x1, L_f h = x2, L_f^2 h = -a1 x2 + a2 sin x1 + a3 x4 and L_g L_f h = -a4 (upright
branch of model (3), prior constants)::

    u = ( -L_f^2 h + v ) / L_g L_f h                                        eq. (4)
    v = y_r'' + alpha1 (y_r' - y') + alpha2 (y_r - y),   y_r = 0

so that e'' + alpha1 e' + alpha2 e = 0, poles p1, p2 with alpha1 = -(p1 + p2),
alpha2 = p1 p2. The zero dynamics are only marginally stable ([P97]): the base keeps
turning while the pendulum balances.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..base import ConfigError, register_controller
from .prior import PendulumPrior
from .supervisor import PendulumController, State, SupervisorParams


@dataclass(frozen=True)
class FlPoles:
    """The error poles p1, p2 (1/s, both < 0) and the gains they give (models.md A.6)."""

    p1: float
    p2: float

    def __post_init__(self) -> None:
        for name in ("p1", "p2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value < 0):
                raise ConfigError(f"feedback-linearization pole {name} must be a finite number < 0, got {value!r}")

    @classmethod
    def from_params(cls, poles: tuple[float, ...], where: str) -> "FlPoles":
        """The poles of a ``poles`` parameter of controller ``where`` (``"fl"``, ``"afl"``, ...),
        which must hold two numbers."""
        if len(poles) != 2:
            raise ConfigError(f"{where} poles must be two numbers, got {poles!r}")
        return cls(*poles)

    @property
    def gains(self) -> tuple[float, float]:
        """(alpha1, alpha2)."""
        return self.alpha1, self.alpha2

    @property
    def alpha1(self) -> float:
        """alpha1 = -(p1 + p2)."""
        return -(self.p1 + self.p2)

    @property
    def alpha2(self) -> float:
        """alpha2 = p1 p2."""
        return self.p1 * self.p2


def fl_voltage(prior: PendulumPrior, alpha1: float, alpha2: float, x: State) -> float:
    """Law (4) of [P97] with y_r = 0: u = (-(-a1 x2 + a2 sin x1 + a3 x4) - alpha1 x2 - alpha2 x1) / (-a4)."""
    x1, x2, _, x4 = x
    return fl_law(prior.a1, prior.a2, prior.a3, prior.a4, alpha1, alpha2, x1, math.sin(x1), x2, x4)


def fl_law(a1: float, a2: float, a3: float, a4: float, alpha1: float, alpha2: float,
           x1: float, sin_x1: float, x2: float, x4: float) -> float:
    """Law (4) of :func:`fl_voltage` on scalars: model constants a1..a4 (the prior's, or
    rip_afl's estimates), gains alpha1, alpha2, the state and sin x1 (already computed)."""
    v = -alpha1 * x2 - alpha2 * x1
    return (-(-a1 * x2 + a2 * sin_x1 + a3 * x4) + v) / (-a4)


@dataclass(frozen=True)
class FlParams:
    """Parameters of rip_fl.

    poles : tuple[float, float]
        Error poles, 1/s. (-3, -3) is models.md A.6's proposal [proposed]; the default here
        is (-6, -6) [proposed, retuned: with -3 the base runs away and FL fails on the rig,
        A.11-A.12; see docs/controllers/rip_fl.md].
    """

    poles: tuple[float, ...] = (-6.0, -6.0)  # [proposed, retuned: A.11-A.12 base run-away]
    prior: PendulumPrior = field(default_factory=PendulumPrior)
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)

    def __post_init__(self) -> None:
        FlPoles.from_params(self.poles, "fl")


@register_controller("rip_fl")
class FeedbackLinearizing(PendulumController):
    """Feedback linearization (4) of [P97] behind the swing-up supervisor (models.md A.6)."""

    Params = FlParams

    def reset_law(self) -> None:
        self.alpha1, self.alpha2 = FlPoles.from_params(self.params.poles, "fl").gains

    def balance(self, x: State) -> float:
        return fl_voltage(self.prior, self.alpha1, self.alpha2, x)

    def law_diagnostics(self) -> dict[str, float]:
        return {}

    def law_diagnostics_row(self) -> tuple[float, ...]:
        return ()

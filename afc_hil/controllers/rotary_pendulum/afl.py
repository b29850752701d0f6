"""rip_afl: adaptive feedback linearization, eqs. (5)-(7) of [P97] (models.md A.7).

Upright, model (3) is linear in theta = (a1, a2, a3, a4)::

    y'' = theta^T w,      w = (-x2, sin x1, x4, -u)

The certainty-equivalence law theta_hat^T w = v gives
u = (-(-a1h x2 + a2h sin x1 + a3h x4) + v)/(-a4h), the error equation
e'' + alpha1 e' + alpha2 e = Phi^T w (Phi = theta_hat - theta, e = -x1), and with the SPR
filter e1 = gamma1 e + e' ((s + gamma1)/(s^2 + alpha1 s + alpha2) is SPR for
0 < gamma1 < alpha1) the normalized gradient law (7)::

    theta_hat' = -gamma e1 w / (1 + w^T w)

integrated by forward Euler once per tick, theta_hat[k+1] = theta_hat[k] + Ts theta_hat'[k],
then a4h projected onto [beta0, beta1] so that the law never divides by ~0.

The seed's over-parameterized W ("all the combinations" theta_1i theta_2j and theta_1i):
for y = x1 at relative degree 2 the products have zero regressors (L_f^2 h holds only a1, a2,
a3 and L_g L_f h only a4), so W reduces to theta; b1, b2 do not reach y'' and are not
adapted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..base import ConfigError, register_controller
from .fl import FlPoles, fl_law
from .prior import PendulumPrior
from .supervisor import PendulumController, State, SupervisorParams


@dataclass(frozen=True)
class AflParams:
    """Parameters of rip_afl (models.md A.7).

    poles : error poles as rip_fl, (-6, -6) [proposed, retuned as rip_fl].
    gamma : adaptation gain. 0.5 [proposed].
    gamma1 : SPR zero, 0 < gamma1 < alpha1. 3.0 [proposed].
    beta0_fraction, beta1_fraction : a4h is kept in [0.5 a4, 2 a4] [proposed, A.8].
    adapt : False freezes theta_hat at the prior (for comparisons).
    """

    poles: tuple[float, ...] = (-6.0, -6.0)  # [proposed, retuned as rip_fl]
    gamma: float = 0.5  # [proposed]
    gamma1: float = 3.0  # [proposed]
    beta0_fraction: float = 0.5  # [proposed, A.8]
    beta1_fraction: float = 2.0  # [proposed, A.8]
    adapt: bool = True
    prior: PendulumPrior = field(default_factory=PendulumPrior)
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)

    def __post_init__(self) -> None:
        poles = FlPoles.from_params(self.poles, "afl")
        if not (math.isfinite(self.gamma) and self.gamma >= 0):
            raise ConfigError(f"afl gamma must be a finite number >= 0, got {self.gamma!r}")
        if not (0 < self.gamma1 < poles.alpha1):
            raise ConfigError(f"afl gamma1 must be in (0, alpha1 = {poles.alpha1}) for SPR, got {self.gamma1!r}")
        if not (0 < self.beta0_fraction < 1 < self.beta1_fraction):
            raise ConfigError("afl needs 0 < beta0_fraction < 1 < beta1_fraction, got "
                             f"{self.beta0_fraction!r}, {self.beta1_fraction!r}")


@register_controller("rip_afl")
class AdaptiveFeedbackLinearizing(PendulumController):
    """Adaptive feedback linearization (5)-(7) of [P97] behind the supervisor.

    Attributes
    ----------
    theta_hat : list[float]
        Current estimates (a1, a2, a3, a4).
    """

    Params = AflParams

    def reset_law(self) -> None:
        p, prior = self.params, self.prior
        self.alpha1, self.alpha2 = FlPoles.from_params(p.poles, "afl").gains
        self.theta_hat = [prior.a1, prior.a2, prior.a3, prior.a4]
        self._a4_bounds = (p.beta0_fraction * prior.a4, p.beta1_fraction * prior.a4)
        self._e1 = 0.0

    def balance(self, x: State) -> float:
        x1, x2, _, x4 = x
        sin_x1 = math.sin(x1)
        u = fl_law(*self.theta_hat, self.alpha1, self.alpha2, x1, sin_x1, x2, x4)
        e1 = self.params.gamma1 * (-x1) + (-x2)
        self._e1 = e1
        if self.params.adapt and math.isfinite(u):
            self._adapt(e1, (-x2, sin_x1, x4, -u))
        return u

    def _adapt(self, e1: float, w: tuple[float, float, float, float]) -> None:
        scale = -self.period * self.params.gamma * e1 / (1.0 + sum(wi * wi for wi in w))
        new = [th + scale * wi for th, wi in zip(self.theta_hat, w)]
        lo, hi = self._a4_bounds
        new[3] = min(max(new[3], lo), hi)
        if all(map(math.isfinite, new)):
            self.theta_hat = new

    def law_diagnostics(self) -> dict[str, float]:
        a1, a2, a3, a4 = self.theta_hat
        return {"e1": self._e1, "a1_hat": a1, "a2_hat": a2, "a3_hat": a3, "a4_hat": a4,
                "beta_hat": -a4, "theta_norm": math.sqrt(a1 * a1 + a2 * a2 + a3 * a3 + a4 * a4)}

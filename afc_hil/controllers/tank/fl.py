"""``tank_fl``: the feedback-linearizing tank controller of [P97] Sec. III (models.md B.3, B.5).

Designed "assuming that we have complete knowledge of the disturbance" d(V) [seed]; the
small leak w is ignored [seed]. With the reference V_r and e = V_r − V, the demanded pump
flow is (models.md B.3)

    q = V̇_r + k_p e + d̂(V),

and the pump map f(u) of eq. (25) is inverted (models.md B.5, "details that worked"):

    u = clip(δ1 + q/k1, −8.5, 10)   if q > 0        (P1 beyond its dead zone)
    u = −8.5 V                      if q < −q_off   (P2, on/off, switched on)
    u = 0                           otherwise.

Because d̂(V) is always in the prior (as in the paper), on the nominal plant (P3 off) the
controller over-supplies by d(V) and settles at e ≈ −d/k_p: "not robust" [seed].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from afc_hil.controllers.base import ConfigError, Controller, Reference, register_controller

from .prior import TankPrior


@dataclass(frozen=True)
class TankFLParams:
    """Parameters of ``tank_fl``.

    Attributes
    ----------
    prior : TankPrior
        The plant model the design inverts (its own copy, not the plant's parameters).
    k_p : float
        Error gain k_p (1/s).                             [proposed] (models.md B.3)
    drain_threshold : float
        q_off: P2 is switched on for q < −q_off (gal/s).  [proposed] (models.md B.5)
    include_disturbance : bool
        Put d̂(V) of P3 in the demand, as the paper did.   [seed] (models.md B.3)
    """

    prior: TankPrior = field(default_factory=TankPrior)
    k_p: float = 0.05  # [proposed] (models.md B.3)
    drain_threshold: float = 0.01  # [proposed] (models.md B.5)
    include_disturbance: bool = True  # [seed] (models.md B.3)

    def __post_init__(self) -> None:
        if not (self.k_p > 0 and math.isfinite(self.k_p)):
            raise ConfigError(f"tank_fl: k_p must be > 0 1/s, got {self.k_p}")
        if not (self.drain_threshold >= 0 and math.isfinite(self.drain_threshold)):
            raise ConfigError(f"tank_fl: drain_threshold must be >= 0 gal/s, got {self.drain_threshold}")


def invert_pumps(demand_gal_s: float, prior: TankPrior, drain_threshold: float) -> tuple[float, int]:
    """u = f⁻¹(q) for the pump map (25) (models.md B.3, B.5); returns (u, branch).

    branch is +1 (P1 fills: u = δ1 + q/k1, clipped to u_max), −1 (P2 on: u = u_min) or
    0 (both off, u = 0).
    """
    if demand_gal_s > 0.0:
        return prior.clip(prior.delta1 + demand_gal_s / prior.k1), 1
    if demand_gal_s < -drain_threshold:
        return prior.u_min, -1
    return 0.0, 0


@register_controller("tank_fl")
class TankFeedbackLinearizing(Controller):
    """Feedback-linearizing control of the fill tank (models.md B.3, B.5).

    Sensors: ``volume`` (gal). Output: ``voltage`` (V). Safe output 0 V (pumps off).
    """

    plant = "TankProcess"
    Params = TankFLParams
    safe_output = 0.0

    def reset(self) -> None:
        self._demand = 0.0
        self._disturbance = 0.0
        self._error = 0.0
        self._branch = 0

    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        """q = V̇_r + k_p (V_r − V) + d̂(V), then u = f⁻¹(q) (models.md B.3)."""
        p = self.params
        volume_gal = sensors["volume"]
        self._error = reference.value - volume_gal
        self._disturbance = p.prior.disturbance_flow(volume_gal) if p.include_disturbance else 0.0
        self._demand = reference.rate + p.k_p * self._error + self._disturbance
        u_V, self._branch = invert_pumps(self._demand, p.prior, p.drain_threshold)
        return u_V

    def diagnostics(self) -> dict[str, float]:
        return {
            "error_gal": self._error,
            "demand_gal_s": self._demand,
            "disturbance_estimate_gal_s": self._disturbance,
            "pump_branch": float(self._branch),
            "invalid_measurement": float(self.invalid_measurement),
        }

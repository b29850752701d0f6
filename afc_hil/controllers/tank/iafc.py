"""``tank_iafc``: indirect adaptive fuzzy control of the tank ([P97] Sec. III, models.md B.4, B.5).

Model dV/dt = α(V) + β(V) u on the dc-pump branch. The known part kept is β_k = k1 and
α_k = 0 [inferred, models.md B.4]; the unknown parts are standard fuzzy systems on V:

    α̂(V) = ξ(V)ᵀ θ_α,      β̂(V) = β_k + ξ(V)ᵀ θ_β,      θ_α(0) = θ_β(0) = 0,

ξ the normalized grades of 7 triangular sets on V ∈ [0, 10] gal (models.md A.8 notation
with z = [1]). With e = V_r − V (relative degree 1: e_s = e) and ν = V̇_r + η e,

    u_ce = (ν − α̂)/β̂,
    u_sd = ((W_α + W_β |u_ce|)/β0) sgn e          (plus sign because β > 0, models.md B.5)
    u    = clip(u_ce + u_sd, −8.5, 10),   u_bd off.

Adaptation (models.md B.5), from V = e²/2 + |θ_α − θ_α*|²/2η_α + |θ_β − θ_β*|²/2η_β,
which gives ė = −ηe + (α̂ − α) + (β̂ − β) u_ce − β u_sd and V̇ = −ηe² − βe u_sd ≤ 0:

    θ̇_α = −η_α ξ e,        θ̇_β = −η_β ξ e u_ce,

integrated once per tick by forward Euler (the paper's "implicit" 0.25 s discretization):

    θ_α[k+1] = θ_α[k] − T η_α ξ[k] e[k],   θ_β[k+1] = P(θ_β[k] − T η_β ξ[k] e[k] u_ce[k]),

with P the projection θ_β,i ≥ β_min − β_k on every cell, so β̂ ≥ β_min = 0.5 k1 everywhere
(ξ sums to 1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from afc_hil.controllers.base import ConfigError, Controller, Reference, register_controller
from afc_hil.controllers.scalar import sgn
from afc_hil.fuzzy import TakagiSugeno, TriangularPartition

from .prior import TankPrior


@dataclass(frozen=True)
class TankIAFCParams:
    """Parameters of ``tank_iafc`` (all [proposed] in models.md B.4 unless tagged otherwise).

    Attributes
    ----------
    prior : TankPrior
        The known part: β_k = prior.k1, and the voltage range.
    volume_centres : tuple of float
        Centres of the 7 triangular sets on V (gal), outer sets saturating.  [proposed] (B.4)
    eta : float
        η, the error pole (1/s).                                        [proposed] (B.4)
    eta_alpha, eta_beta : float
        Adaptation gains η_α, η_β.                                      [proposed] (B.4)
    w_alpha, w_beta : float
        Sliding-mode gains W_α (gal/s) and W_β (gal/(s·V)).             [proposed] (B.4)
    beta_floor_fraction : float
        β_min = β0 = fraction · k1: projection floor of β̂ and the β0 of u_sd. [proposed] (B.4)
    """

    prior: TankPrior = field(default_factory=TankPrior)
    volume_centres: tuple[float, ...] = (0.0, 10 / 6, 20 / 6, 5.0, 40 / 6, 50 / 6, 10.0)  # [proposed] (B.4)
    eta: float = 0.05  # [proposed] (B.4)
    eta_alpha: float = 0.01  # [proposed] (B.4)
    eta_beta: float = 1e-4  # [proposed] (B.4)
    w_alpha: float = 0.005  # [proposed] (B.4)
    w_beta: float = 0.001  # [proposed] (B.4)
    beta_floor_fraction: float = 0.5  # [proposed] (B.4: projection β̂ ≥ 0.5 k1)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"tank_iafc: {f.name} must be finite and >= 0, got {value}")
        if not self.eta > 0:
            raise ConfigError(f"tank_iafc: eta must be > 0 1/s, got {self.eta}")
        if not 0 < self.beta_floor_fraction <= 1:
            raise ConfigError(f"tank_iafc: beta_floor_fraction must be in (0, 1], got {self.beta_floor_fraction}")


@register_controller("tank_iafc")
class TankIndirectAdaptiveFuzzy(Controller):
    """IAFC of the fill tank (models.md B.4, B.5). Sensors: ``volume``; output ``voltage`` (V)."""

    plant = "TankProcess"
    Params = TankIAFCParams
    safe_output = 0.0

    def reset(self) -> None:
        p = self.params
        self.fuzzy = TakagiSugeno.standard([TriangularPartition(p.volume_centres, shoulders=True)])
        self.theta_alpha = np.zeros(self.fuzzy.n_rules)
        self.theta_beta = np.zeros(self.fuzzy.n_rules)
        self._beta_k = p.prior.k1
        self._beta_min = p.beta_floor_fraction * p.prior.k1
        self._last = dict.fromkeys(("error_gal", "alpha_hat", "beta_hat", "u_ce", "u_sd"), 0.0)

    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        """u = clip(u_ce + u_sd) with the certainty-equivalence and sliding terms above."""
        p = self.params
        volume_gal = sensors["volume"]
        xi = np.asarray(self.fuzzy.basis([volume_gal]))
        error_gal = reference.value - volume_gal
        alpha_hat = float(xi @ self.theta_alpha)
        beta_hat = self._beta_k + float(xi @ self.theta_beta)
        nu = reference.rate + p.eta * error_gal
        u_ce = (nu - alpha_hat) / beta_hat
        # e = 0 gives u_sd = 0 even when u_ce is not finite (an infinite reference rate)
        u_sd = (p.w_alpha + p.w_beta * abs(u_ce)) / self._beta_min * sgn(error_gal) if error_gal != 0.0 else 0.0
        self._adapt(xi, error_gal, u_ce)
        self._last = {"error_gal": error_gal, "alpha_hat": alpha_hat, "beta_hat": beta_hat,
                      "u_ce": u_ce, "u_sd": u_sd}
        return p.prior.clip(u_ce + u_sd)

    def _adapt(self, xi: np.ndarray, error_gal: float, u_ce: float) -> None:
        """Euler step of θ̇_α = −η_α ξ e, θ̇_β = −η_β ξ e u_ce, then the projection on θ_β."""
        p, T = self.params, self.period
        self.theta_alpha -= T * p.eta_alpha * xi * error_gal
        self.theta_beta -= T * p.eta_beta * xi * error_gal * u_ce
        np.maximum(self.theta_beta, self._beta_min - self._beta_k, out=self.theta_beta)

    def diagnostics(self) -> dict[str, float]:
        cells_beta = self._beta_k + self.theta_beta
        return {
            **self._last,
            "theta_alpha_norm": float(np.linalg.norm(self.theta_alpha)),
            "theta_beta_norm": float(np.linalg.norm(self.theta_beta)),
            "beta_hat_min": float(cells_beta.min()),
            "projection_active": float(np.any(cells_beta <= self._beta_min)),
            "invalid_measurement": float(self.invalid_measurement),
        }

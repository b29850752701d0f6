"""``ballbeam_dafc``: direct adaptive fuzzy control of the ball position ([P97] Sec. IV-C).

"We used the fuzzy system described above without any modifications for the term û … and
the adaptation laws adopted a simplified form" [seed] (models.md C.6). The controller is
``ballbeam_fuzzy``'s own Mamdani system (min premise, product implication, centre of gravity),
written as Σ_i c_i ξ_i with ξ_i = w_i A_i / Σ_j w_j A_j (:meth:`MamdaniSystem.basis`), whose
15 output centres c_i are adapted, so that at t = 0 it *is* the fuzzy controller (issue 10;
before, it was the standard fuzzy system, product premise and centre average, which is not):

    θ_r = û = Σ_i c_i ξ_i(e, ė),     c_i(0) = the centroid of the rule's output set (models.md C.5)
    e_s = ė + k0 e,                  ċ = +η_c ξ e_s       (β = a > 0 ⇒ plus sign; σ = 0)

integrated once per tick by forward Euler and projected on the output range:

    c[k+1] = clip(c[k] + T η_c ξ[k] e_s[k], −c_max, c_max).

u_sd and u_bd are off (D_u = 0, the "simplified form"). Constants: k0 = 1.5 s⁻¹,
η_c = 1e-3 rad/(unit·s), c_max = 0.1 rad [proposed, retuned: models.md C.7; C.6's η_c = 2e-4
"does nothing visible within 20 s"].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from afc_hil.controllers.base import ConfigError, Controller, Reference, register_controller

from .derivative import MAX_WINDOW_S, WindowedDifference
from .fuzzy_controller import error_and_rate
from .rule_base import BallBeamRuleBase


@dataclass(frozen=True)
class BallBeamDAFCParams:
    """Parameters of ``ballbeam_dafc``.

    Attributes
    ----------
    rule_base : BallBeamRuleBase
        Sets, rules and initial centres (models.md C.5/C.7).
    derivative_window : float
        nT of the backward difference (s).           [proposed, retuned: models.md C.7]
    k0 : float
        e_s = ė + k0 e (1/s).                         [proposed] (models.md C.6, C.7)
    eta_c : float
        Adaptation gain η_c (rad/(unit·s)).           [proposed, retuned: models.md C.7]
    centre_bound : float
        c_max, projection |c_i| ≤ c_max (rad).        [proposed] (models.md C.7)
    """

    rule_base: BallBeamRuleBase = field(default_factory=BallBeamRuleBase)
    derivative_window: float = 0.2  # [proposed, retuned: models.md C.7]
    k0: float = 1.5  # [proposed] (models.md C.6, C.7)
    eta_c: float = 1e-3  # [proposed, retuned: models.md C.7]
    centre_bound: float = 0.1  # [proposed] (models.md C.7)

    def __post_init__(self) -> None:
        for name in ("derivative_window", "k0", "eta_c", "centre_bound"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"ballbeam_dafc: {name} must be finite and >= 0, got {value}")
        if not self.derivative_window > 0 or not self.centre_bound > 0:
            raise ConfigError("ballbeam_dafc: derivative_window and centre_bound must be > 0")
        if self.derivative_window > MAX_WINDOW_S:
            raise ConfigError(f"ballbeam_dafc: derivative_window must be at most {MAX_WINDOW_S:g} s, "
                              f"got {self.derivative_window}")


@register_controller("ballbeam_dafc")
class BallBeamDAFC(Controller):
    """DAFC of the ball position. Sensor ``ball_diode``; output ``beam_angle_ref`` (rad)."""

    plant = "BallBeam"
    Params = BallBeamDAFCParams
    safe_output = 0.0  # level beam

    def reset(self) -> None:
        rb = self.params.rule_base
        if rb.defuzzification != "centre_of_gravity":
            raise ConfigError("ballbeam_dafc: rule_base.defuzzification must be 'centre_of_gravity' (the one "
                              f"written as a sum of centres times a basis), got {rb.defuzzification!r}")
        self.system = rb.mamdani()
        self.initial_centres = self.system.rule_centroids()
        self.centres = self.initial_centres.copy()
        self._rate = WindowedDifference(self.period, self.params.derivative_window)
        self._e = self._de = self._e_s = self._out = 0.0

    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        """θ_r = Σ c_i ξ_i(e, ė), then c ← clip(c + T η_c ξ e_s) (models.md C.6)."""
        p = self.params
        self._e, self._de = error_and_rate(k, sensors["ball_diode"], reference, self._rate)
        xi = self.system.basis((self._e, self._de))
        self._out = float(xi @ self.centres)
        self._e_s = self._de + p.k0 * self._e
        self.centres += self.period * p.eta_c * xi * self._e_s
        np.clip(self.centres, -p.centre_bound, p.centre_bound, out=self.centres)
        return self._out

    def diagnostics(self) -> dict[str, float]:
        return {
            "error_units": self._e,
            "error_rate_units_s": self._de,
            "sliding_error": self._e_s,
            "beam_angle_ref_rad": self._out,
            "centres_norm": float(np.linalg.norm(self.centres)),
            "centres_shift_norm": float(np.linalg.norm(self.centres - self.initial_centres)),
            "centres_at_bound": float(np.sum(np.abs(self.centres) >= self.params.centre_bound)),
            "invalid_measurement": float(self.invalid_measurement),
        }

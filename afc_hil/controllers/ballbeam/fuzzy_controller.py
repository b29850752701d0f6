"""``ballbeam_fuzzy``: the (non-adaptive) fuzzy ball-position controller of [P97] Sec. IV-B.

Inputs (models.md C.5, C.7): e = r_d − y, y the shadowed photodiode's index (units), and
ė = ṙ_d − ẏ with ẏ = (y_k − y_{k−n})/(nT), nT = 0.2 s. Output: the beam-angle reference

    θ_r = Mamdani(e, ė)    (min premise, product implication, max aggregation, centroid)

on the rule base of :mod:`.rule_base` (5 sets on e, 3 on ė, output set clip(i_e + i_ė)).
With a = 368 units/(s²·rad) and the 0.01 rad/unit slopes of the sets this is, in the
linear region, ÿ ≈ 3.7 (e + ė): ζ ≈ 0.96, no overshoot in ideal conditions (C.7).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from afc_hil.controllers.base import ConfigError, Controller, Reference, register_controller

from .derivative import MAX_WINDOW_S, WindowedDifference
from .rule_base import BallBeamRuleBase


@dataclass(frozen=True)
class BallBeamFuzzyParams:
    """Parameters of ``ballbeam_fuzzy``.

    Attributes
    ----------
    rule_base : BallBeamRuleBase
        Sets and rules (models.md C.5 with C.7's retuned centres).
    derivative_window : float
        nT of the backward difference (s).   [proposed, retuned: models.md C.7]
    """

    rule_base: BallBeamRuleBase = field(default_factory=BallBeamRuleBase)
    derivative_window: float = 0.2  # [proposed, retuned: models.md C.7]

    def __post_init__(self) -> None:
        if not 0 < self.derivative_window <= MAX_WINDOW_S:
            raise ConfigError(f"ballbeam: derivative_window must be > 0 s and at most {MAX_WINDOW_S:g} s, "
                              f"got {self.derivative_window}")


def error_and_rate(k: int, y_units: float, reference: Reference, rate: WindowedDifference) -> tuple[float, float]:
    """e = r_d − y and ė = ṙ_d − ẏ, ẏ the windowed backward difference (models.md C.5, C.7)."""
    return reference.value - y_units, reference.rate - rate.update(k, y_units)


@register_controller("ballbeam_fuzzy")
class BallBeamFuzzy(Controller):
    """Mamdani fuzzy controller of the ball position. Sensor ``ball_diode``; output rad."""

    plant = "BallBeam"
    Params = BallBeamFuzzyParams
    safe_output = 0.0  # level beam

    def reset(self) -> None:
        self.system = self.params.rule_base.mamdani()
        self._rate = WindowedDifference(self.period, self.params.derivative_window)
        self._e, self._de, self._out = 0.0, 0.0, 0.0
        self._w = self.system.strengths((self._e, self._de))  # rule strengths at (e, ė)

    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        """θ_r = Mamdani(e, ė) (models.md C.5)."""
        self._e, self._de = error_and_rate(k, sensors["ball_diode"], reference, self._rate)
        self._w = self.system.strengths((self._e, self._de))
        self._out = self.system.infer_strengths(self._w)
        return self._out

    def diagnostics(self) -> dict[str, float]:
        w = self._w
        # The strongest rule: the first of the largest strengths (activation()'s stable sort).
        strongest = max(range(len(w)), key=w.__getitem__)
        if not w[strongest] > 0:
            raise IndexError("ballbeam_fuzzy: no rule fired")
        return {
            "error_units": self._e,
            "error_rate_units_s": self._de,
            "beam_angle_ref_rad": self._out,
            "strongest_rule": float(strongest),
            "rules_fired": float(sum(1 for v in w if v > 0)),
            "invalid_measurement": float(self.invalid_measurement),
        }

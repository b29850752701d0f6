"""Static nonlinearities of actuators: amplifier or force saturation, dead zones."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import Instrument, register_instrument


@register_instrument("saturation")
@dataclass
class Saturation(Instrument):
    """y = min(max(u, lo), hi): the amplifier's (or actuator's) range.

    Ranges of design.md's conditions table: ±5 V pendulum amplifier [seed] (implementation
    only), −8.5 … 10 V tank [seed] (both conditions), |u| ≤ 200 N cart-pole implementation and
    ±2000 N ideal [proposed] (models.md D.6, D.7). Either end may be infinite.
    """

    lo: float = -math.inf
    hi: float = math.inf
    unbounded = ("lo", "hi")  # either end may be infinite: no saturation on that side

    def check(self) -> None:
        self._require(self.lo < self.hi, f"lo must be < hi, got lo = {self.lo}, hi = {self.hi}")

    def __call__(self, value: float, t: float) -> float:
        # min(max(u, lo), hi) written as comparisons: the same value (NaN and signed zeros
        # included), without two builtin calls per sample
        lo, hi = self.lo, self.hi
        return lo if value < lo else hi if value > hi else value


@register_instrument("dead_zone")
@dataclass
class DeadZone(Instrument):
    """Zero output for lo ≤ u ≤ hi (lo ≤ 0 ≤ hi).

    Outside the band the input passes unchanged (``shift = false``), or shifted by the edge
    (``shift = true``: y = u − hi above, u − lo below), as a motor that needs a breakaway
    voltage behaves.
    """

    lo: float = 0.0
    hi: float = 0.0
    shift: bool = False

    def check(self) -> None:
        self._require(self.lo <= 0.0 <= self.hi, f"need lo <= 0 <= hi, got lo = {self.lo}, hi = {self.hi}")

    def __call__(self, value: float, t: float) -> float:
        if self.lo <= value <= self.hi:
            return 0.0
        if not self.shift:
            return value
        return value - (self.hi if value > self.hi else self.lo)

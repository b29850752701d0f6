"""Actuator faults: stages spliced at the end of an actuator chain (after the amplifier), so
``u_applied`` shows them. Units: the plant input's (V for the pendulum, N for the cart).
Defaults are [proposed].
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

from plant_emulators.instruments import register_instrument

from afc_hil.faults.kinds import register_fault
from afc_hil.faults.stages import WindowedStage


@register_fault("actuator_stuck", family="actuator")
@register_instrument("actuator_stuck")
@dataclass
class ActuatorStuck(WindowedStage):
    """Stuck: inside the window the input applied on the tick before it."""

    def faulty(self, value: float, t: float) -> float:
        return self.held(value)


@register_fault("actuator_limited", family="actuator", strength="fraction")
@register_instrument("actuator_limited")
@dataclass
class ActuatorLimited(WindowedStage):
    """An amplifier that gives out: the input clipped to ±fraction·range inside the window.

    Parameters
    ----------
    fraction : float
        Of the chain's range, in (0, 1]; 0.5 [proposed].
    range_abs : float
        The chain's limit (the amplifier's ``hi``), filled in from the chain (input units).
    """

    fraction: float = 0.5
    range_abs: float = 5.0

    def check(self) -> None:
        super().check()
        self._require(0.0 <= self.fraction <= 1.0, f"fraction must be in [0, 1], got {self.fraction}")
        self._require(0.0 < self.range_abs < math.inf, f"range_abs must be > 0 and finite, got {self.range_abs}")

    def reset(self, rng) -> None:
        super().reset(rng)
        self._limit = self.fraction * self.range_abs

    def faulty(self, value: float, t: float) -> float:
        return min(max(value, -self._limit), self._limit)


@register_fault("actuator_dead_zone", family="actuator", strength="growth_per_s")
@register_instrument("actuator_dead_zone")
@dataclass
class ActuatorDeadZone(WindowedStage):
    """A dead zone that grows: w(t) = min(growth·(t − start_s), max_width), and
    u' = 0 for |u| <= w, u − sign(u)·w otherwise, inside the window.

    Parameters
    ----------
    growth_per_s : float
        Half-width growth (input units per s); 0.5 [proposed].
    max_width : float
        Largest half-width (input units); inf [proposed].
    """

    unbounded: typing.ClassVar[tuple[str, ...]] = ("duration_s", "max_width")

    growth_per_s: float = 0.5
    max_width: float = math.inf

    def check(self) -> None:
        super().check()
        self._require(0.0 <= self.growth_per_s < math.inf, f"growth_per_s must be >= 0 and finite, got {self.growth_per_s}")
        self._require(self.max_width >= 0.0, f"max_width must be >= 0, got {self.max_width}")

    def faulty(self, value: float, t: float) -> float:
        width = min(self.growth_per_s * (t - self.start_s), self.max_width)
        if abs(value) <= width:
            return 0.0
        return value - math.copysign(width, value)

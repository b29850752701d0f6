"""What sensor and actuator faults share: an instrument stage that acts only inside its window.

A stage is an :class:`~plant_emulators.instruments.base.Instrument` (so a chain holds it like any
other, and it gets its own random stream by its path, ``sensor/<name>/<kind>#0``, leaving every
other instrument's stream alone) with the window's two fields. Outside ``[start_s, start_s +
duration_s)`` it passes the value through unchanged (:meth:`WindowedStage.passing` may keep what
it needs from it); inside, :meth:`WindowedStage.faulty` makes the value.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

from plant_emulators.instruments import Instrument


@dataclass
class WindowedStage(Instrument):
    """A fault stage.

    Parameters
    ----------
    start_s : float
        First tick at or after this time (s) is faulty.
    duration_s : float
        Length of the window (s); inf: for ever.
    """

    #: inf is "for ever" (the instruments' bound on number fields does not apply to it).
    unbounded: typing.ClassVar[tuple[str, ...]] = ("duration_s",)

    start_s: float = 0.0
    duration_s: float = math.inf

    def check(self) -> None:
        self._require(self.start_s >= 0.0, f"start_s must be >= 0 s, got {self.start_s}")
        self._require(self.duration_s > 0.0, f"duration_s must be > 0 s, got {self.duration_s}")

    def reset(self, rng) -> None:
        self._end = self.start_s + self.duration_s
        self._last = math.nan
        self._rng = rng

    def __call__(self, value: float, t: float) -> float:
        if self.start_s <= t < self._end:
            return self.faulty(value, t)
        return self.passing(value, t)

    def passing(self, value: float, t: float) -> float:
        """Outside the window: the value itself; remembers it as the last good one."""
        self._last = value
        return value

    def faulty(self, value: float, t: float) -> float:
        raise NotImplementedError

    def held(self, value: float) -> float:
        """The last value seen before the window (the value itself if the window opens the run)."""
        if math.isnan(self._last):
            self._last = value
        return self._last

"""Scenario events: the only thing that changes a plant's values during a run (libcosim's
"manipulators"). A disturbance that starts at t switches tunable plant parameters exactly at
tick round(t / dt).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from plant_emulators.plant import Plant


class ScenarioError(ValueError):
    """An event at a time that is not a number ≥ 0, or with no parameters."""


@dataclass(frozen=True)
class ScenarioEvent:
    """At ``at_s`` (s), set the tunable plant parameters ``params``; ``name`` says why."""

    at_s: float
    params: Mapping[str, float | int]
    name: str = ""


class Scenario:
    """Events sorted by tick; :meth:`apply` sets the ones due at tick k.

    Parameters
    ----------
    events : sequence of ScenarioEvent
        Events to apply; several may fall on one tick (applied in the given order).
    period_s : float
        The tick period dt; event i is due at tick round(at_s / dt).
    """

    def __init__(self, events: Sequence[ScenarioEvent], period_s: float) -> None:
        for ev in events:
            if not (ev.at_s >= 0.0):
                raise ScenarioError(f"scenario event {ev.name!r}: time must be >= 0 s, got {ev.at_s!r}")
        ticks = [round(ev.at_s / period_s) for ev in events]
        order = sorted(range(len(events)), key=lambda i: ticks[i])
        self.ticks = tuple(ticks[i] for i in order)
        self.events = tuple(ScenarioEvent(events[i].at_s, MappingProxyType(dict(events[i].params)), events[i].name)
                            for i in order)
        self._next = 0

    def reset(self) -> None:
        """Back to the first event."""
        self._next = 0

    @property
    def next_tick(self) -> int:
        """The tick of the next event (-1 when there is none left)."""
        return self.ticks[self._next] if self._next < len(self.ticks) else -1

    def apply(self, k: int, plant: Plant) -> None:
        """Set the parameters of every event due at tick ``k`` (events missed earlier too)."""
        while self._next < len(self.ticks) and self.ticks[self._next] <= k:
            ev = self.events[self._next]
            if ev.params:
                plant.set_parameters(ev.params)
            self._next += 1

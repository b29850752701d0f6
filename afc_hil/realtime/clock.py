"""The clocks a :class:`~afc_hil.realtime.pacer.Pacer` reads and sleeps on.

A clock is anything with ``now_ns()`` (integer nanoseconds, monotonic) and
``sleep_ns(duration_ns)``. The rig and the controller use :class:`MonotonicClock`, whose
readings are ``CLOCK_MONOTONIC``: one clock for every process of the machine, so a
timestamp taken in the rig and one taken in the controller can be subtracted (latency is
measured, not estimated). Tests use :class:`SimulatedClock`, which only moves when it is
read, slept on or advanced, so a pacer driven by it is deterministic.
"""

from __future__ import annotations

import time
from typing import Protocol

__all__ = ["Clock", "MonotonicClock", "SimulatedClock"]


class Clock(Protocol):
    """What the pacer needs of a clock."""

    def now_ns(self) -> int:
        """The current time in integer nanoseconds (monotonic, arbitrary origin)."""
        ...

    def sleep_ns(self, duration_ns: int) -> None:
        """Block the calling thread for about ``duration_ns`` (it may overshoot)."""
        ...


class MonotonicClock:
    """The machine's monotonic clock (``time.monotonic_ns``, ``CLOCK_MONOTONIC`` on Linux),
    shared by every process, with ``time.sleep`` for the coarse part of a wait."""

    now_ns = staticmethod(time.monotonic_ns)

    @staticmethod
    def sleep_ns(duration_ns: int) -> None:
        """Sleep ``duration_ns`` nanoseconds (the kernel may wake the thread later)."""
        time.sleep(duration_ns * 1e-9)


class SimulatedClock:
    """A deterministic clock for tests: time moves only by reading, sleeping or
    :meth:`advance`.

    Parameters
    ----------
    start_ns : int
        The first reading.
    read_cost_ns : int
        How far each :meth:`now_ns` call moves time (> 0, so that a spin loop on this
        clock ends).
    oversleep_ns : int
        How much later than asked every :meth:`sleep_ns` wakes (the kernel's lateness).
    """

    def __init__(self, start_ns: int = 0, read_cost_ns: int = 100, oversleep_ns: int = 0) -> None:
        if read_cost_ns <= 0:
            raise ValueError(f"read_cost_ns must be > 0 (a spin loop would never end), got {read_cost_ns}")
        if oversleep_ns < 0:
            raise ValueError(f"oversleep_ns must be >= 0, got {oversleep_ns}")
        self._now_ns = int(start_ns)
        self.read_cost_ns = int(read_cost_ns)
        self.oversleep_ns = int(oversleep_ns)
        self.sleeps: list[int] = []  #: every duration asked of :meth:`sleep_ns`, in order

    def now_ns(self) -> int:
        """Return the current time, then move it on by ``read_cost_ns``."""
        now = self._now_ns
        self._now_ns += self.read_cost_ns
        return now

    def sleep_ns(self, duration_ns: int) -> None:
        """Move time on by ``duration_ns + oversleep_ns`` (a negative duration sleeps 0)."""
        self.sleeps.append(duration_ns)
        self._now_ns += max(0, duration_ns) + self.oversleep_ns

    def advance(self, duration_ns: int) -> None:
        """Move time on by ``duration_ns`` (>= 0): the work of a tick."""
        if duration_ns < 0:
            raise ValueError(f"a clock cannot go back: advance({duration_ns})")
        self._now_ns += duration_ns

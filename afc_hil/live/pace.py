"""Pacing the co-simulation to a multiple of real time, so that a person can watch it.

Tick k (experiment time :math:`t_k = kT`) is released at the absolute deadline

.. math:: D_k = W_0 + t_k / p

on the monotonic clock, where :math:`W_0` is the wall time at the run's start and :math:`p`
the pace (1: real time, 2: twice as fast, 0.5: half). Each deadline is computed from
:math:`t_k` afresh, never as a running sum, so a slow tick makes the next ones run back to back
until the run has caught up, and there is no drift. Between deadlines the thread sleeps (no
spin: a watcher needs no microseconds).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

from afc_hil.live.server import LiveServer

#: The live-only channel of a paced run: how late each tick was released.
PACE_TIMING_FIELDS = ("scheduled_ns", "woke_ns", "lateness_us")


class PaceError(ValueError):
    """A pace that is not a finite number > 0."""


class PaceObserver:
    """Observer that holds each tick until its deadline :math:`D_k` (put it first).

    Parameters
    ----------
    pace : float
        Experiment seconds per wall-clock second (> 0).
    server : LiveServer, optional
        Also publish each tick's lateness on the live-only channel ``/timing``
        (``scheduled_ns``, ``woke_ns``, ``lateness_us``; it is not in the session file).
    """

    def __init__(self, pace: float, server: LiveServer | None = None) -> None:
        if not (isinstance(pace, (int, float)) and math.isfinite(pace) and pace > 0):
            raise PaceError(f"--pace must be a number > 0 (experiment s per wall-clock s), got {pace!r}")
        self.pace, self.server = float(pace), server
        self.t0_ns: int | None = None
        self.late_ticks = 0
        self.max_lateness_us = 0.0

    def start(self, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]]) -> None:
        self.t0_ns = time.monotonic_ns()

    def deadline_ns(self, t: float) -> int:
        """:math:`D_k = W_0 + t_k/p` in ns."""
        return self.t0_ns + round(t * 1e9 / self.pace)

    def record_rows(self, t: float, rows: tuple) -> None:
        self._wait(t)

    def record(self, t: float, messages) -> None:
        self._wait(t)

    def finish(self) -> None:
        """Nothing to close."""

    def _wait(self, t: float) -> None:
        deadline = self.deadline_ns(t)
        ahead = deadline - time.monotonic_ns()
        if ahead > 0:
            time.sleep(ahead / 1e9)
        woke = time.monotonic_ns()
        lateness_us = (woke - deadline) / 1e3
        if ahead <= 0:
            self.late_ticks += 1
        self.max_lateness_us = max(self.max_lateness_us, lateness_us)
        if self.server is not None:
            self.server.publish_row(t, "/timing", PACE_TIMING_FIELDS, (deadline, woke, lateness_us))

"""The real-time tick: absolute deadlines from one monotonic start, a sleep to just before
each deadline and a spin to it, and the overrun policy.

Deadlines. Tick ``k`` (an integer from 0) is due at

.. math:: S_k = t_0 + \\lfloor k P \\rfloor

where ``P`` is the period in nanoseconds as the exact rational the decimal period stands for
(``0.01`` s is exactly 10 000 000 ns). Each deadline is computed from ``k`` afresh, never by
adding periods to a running sum, so there is no drift: :math:`S_k` is within 1 ns of
:math:`t_0 + kP` for every ``k``, and exactly on it when ``P`` is a whole number of ns.

Waiting. :meth:`Pacer.wait` sleeps until ``spin_margin_s`` before :math:`S_k` (the kernel may
wake the thread late by up to about a millisecond without ``SCHED_FIFO``), then reads the clock
in a loop until it reaches :math:`S_k`. It returns the lateness :math:`L_k = W_k - S_k` of the
wake-up :math:`W_k`.

Overruns (counted in :meth:`Pacer.finish`, where the tick ends at :math:`F_k`):

- a tick **overruns** when it ends after the next tick's deadline, :math:`F_k > S_{k+1}`,
  i.e. lateness plus execution time exceeds the period. This covers both an execution
  longer than a period and a wake-up later than the next deadline;
- a tick is **missed** when already its wake-up is after the next deadline,
  :math:`W_k > S_{k+1}` (its deadline had passed by more than a period when it was
  reached). A missed tick is also an overrun. Ticks are never skipped: a late loop runs the
  ticks it owes back to back (each one late, so each one counted) until it has caught up.

Halting. Overruns of ticks ``k < grace_ticks`` (start-up: imports warming, caches, first
frames) are counted but never halt. After that, ``max_consecutive_overruns`` overruns of
consecutive ticks, all ``k >= grace_ticks``, set :attr:`Pacer.halt` to a
:class:`HaltDecision` (sticky); a tick that does not overrun resets the streak. The pacer
keeps pacing after a halt decision: stopping, or putting the actuator in its safe state, is
the caller's decision.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from afc_hil.realtime.clock import Clock, MonotonicClock
from afc_hil.realtime.handoff import DropNewestQueue
from afc_hil.realtime.timing import TimingRecord

__all__ = ["HaltDecision", "Pacer", "PacerConfig", "period_ns_exact"]

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class PacerConfig:
    """How a pacer paces and when it gives up.

    Parameters
    ----------
    period_s : float
        The tick period in seconds (> 0).
    spin_margin_s : float
        How long before each deadline the sleep ends and the spin starts (>= 0, < period).
    grace_ticks : int
        Ticks ``0 .. grace_ticks-1`` whose overruns are counted but never halt.
    max_consecutive_overruns : int
        The number ``N`` of consecutive overruns after the grace period that halts (>= 1).
    """

    period_s: float
    spin_margin_s: float = 0.0005
    grace_ticks: int = 100
    max_consecutive_overruns: int = 3

    def __post_init__(self) -> None:
        if not (isinstance(self.period_s, (int, float)) and math.isfinite(self.period_s) and self.period_s > 0):
            raise ValueError(f"period_s must be a finite number > 0, got {self.period_s!r}")
        if not (math.isfinite(self.spin_margin_s) and 0 <= self.spin_margin_s < self.period_s):
            raise ValueError(f"spin_margin_s must be >= 0 and < period_s ({self.period_s}), "
                             f"got {self.spin_margin_s!r}")
        _check_count("grace_ticks", self.grace_ticks, minimum=0)
        _check_count("max_consecutive_overruns", self.max_consecutive_overruns, minimum=1)


def _check_count(name: str, value: object, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")


def period_ns_exact(period_s: float) -> Fraction:
    """The period in nanoseconds as the exact rational of its decimal (shortest repr).

    ``0.01`` gives ``10000000``, not the binary float's ``10000000.000000000208...``.
    """
    return Fraction(repr(float(period_s))) * NS_PER_S


@dataclass(frozen=True)
class HaltDecision:
    """The pacer's verdict that real time is lost.

    Attributes
    ----------
    tick : int
        The tick whose overrun completed the streak.
    consecutive_overruns : int
        The length of the streak (the configured ``N``).
    reason : str
        A sentence for the log and the session.
    """

    tick: int
    consecutive_overruns: int
    reason: str


class Pacer:
    """Runs tick ``k`` at :math:`t_0 + \\lfloor kP \\rfloor` on ``clock`` and keeps the
    overrun counts (see the module's docstring for the policy).

    Parameters
    ----------
    config : PacerConfig
        Period, spin margin, grace period, halt threshold.
    clock : Clock, optional
        The clock to read and sleep on; :class:`MonotonicClock` by default.

    Examples
    --------
    >>> from afc_hil.realtime.clock import SimulatedClock
    >>> pacer = Pacer(PacerConfig(period_s=0.01), clock=SimulatedClock())
    >>> pacer.start(t0_ns=1_000)
    >>> pacer.deadline_ns(3)
    30001000
    """

    def __init__(self, config: PacerConfig, clock: Clock | None = None) -> None:
        self.config = config
        self.clock: Clock = clock if clock is not None else MonotonicClock()
        period = period_ns_exact(config.period_s)
        self._num, self._den = period.numerator, period.denominator
        self._margin_ns = round(config.spin_margin_s * NS_PER_S)
        self.t0_ns: int | None = None
        self.overruns = 0  #: ticks that ended after the next tick's deadline
        self.missed = 0  #: ticks woken after the next tick's deadline (also overruns)
        self.consecutive_overruns = 0  #: the current streak after the grace period
        self.halt: HaltDecision | None = None  #: set (once) when the streak reaches N
        self._tick: int | None = None  # the tick waited for and not finished yet
        self._last_tick = -1
        self._woke_ns = 0

    def start(self, t0_ns: int | None = None) -> None:
        """Fix :math:`t_0` (now by default; a shared value lets two processes tick together)."""
        self.t0_ns = self.clock.now_ns() if t0_ns is None else int(t0_ns)

    def deadline_ns(self, k: int) -> int:
        """:math:`S_k = t_0 + \\lfloor k P \\rfloor`, in integer nanoseconds."""
        if self.t0_ns is None:
            raise RuntimeError("the pacer has not been started: call start() first")
        return self.t0_ns + k * self._num // self._den

    def wait(self, k: int) -> int:
        """Block until the deadline of tick ``k``; return the wake-up's lateness in ns.

        Sleeps until ``spin_margin_s`` before the deadline, then spins on the clock. A tick
        whose deadline has passed returns at once with its (positive) lateness.
        """
        if k <= self._last_tick or self._tick is not None:
            raise ValueError(f"wait({k}): ticks must increase and each wait needs its finish "
                             f"(last finished {self._last_tick}, open {self._tick})")
        deadline = self.deadline_ns(k)
        clock = self.clock
        ahead = deadline - self._margin_ns - clock.now_ns()
        if ahead > 0:
            clock.sleep_ns(ahead)
        now = clock.now_ns()
        while now < deadline:
            now = clock.now_ns()
        self._tick, self._woke_ns = k, now
        return now - deadline

    def finish(self, k: int) -> TimingRecord:
        """End tick ``k`` (now): count an overrun if it ended after the next deadline, apply
        the halt policy and return the tick's :class:`TimingRecord`."""
        if k != self._tick:
            raise ValueError(f"finish({k}) without wait({k}) (open tick: {self._tick})")
        end = self.clock.now_ns()
        scheduled, woke = self.deadline_ns(k), self._woke_ns
        next_deadline = self.deadline_ns(k + 1)
        if end > next_deadline:
            self._count_overrun(k, woke > next_deadline, end - next_deadline)
        elif k >= self.config.grace_ticks:
            self.consecutive_overruns = 0
        self._tick, self._last_tick = None, k
        return TimingRecord(k, scheduled, woke, woke - scheduled, end - woke, self.overruns)

    def _count_overrun(self, k: int, missed: bool, excess_ns: int) -> None:
        self.overruns += 1
        self.missed += missed
        if k < self.config.grace_ticks:
            return
        self.consecutive_overruns += 1
        n = self.config.max_consecutive_overruns
        if self.consecutive_overruns >= n and self.halt is None:
            self.halt = HaltDecision(k, self.consecutive_overruns, (
                f"{self.consecutive_overruns} consecutive overruns ending at tick {k} "
                f"(period {self.config.period_s * 1e3:g} ms; the last tick ended "
                f"{excess_ns / 1e3:.0f} us after the next deadline): real time is lost"))

    def time_left_ns(self) -> int:
        """Nanoseconds from now to the deadline of the tick after the last finished one
        (negative when it has passed): the idle time available for housekeeping."""
        return self.deadline_ns(self._last_tick + 1) - self.clock.now_ns()

    def run(self, tick: Callable[[int], object], n_ticks: int,
            records: DropNewestQueue[TimingRecord] | None = None, stop_on_halt: bool = True) -> int:
        """Run ``tick(k)`` for ``k = 0 .. n_ticks-1`` in real time (starting the pacer if it
        was not), queueing each :class:`TimingRecord` in ``records``; return the number of
        ticks run (fewer than ``n_ticks`` when a halt decision stopped the loop)."""
        if self.t0_ns is None:
            self.start()
        first = self._last_tick + 1
        for k in range(first, first + n_ticks):
            self.wait(k)
            tick(k)
            record = self.finish(k)
            if records is not None:
                records.put(record)
            if stop_on_halt and self.halt is not None:
                return k - first + 1
        return n_ticks

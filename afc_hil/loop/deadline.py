"""A per-tick wall-time deadline for co-simulation: a tick that takes too long stops the run.

A user's controller that sleeps, waits on a socket or loops for ever would hang co-simulation
(nothing else bounds a tick's wall time). :class:`TickWatchdog` is a thread that samples the
plant's clock (``plant.time``, which every tick advances: no cost on the hot path) every
quarter of the deadline; when it has not moved for ``deadline_s`` of wall time it sends a
signal to the run's main thread, whose handler raises :class:`DeadlineExceeded` where the
main thread is (a ``time.sleep``, a blocking read or Python code of the controller; the
master then names the tick, the time and the side). Native code that never returns to the
interpreter cannot be interrupted this way (a user FMU is in its own process, see
:mod:`afc_hil.experiment.supervised`, so its wait can).

    with TickWatchdog(plant, dt, n_ticks, TickDeadline(1.0), "run of controller 'my.mod:Pd'") as dog:
        ...           # dog.arm() when the ticks begin (after the observers started)

The first tick gets :attr:`TickDeadline.first_tick_s` (at least): it includes a controller's
first-use imports and caches. Only the main thread can take the signal: elsewhere (a thread
pool's worker) the watchdog is off.

The sampling thread is the process's one watcher (:class:`_Watcher`, started at the first
``arm``, and anew in a forked child), not a thread per run: arming and stopping a run's
watchdog is a lock and a notify, where a thread's start and join cost ~0.3 ms of every run
(docs/performance.md, round 8).
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from dataclasses import dataclass

from afc_hil.loop.errors import RunError

__all__ = ["DEFAULT_TICK_DEADLINE_S", "DeadlineExceeded", "TickDeadline", "TickWatchdog"]

#: Wall-time seconds a co-simulation tick may take by default (docs/user_models.md).
DEFAULT_TICK_DEADLINE_S = 1.0
#: The signal the watchdog interrupts the main thread with (its default action is to ignore
#: it, so one arriving after the watchdog stopped is harmless).
INTERRUPT = signal.SIGURG


class DeadlineExceeded(RunError):
    """A tick took longer than its wall-time deadline."""


@dataclass(frozen=True)
class TickDeadline:
    """The deadline of a tick.

    Attributes
    ----------
    seconds : float
        Wall time a tick may take (``[run] tick_deadline_s`` / ``--tick-deadline``); ``inf``: none.
    first_tick_s : float
        Wall time tick 0 may take at least (first-use imports, caches).
    """

    seconds: float = DEFAULT_TICK_DEADLINE_S
    first_tick_s: float = 10.0

    def __post_init__(self) -> None:
        if not (isinstance(self.seconds, (int, float)) and not isinstance(self.seconds, bool) and self.seconds > 0
                and not math.isnan(self.seconds)):
            raise ValueError(f"tick_deadline_s must be a number of seconds > 0 (or inf for none), got {self.seconds!r}")

    @property
    def active(self) -> bool:
        return math.isfinite(self.seconds)


class TickWatchdog:
    """The thread that interrupts a tick overrunning its deadline (see the module's docstring).

    Parameters
    ----------
    plant : Plant
        Whose ``time`` advances by ``dt`` each tick.
    dt : float
        The tick's period (s of experiment time).
    n_ticks : int
        The run's ticks (the watchdog stops itself after the last one).
    deadline : TickDeadline
    culprit : str
        What runs the ticks (``"run of controller 'pkg.mod:Pd' on plant 'Toy'"``), for the message.
    """

    def __init__(self, plant, dt: float, n_ticks: int, deadline: TickDeadline, culprit: str) -> None:
        self.plant, self.dt, self.n_ticks, self.deadline, self.culprit = plant, dt, n_ticks, deadline, culprit
        self._stop = threading.Event()
        self._armed = False
        self._previous = None
        self._main = threading.main_thread().ident
        self._overrun: tuple[int, float] | None = None  # (tick, wall s) of the last signal sent
        self._last_time, self._since = math.nan, 0.0  # the plant's time last seen, and since when (monotonic s)

    def arm(self) -> None:
        """Start watching (from the main thread, when the ticks begin); off if not possible."""
        if not self.deadline.active or threading.get_ident() != self._main or self._armed:
            return
        self._previous = signal.signal(INTERRUPT, self._interrupt)
        self._armed = True
        _WATCHER.watch(self)

    def stop(self) -> None:
        """Stop watching and put the signal's previous handler back (no signal of this watchdog
        is sent once this returns)."""
        self._stop.set()
        if self._armed:
            _WATCHER.unwatch(self)
            self._armed = False
            signal.signal(INTERRUPT, self._previous if self._previous is not None else signal.SIG_DFL)

    @property
    def poll_s(self) -> float:
        """How often the watcher samples the plant's clock: a quarter of the deadline, at most 0.25 s."""
        return min(self.deadline.seconds / 4, 0.25)

    def __enter__(self) -> "TickWatchdog":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def message(self, tick: int, waited_s: float) -> str:
        """What :class:`DeadlineExceeded` says."""
        allowed = self._allowed(tick)
        return (f"tick {tick} took more than {allowed:g} s of wall time (still running after {waited_s:.3g} s) "
                f"in the {self.culprit}: the tick deadline ([run] tick_deadline_s, --tick-deadline) is "
                f"{self.deadline.seconds:g} s; raise it if that is what this controller needs")

    def _allowed(self, tick: int) -> float:
        return max(self.deadline.seconds, self.deadline.first_tick_s) if tick == 0 else self.deadline.seconds

    def _tick(self) -> int:
        return int(round(self.plant.time / self.dt))

    def begin(self) -> None:
        """The watcher's first sample (it calls this when it takes the watchdog on)."""
        self._last_time, self._since = self.plant.time, time.monotonic()

    def check(self) -> bool:
        """One sample of the plant's clock (the watcher calls this every :attr:`poll_s`): if it
        has not moved for longer than the tick may take, signal the main thread (and again
        after another deadline if the tick carries on). False once the last tick is done.
        """
        now, t = time.monotonic(), self.plant.time
        if t != self._last_time:
            self._last_time, self._since = t, now
            return self._tick() < self.n_ticks
        if now - self._since > self._allowed(self._tick()):
            self._overrun = (self._tick(), now - self._since)
            signal.pthread_kill(self._main, INTERRUPT)
            self._since = now  # caught and carried on? then again after another deadline
        return True

    def _interrupt(self, signum, frame) -> None:
        overrun, self._overrun = self._overrun, None
        if overrun is not None and not self._stop.is_set():
            raise DeadlineExceeded(self.message(*overrun))


class _Watcher:
    """The process's one thread that samples the armed watchdogs (see the module docstring).

    :meth:`watch` and :meth:`unwatch` hold the lock the thread samples under, so once
    ``unwatch`` returns no signal of that watchdog is sent.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget every watchdog and the thread (a forked child has neither its parent's thread
        nor, perhaps, a lock that thread held at the fork)."""
        self._lock = threading.Condition()
        self._dogs: list[TickWatchdog] = []
        self._thread: threading.Thread | None = None

    def watch(self, dog: TickWatchdog) -> None:
        with self._lock:
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(target=self._run, name="afc-hil-tick-deadline", daemon=True)
                self._thread.start()
            dog.begin()
            self._dogs.append(dog)
            self._lock.notify()

    def unwatch(self, dog: TickWatchdog) -> None:
        with self._lock:
            if dog in self._dogs:
                self._dogs.remove(dog)
                self._lock.notify()

    def _run(self) -> None:
        with self._lock:
            while True:
                if not self._dogs:
                    self._lock.wait()
                    continue
                self._lock.wait(min(dog.poll_s for dog in self._dogs))
                self._dogs = [dog for dog in self._dogs if dog.check()]


_WATCHER = _Watcher()
os.register_at_fork(after_in_child=_WATCHER.reset)

"""The tick watchdog's one watching thread per process (afc_hil.loop.deadline, round 8 of
docs/performance.md): runs share it, a stalled tick is still interrupted, a stopped watchdog
never signals, two armed at once are both watched, a forked child gets a watcher of its own."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from afc_hil.loop.deadline import INTERRUPT, DeadlineExceeded, TickDeadline, TickWatchdog

DEADLINE = TickDeadline(0.2, first_tick_s=0.2)


class StalledPlant:
    """A plant whose clock stands at tick 3 (as a plant whose controller hangs)."""

    time = 0.03


class MovingPlant:
    """A plant whose clock moves whenever it is read (as a plant whose ticks run)."""

    def __init__(self) -> None:
        self._t = 0.0

    @property
    def time(self) -> float:
        self._t += 0.01
        return self._t


def watchdog(plant, deadline: TickDeadline = DEADLINE, n_ticks: int = 1_000_000) -> TickWatchdog:
    return TickWatchdog(plant, 0.01, n_ticks, deadline, "run of controller 'test'")


def watcher_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "afc-hil-tick-deadline"]


def sleep_until_interrupted(seconds: float) -> float:
    """Sleep ``seconds`` in slices; the wall time slept when DeadlineExceeded came (or raise)."""
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        time.sleep(0.01)
    raise AssertionError(f"no DeadlineExceeded within {seconds} s")


def test_a_stalled_tick_is_interrupted_naming_its_tick():
    with watchdog(StalledPlant()) as dog:
        dog.arm()
        with pytest.raises(DeadlineExceeded, match=r"tick 3 took more than 0.2 s .* run of controller 'test'"):
            sleep_until_interrupted(10.0)


def test_runs_one_after_the_other_share_one_watching_thread():
    seen = []
    for _ in range(3):
        with watchdog(MovingPlant()) as dog:
            dog.arm()
            seen.extend(watcher_threads())
    assert len(seen) == 3 and len(set(seen)) == 1 and seen[0].is_alive()
    assert len(watcher_threads()) == 1  # still there, waiting for the next run


def test_a_stopped_watchdog_never_signals_and_its_handler_is_put_back():
    signals = []

    def count(signum, frame):
        signals.append(signum)

    previous = signal.signal(INTERRUPT, count)
    try:
        dog = watchdog(StalledPlant())
        dog.arm()
        assert signal.getsignal(INTERRUPT) != count
        dog.stop()
        assert signal.getsignal(INTERRUPT) == count
        time.sleep(4 * DEADLINE.seconds)  # well past the deadline of a plant that never moves
        assert signals == []  # a watchdog still sampled would have signalled (to this handler, now)
    finally:
        signal.signal(INTERRUPT, previous)


def test_the_inner_of_two_armed_watchdogs_stopping_leaves_the_outer_watching():
    with watchdog(StalledPlant()) as outer:
        outer.arm()
        with watchdog(MovingPlant(), TickDeadline(5.0)) as inner:
            inner.arm()
        with pytest.raises(DeadlineExceeded, match="tick 3"):
            sleep_until_interrupted(10.0)


def test_a_watchdog_whose_run_has_done_its_ticks_stops_being_sampled():
    plant = MovingPlant()
    with watchdog(plant, n_ticks=2) as dog:
        dog.arm()
        time.sleep(4 * dog.poll_s)
        reads = plant._t
        time.sleep(4 * dog.poll_s)
        assert plant._t == reads  # the watcher let it go after the last tick


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_has_a_watcher_of_its_own():
    with watchdog(MovingPlant()) as dog:  # the parent's watcher is running (and holds its lock at times)
        dog.arm()
        pid = os.fork()
        if pid == 0:  # the child: its parent's thread is not here; arming starts its own
            code = 1
            try:
                with watchdog(StalledPlant()) as mine:
                    mine.arm()
                    sleep_until_interrupted(10.0)
            except DeadlineExceeded:
                code = 0
            finally:
                os._exit(code)
        _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0

"""Period jitter of the real-time pacer (afc_hil.realtime) at 100 Hz with ~50 us of work per
tick, idle and with one core loaded by a busy process; prints JSON.

Per condition: jitter = |actual - scheduled| of each tick's start (the tick body's first clock
reading against its deadline) as median / p99 / max in microseconds, the pacer's own wake-up
lateness (its ``/timing`` figure), missed ticks, overruns, the tick's execution time and
the hand-off queue's drops. Conditions: ``idle``; ``loaded_same_core`` (a busy process pinned
to the pacer's core: under SCHED_FIFO the pacer preempts it); ``loaded_other_core`` (the busy
process on another core). The busy process is started and stopped by this script (in a
``finally``, and it exits by itself if this script dies). Then the highest of 200 Hz, 500 Hz,
1 kHz that holds p99 <= 100 us with no missed tick, idle (reported, not required).

The records go through a ``DropNewestQueue`` to a thread that drains it every 10 ms, set up
by ``helper_thread_setup`` (SCHED_FIFO one below the tick, on the other core); ``--plain-writer``
leaves it under SCHED_OTHER to show the GIL priority inversion that this avoids.

Usage: ``python benchmarks/pacing_jitter.py [--seconds 10] [--rate-seconds 5]
[--spin-margin-us 500] [--no-fifo] [--plain-writer]`` (``--no-fifo``: the figures of the
SCHED_OTHER fallback).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np

from afc_hil.realtime import (DropNewestQueue, Pacer, PacerConfig, TimingRecord, collect_if_idle,
                              helper_thread_setup, realtime_setup)

WORK_S = 50e-6
JITTER_TARGET_US = 100.0
RATES_HZ = (200, 500, 1000)
#: A busy loop that stops by itself when its parent is gone (even after a SIGKILL of it).
BUSY_LOOP = "import os\nppid = os.getppid()\nwhile os.getppid() == ppid:\n    for _ in range(100000): pass\n"


def calibrated_work(target_s: float = WORK_S) -> Callable[[int], float]:
    """A tick body of arithmetic that takes about ``target_s`` on this machine (best of 50)."""
    def work(n: int) -> float:
        acc = 0.0
        for i in range(n):
            acc += (i * 0.5) % 7.0
        return acc

    best = min(_duration(work, 10_000) for _ in range(50))
    n = max(1, round(10_000 * target_s / best))
    return lambda k: work(n)


def _duration(fn: Callable[[int], float], n: int) -> float:
    t0 = time.perf_counter()
    fn(n)
    return time.perf_counter() - t0


class Drainer:
    """The writer side: a thread that drains the pacer's record queue every 10 ms."""

    def __init__(self, queue: DropNewestQueue[TimingRecord], setup: Callable[[], object]) -> None:
        self.queue, self.records, self.setup = queue, [], setup
        self._stop, self._ready = threading.Event(), threading.Event()
        self._thread = threading.Thread(target=self._serve, name="timing-writer", daemon=True)
        self._thread.start()
        self._ready.wait()

    def _serve(self) -> None:
        self.report = self.setup()
        self._ready.set()
        while not self._stop.wait(0.01):
            self.records.extend(self.queue.drain())

    def take(self) -> list[TimingRecord]:
        """Everything drained so far (and what is still queued), emptying the store."""
        self.records.extend(self.queue.drain())
        out, self.records = self.records, []
        return out

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()


@contextmanager
def busy_core(core: int | None) -> Iterator[int | None]:
    """A busy process pinned to ``core`` for the block (none if ``core`` is None); always stopped."""
    if core is None:
        yield None
        return
    proc = subprocess.Popen([sys.executable, "-c", BUSY_LOOP])
    try:
        os.sched_setaffinity(proc.pid, {core})
        time.sleep(0.2)  # let it get going
        yield proc.pid
    finally:
        proc.kill()
        proc.wait()


def run_condition(rate_hz: float, seconds: float, margin_s: float, drainer: Drainer,
                  work: Callable[[int], float]) -> dict[str, object]:
    """Pace ``work`` at ``rate_hz`` for ``seconds``; the jitter figures of the run."""
    pacer = Pacer(PacerConfig(period_s=1.0 / rate_hz, spin_margin_s=min(margin_s, 0.5 / rate_hz),
                              grace_ticks=0, max_consecutive_overruns=10**9))
    drainer.take()
    dropped0 = drainer.queue.dropped

    n = round(seconds * rate_hz)
    starts = np.zeros(n, dtype=np.int64)  # the tick body's own first clock reading

    def tick(k: int) -> None:
        starts[k] = time.monotonic_ns()
        work(k)

    pacer.start(time.monotonic_ns() + 10_000_000)
    for k in range(n):
        pacer.wait(k)
        tick(k)
        drainer.queue.put(pacer.finish(k))
        collect_if_idle(pacer, budget_s=margin_s + 0.0005)
    time.sleep(0.03)
    records = drainer.take()
    scheduled = np.array([pacer.deadline_ns(k) for k in range(n)], dtype=np.int64)
    jitter_us = np.abs(starts - scheduled) / 1e3
    lateness_us = np.array([r.lateness_ns for r in records]) / 1e3
    exec_us = np.array([r.exec_ns for r in records]) / 1e3
    return {
        "rate_hz": rate_hz, "ticks": n, "records": len(records),
        "jitter_us": _stats(jitter_us), "pacer_lateness_us": _stats(lateness_us),
        "exec_us_median": _r(np.median(exec_us)), "missed_ticks": pacer.missed,
        "overruns": pacer.overruns, "queue_drops": drainer.queue.dropped - dropped0,
    }


def _stats(us: np.ndarray) -> dict[str, float]:
    return {"median": _r(np.median(us)), "p99": _r(np.percentile(us, 99)), "max": _r(us.max())}


def _r(x: float) -> float:
    return round(float(x), 1)


def holds(result: dict[str, object]) -> bool:
    """p99 jitter <= 100 us and no missed tick."""
    return result["jitter_us"]["p99"] <= JITTER_TARGET_US and result["missed_ticks"] == 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="seconds per 100 Hz condition")
    parser.add_argument("--rate-seconds", type=float, default=5.0, help="seconds per rate tried")
    parser.add_argument("--spin-margin-us", type=float, default=500.0)
    parser.add_argument("--no-fifo", action="store_true", help="do not ask for SCHED_FIFO (the fallback's figures)")
    parser.add_argument("--plain-writer", action="store_true",
                        help="leave the thread draining the records under SCHED_OTHER (shows the GIL inversion)")
    args = parser.parse_args()
    if args.seconds <= 0 or args.rate_seconds <= 0:
        parser.error("--seconds and --rate-seconds must be > 0")
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # so that the busy process is stopped
    work = calibrated_work()
    queue: DropNewestQueue[TimingRecord] = DropNewestQueue(8192)
    drainer = Drainer(queue, lambda: None) if args.plain_writer else None  # created before: not inherited
    report = realtime_setup(fifo=not args.no_fifo)
    own = sorted(os.sched_getaffinity(0))
    others = sorted(set(range(os.cpu_count() or 1)) - set(own))
    if drainer is None:  # the house way: SCHED_FIFO one below the tick, on another core
        drainer = Drainer(queue, lambda: helper_thread_setup(report, cpu=others[0] if others else None))
    margin = args.spin_margin_us * 1e-6
    conditions = {"idle": None, "loaded_same_core": own[-1], "loaded_other_core": others[0] if others else None}
    results: dict[str, object] = {}
    for name, core in conditions.items():
        if name != "idle" and core is None:
            results[name] = {"skipped": "no such core on this machine"}
            continue
        with busy_core(core):
            results[name] = run_condition(100.0, args.seconds, margin, drainer, work) | {"load_core": core}
    rates = {str(r): run_condition(float(r), args.rate_seconds, margin, drainer, work) for r in RATES_HZ}
    drainer.stop()
    held = [int(r) for r, res in rates.items() if holds(res)]
    print(json.dumps({
        "machine": {"cores": os.cpu_count(), "kernel": platform.release(), "python": platform.python_version(),
                    "loadavg_1min_at_end": round(os.getloadavg()[0], 2)},
        "writer_thread": "SCHED_OTHER, unpinned (--plain-writer)" if drainer.report is None
                         else drainer.report.summary(),
        "realtime": ({"policy": report.policy, "priority": report.priority, "sched_fifo": report.fifo,
                      "cpu_affinity": list(report.cpu_affinity), "memory_locked": report.memory_locked,
                      "gc_frozen_objects": report.gc_frozen_objects, "fallback": report.fallback}),
        "spin_margin_us": args.spin_margin_us, "work_us_target": WORK_S * 1e6,
        "conditions_100hz": results,
        "rates": {r: {k: v for k, v in res.items() if k in ("jitter_us", "missed_ticks", "overruns")}
                  | {"holds_p99_100us": holds(res)} for r, res in rates.items()},
        "highest_rate_holding_hz": max(held) if held else None,
    }, indent=1))


if __name__ == "__main__":
    main()

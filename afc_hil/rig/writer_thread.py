"""The thread that takes a node's tick records off its real-time thread and hands them to the
node's session (and the live view): one real-time priority below the tick, on the other core.

The tick only ``put``s into a :class:`~afc_hil.realtime.DropNewestQueue` (a full queue drops the
record and counts it); this thread drains it every 10 ms and once more after ``stop``.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

from afc_hil.realtime import DropNewestQueue, RealtimeReport, helper_thread_setup

#: How often the writer thread drains the queue (s).
DRAIN_INTERVAL_S = 0.01


def other_core(report: RealtimeReport) -> int | None:
    """A core that is not the tick's (None on a one-core machine)."""
    tick = set(report.cpu_affinity)
    others = [c for c in sorted(os.sched_getaffinity(0) | set(range(os.cpu_count() or 1))) if c not in tick]
    return others[0] if others else None


class WriterThread:
    """Drains ``records`` into ``sink`` until :meth:`stop`; ``report`` is the tick's real-time
    setup (None: no real-time scheduling asked, as in lockstep)."""

    def __init__(self, records: DropNewestQueue, sink: Callable[[object], None], name: str) -> None:
        self.records, self.sink = records, sink
        self.report: RealtimeReport | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._drain, name=name, daemon=True)

    def start(self, report: RealtimeReport | None) -> None:
        self.report = report
        self._thread.start()

    def stop(self) -> None:
        """Drain what is left, then end the thread."""
        self._stop.set()
        self._thread.join()

    def _drain(self) -> None:
        if self.report is not None:
            helper_thread_setup(self.report, cpu=other_core(self.report))
        while True:
            stopping = self._stop.is_set()
            for record in self.records.drain():
                self.sink(record)
            if stopping:
                return
            time.sleep(DRAIN_INTERVAL_S)

"""Real-time pacing for the rig and the controller processes (a leaf: standard library only).

- :class:`Pacer` / :class:`PacerConfig`: tick ``k`` at ``t0 + k*period`` (absolute
  deadlines), sleep-then-spin waits, the overrun policy (grace period, halt after N
  consecutive overruns) as a :class:`HaltDecision`;
- :func:`realtime_setup`: ``SCHED_FIFO``, pinning, memory lock and a frozen heap where
  permitted, a :class:`RealtimeReport` saying what was obtained; :func:`helper_thread_setup`
  for the process's other threads (they share the GIL with the tick: see
  :mod:`afc_hil.realtime.scheduling`);
- :func:`collect_if_idle`: garbage collection in the idle time before the next deadline;
- :class:`TimingRecord` and :class:`DropNewestQueue`: each tick's timing handed to the writer
  without waiting (a full queue drops the new record and counts it).
- :class:`MonotonicClock` (the machine's, shared by its processes) and :class:`SimulatedClock`
  (deterministic, for tests).

A loop::

    report = realtime_setup(cpu=1)
    records = DropNewestQueue(4096)        # a writer thread drains it, after
                                           # helper_thread_setup(report, cpu=0) in that thread
    pacer = Pacer(PacerConfig(period_s=0.01, max_consecutive_overruns=3))
    pacer.start()
    k = 0
    while pacer.halt is None:
        pacer.wait(k)
        do_tick(k)
        records.put(pacer.finish(k))
        collect_if_idle(pacer, budget_s=0.002)
        k += 1
"""

from afc_hil.realtime.clock import Clock, MonotonicClock, SimulatedClock
from afc_hil.realtime.gc_control import automatic_gc_disabled, collect_if_idle, freeze_heap
from afc_hil.realtime.handoff import DropNewestQueue
from afc_hil.realtime.pacer import HaltDecision, Pacer, PacerConfig, period_ns_exact
from afc_hil.realtime.scheduling import RealtimeReport, helper_thread_setup, realtime_setup
from afc_hil.realtime.timing import TIMING_FIELDS, TimingRecord

__all__ = [
    "Clock", "DropNewestQueue", "HaltDecision", "MonotonicClock", "Pacer", "PacerConfig",
    "RealtimeReport", "SimulatedClock", "TIMING_FIELDS", "TimingRecord", "automatic_gc_disabled",
    "collect_if_idle", "freeze_heap", "helper_thread_setup", "period_ns_exact", "realtime_setup",
]

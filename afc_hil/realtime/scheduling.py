"""Putting the calling thread in real-time conditions, as far as the machine permits.

:func:`realtime_setup` asks for ``SCHED_FIFO`` (with ``SCHED_RESET_ON_FORK``, so that
processes forked later, such as the session writer, run under the normal policy), pins the
thread to one core when there are two or more, locks the process's memory (no page of it
swapped out mid-tick) and freezes the heap of start-up (:func:`.gc_control.freeze_heap`).
It never raises because a feature is unavailable: it falls back, and the returned
:class:`RealtimeReport` says what was achieved and, in a sentence, what was not.

On Linux the scheduling policy and the affinity belong to a thread: call it from the thread
that will run the ticks, after start-up (imports, allocation, opening the bus), and before
starting threads that should not inherit the pinning.

Other threads of the process share the GIL with the tick. A helper thread under
``SCHED_OTHER`` (the one draining the timing records, say) that is preempted by an ordinary
busy process while it holds the GIL stalls the ``SCHED_FIFO`` tick until the kernel runs it
again: measured here as misses of 17-26 ms at 100 Hz with one core loaded. Such a thread
calls :func:`helper_thread_setup` first, so that it runs ``SCHED_FIFO`` one priority below
the tick and cannot be preempted by ordinary processes while it holds the GIL (the same
benchmark then has no miss).
"""

from __future__ import annotations

import ctypes
import os
import resource
from dataclasses import dataclass

from afc_hil.realtime.gc_control import freeze_heap

__all__ = ["RealtimeReport", "helper_thread_setup", "realtime_setup"]

#: The scheduling policies by their kernel number, for the report.
POLICY_NAMES: dict[int, str] = {
    getattr(os, name): name for name in ("SCHED_OTHER", "SCHED_BATCH", "SCHED_IDLE", "SCHED_FIFO", "SCHED_RR")
    if hasattr(os, name)
}
_RESET_ON_FORK = getattr(os, "SCHED_RESET_ON_FORK", 0)
_MCL_CURRENT, _MCL_FUTURE, _MCL_ONFAULT = 1, 2, 4  # <sys/mman.h> on Linux
FALLBACK_JITTER = "expect ~1 ms p99 jitter (milliseconds more when the machine is loaded)"


@dataclass(frozen=True)
class RealtimeReport:
    """What :func:`realtime_setup` obtained.

    Attributes
    ----------
    policy : str
        The thread's scheduling policy now (``"SCHED_FIFO"`` or the fallback's).
    priority : int
        Its static priority (0 under ``SCHED_OTHER``).
    cpu_affinity : tuple of int
        The cores it may run on now.
    memory_locked : bool
        Whether ``mlockall`` succeeded.
    gc_frozen_objects : int
        Objects moved to the permanent generation (0 if the heap was not frozen).
    fallback : str
        What was asked and not obtained, in sentences; empty when everything was.
    """

    policy: str
    priority: int
    cpu_affinity: tuple[int, ...]
    memory_locked: bool
    gc_frozen_objects: int
    fallback: str

    @property
    def fifo(self) -> bool:
        """Whether the thread runs under ``SCHED_FIFO``."""
        return self.policy == "SCHED_FIFO"

    def summary(self) -> str:
        """One line for the log."""
        cores = ",".join(map(str, self.cpu_affinity)) or "?"
        line = f"{self.policy} priority {self.priority} on core(s) {cores}"
        return f"{line}; {self.fallback}" if self.fallback else line


def realtime_setup(cpu: int | None = None, priority: int = 50, lock_memory: bool = True,
                   freeze_gc: bool = True, fifo: bool = True, pin: bool = True) -> RealtimeReport:
    """Ask for real-time conditions for the calling thread; fall back and say so.

    Parameters
    ----------
    cpu : int, optional
        The core to pin to; by default the highest-numbered allowed core when two or more
        are allowed (the rig and the controller on one machine should name different cores).
    priority : int
        The ``SCHED_FIFO`` priority (1..99).
    lock_memory : bool
        Try ``mlockall`` (skipped where the memory-lock limit would make later allocations fail).
    freeze_gc : bool
        Freeze the heap and disable automatic garbage collection (:func:`.freeze_heap`).
    fifo : bool
        Ask for ``SCHED_FIFO`` (``False``: stay under the current policy, and say so).
    pin : bool
        Pin to a core (``False``: keep the current affinity).

    Returns
    -------
    RealtimeReport
    """
    _check_arguments(cpu, priority)
    notes = [_set_fifo(priority) if fifo else _not_asked(), _pin(cpu) if pin else None, _lock_memory() if lock_memory else None]
    frozen = freeze_heap() if freeze_gc else 0
    policy, prio = _current_policy()
    return RealtimeReport(policy, prio, _current_affinity(), lock_memory and notes[2] is None,
                          frozen, " ".join(n for n in notes if n))


def helper_thread_setup(tick: RealtimeReport, cpu: int | None = None) -> RealtimeReport:
    """Real-time conditions for a helper thread of the tick's process (call it in that thread).

    ``SCHED_FIFO`` one priority below the tick's if the tick obtained it (else the tick's
    fallback policy), pinned to ``cpu`` if given; no memory lock or heap freeze (process-wide,
    done by the tick's :func:`realtime_setup`).
    """
    return realtime_setup(cpu=cpu, priority=max(1, tick.priority - 1), lock_memory=False,
                          freeze_gc=False, fifo=tick.fifo, pin=cpu is not None)


def _check_arguments(cpu: int | None, priority: int) -> None:
    if cpu is not None and (isinstance(cpu, bool) or not isinstance(cpu, int) or cpu < 0):
        raise ValueError(f"cpu must be a core number >= 0 or None, got {cpu!r}")
    if isinstance(priority, bool) or not isinstance(priority, int) or not 1 <= priority <= 99:
        raise ValueError(f"SCHED_FIFO priority must be an integer in 1..99, got {priority!r}")


def _set_fifo(priority: int) -> str | None:
    """Switch to SCHED_FIFO; ``None`` on success, else the fallback's sentence."""
    policy = getattr(os, "SCHED_FIFO", None)
    if policy is None or not hasattr(os, "sched_setscheduler"):
        return f"SCHED_FIFO not available on this platform: running under the default policy; {FALLBACK_JITTER}."
    param = os.sched_param(priority)
    try:
        try:
            os.sched_setscheduler(0, policy | _RESET_ON_FORK, param)
        except OSError as exc:  # an older kernel without SCHED_RESET_ON_FORK: EINVAL
            if isinstance(exc, PermissionError):
                raise
            os.sched_setscheduler(0, policy, param)
    except OSError as exc:
        name = POLICY_NAMES.get(_safe_getscheduler(), "the default policy")
        return (f"SCHED_FIFO not permitted ({type(exc).__name__}): running under {name}; "
                f"{FALLBACK_JITTER}.")
    return None


def _not_asked() -> str:
    name = POLICY_NAMES.get(_safe_getscheduler(), "the default policy")
    return f"SCHED_FIFO not requested: running under {name}; {FALLBACK_JITTER}."


def _pin(cpu: int | None) -> str | None:
    """Pin to ``cpu`` (or the last allowed core); ``None`` on success or nothing to do."""
    if not hasattr(os, "sched_setaffinity"):
        return "CPU affinity not available on this platform: not pinned."
    if cpu is None:  # the last core this thread may run on now
        allowed = sorted(os.sched_getaffinity(0))
        if len(allowed) < 2:
            return None
        cpu = allowed[-1]
    cores = os.cpu_count() or 1  # a thread pinned elsewhere may still move to any online core
    if cpu >= cores:
        return f"core {cpu} does not exist (this machine has {cores}): not pinned."
    try:
        os.sched_setaffinity(0, {cpu})
    except OSError as exc:
        return f"pinning to core {cpu} failed ({type(exc).__name__}: {exc}): not pinned."
    return None


def _lock_memory() -> str | None:
    """``mlockall`` current and future pages (locked as they fault in); ``None`` on success."""
    soft, _ = resource.getrlimit(resource.RLIMIT_MEMLOCK)
    if soft != resource.RLIM_INFINITY and os.geteuid() != 0:
        return f"memory not locked (RLIMIT_MEMLOCK is {soft // 1024} KiB): pages may be swapped out."
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        failed = libc.mlockall(_MCL_CURRENT | _MCL_FUTURE | _MCL_ONFAULT) != 0
    except (OSError, AttributeError) as exc:
        return f"memory not locked ({type(exc).__name__}): pages may be swapped out."
    if failed:
        return f"memory not locked ({os.strerror(ctypes.get_errno())}): pages may be swapped out."
    return None


def _safe_getscheduler() -> int:
    """The calling thread's policy number without the reset-on-fork flag (-1 if unknown)."""
    try:
        return os.sched_getscheduler(0) & ~_RESET_ON_FORK
    except (OSError, AttributeError):
        return -1


def _current_policy() -> tuple[str, int]:
    """The calling thread's policy name and priority, as the kernel reports them."""
    try:
        return POLICY_NAMES.get(_safe_getscheduler(), "unknown"), os.sched_getparam(0).sched_priority
    except (OSError, AttributeError):
        return "unknown", 0


def _current_affinity() -> tuple[int, ...]:
    try:
        return tuple(sorted(os.sched_getaffinity(0)))
    except (OSError, AttributeError):
        return ()

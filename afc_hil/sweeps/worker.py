"""A sweep worker process's own state: its :class:`~afc_hil.sweeps.point_cache.PointCache`,
and one BLAS thread.

Both executors run :func:`run_point_in_worker` (the pool's workers; Dask's through
:func:`run_points_in_worker`, a chunk of points per task), which runs the point with the
worker's cache. The cache is the one piece of process-wide state of the
sweeps engine, on purpose: it lives as long as the worker. It is made on the first point (a
process forked from one that has a cache starts its own, the pid tells) and closed when the
process exits (``multiprocessing``'s finalizers run on a worker's exit, SIGTERM included,
and ``atexit`` elsewhere), so no unpacked FMU is left behind.

One BLAS thread per worker: a worker is one core's worth of work, and OpenBLAS's own threads
on a busy machine made each LQR design (``solve_continuous_are``, a few 4×4 solves) cost
15 ms of CPU instead of 1 ms. Dask's workers already start so (its ``pre-spawn-environ``
sets ``OPENBLAS_NUM_THREADS=1``); a pool worker has loaded BLAS before its first point
(it re-runs the parent's ``__main__`` imports when it starts), so the limit is set with
``threadpoolctl`` (skipped if it is not installed). The thread count can change the last bits
of a large solve (a 30×30 Riccati equation differs), not of the bench's 4×4 ones: the numbers
are those of ``afc-hil run`` bit for bit (tests/sweeps/test_point_cache.py compares them).
"""

from __future__ import annotations

import atexit
import os

from afc_hil.realtime.gc_control import freeze_heap
from afc_hil.sweeps.point_cache import PointCache
from afc_hil.sweeps.point_run import PointResult, PointTask, run_point

_worker: dict[int, PointCache] = {}  # pid -> that process's cache (the only entry is this pid's)


def worker_cache() -> PointCache:
    """This process's cache, made (and the BLAS threads limited) on first use."""
    pid = os.getpid()
    cache = _worker.get(pid)
    if cache is None:
        _worker.clear()  # a forked child's copy of its parent's entry is not its own
        limit_blas_threads()
        cache = _worker[pid] = PointCache()
        _close_at_exit(cache)
    return cache


def run_point_in_worker(task: PointTask) -> PointResult:
    """:func:`~afc_hil.sweeps.point_run.run_point` with this worker's cache; after a worker's
    first point, its heap frozen (:func:`_freeze_warm_heap`)."""
    first = os.getpid() not in _worker
    result = run_point(task, worker_cache())
    if first:
        _freeze_warm_heap()
    return result


def _freeze_warm_heap() -> None:
    """Collect once and move the worker's warm heap (its imports, compiled laws, cached
    experiment and plant: ~55 000 objects) to the permanent generation, automatic collection
    left on. Every run leaves ~440 objects of cyclic garbage (its rig and controller sides'
    closures, the plant's ctypes library), which only a full collection frees; one came every
    ~100 points and traversed the whole heap. Frozen, a collection traverses only what came
    after: the collector's time per point 0.64-0.78 -> 0.17-0.21 ms (docs/performance.md,
    round 9). The numbers cannot change: the collector frees only unreachable objects."""
    freeze_heap(disable=False)


def run_points_in_worker(tasks: list[PointTask]) -> list[PointResult]:
    """:func:`run_point_in_worker` on each task in turn (a Dask task of several points)."""
    return [run_point_in_worker(task) for task in tasks]


def limit_blas_threads() -> None:
    """One BLAS thread in this process (nothing if ``threadpoolctl`` is not installed)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(limits=1, user_api="blas")


def _close_at_exit(cache: PointCache) -> None:
    from multiprocessing import util

    util.Finalize(cache, cache.close, exitpriority=10)  # a multiprocessing worker's exit
    atexit.register(cache.close)  # any other process (close is idempotent)


__all__ = ["limit_blas_threads", "run_point_in_worker", "run_points_in_worker", "worker_cache"]

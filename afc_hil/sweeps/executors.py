"""Where a sweep's points run: local worker processes, or a Dask cluster.

An executor runs :func:`~afc_hil.sweeps.worker.run_point_in_worker` on every task (the
point, with the worker's cache of experiments and FMU instances) and calls
``on_result(result)`` in this process as each point finishes (in any order; the table is
put in point order afterwards, so every executor gives the same table row for row).

* ``processes`` (default): :func:`~afc_hil.sweeps.pool.run_in_pool`, one worker per core, a
  task a chunk of up to :data:`POOL_CHUNK` points (:func:`chunk_sizes`; the parent's CPU per
  point, taken from the workers on two cores, was 1.3–2.8 ms with one-point tasks and
  0.9–1.1 ms in chunks of 4);
* ``dask``: a ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes
  bound to 127.0.0.1, started for the sweep and closed after it; or, given ``scheduler``
  (``tcp://HOST:PORT``), the workers of an existing cluster. A Dask task is a chunk of up to
  :data:`DASK_CHUNK` points (:func:`chunk_sizes`): the scheduler's and client's work, in
  this process on a LocalCluster, was 3.7 ms of CPU per one-point task and 0.9 ms per point
  in chunks of 8, and the warm rate on 2 workers 54–59 points/s against 66.

On Ctrl-C both stop the work at once and re-raise: the pool terminates its workers; Dask
cancels the points not finished, and a LocalCluster it started is closed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

from afc_hil.registry import Registry
from afc_hil.sweeps.point_run import PointResult, PointTask
from afc_hil.sweeps.worker import run_point_in_worker, run_points_in_worker

OnResult = Callable[[PointResult], None]


@dataclass(frozen=True)
class ExecutorOptions:
    """``workers``: worker processes (None: one per core); ``scheduler``: an existing Dask
    scheduler's address (only for the ``dask`` executor)."""

    workers: int | None = None
    scheduler: str | None = None


#: The most points in one Dask task.
DASK_CHUNK = 8
#: The most points in one task of the local pool.
POOL_CHUNK = 4
#: What every worker's first point imports besides the sweep worker's module: the FMU back
#: end (fmpy, the FMU builder and locator), ~0.1 s of CPU per worker if imported there.
WORKER_PRELOAD = ("plant_emulators.fmu.backend",)
#: What a LocalCluster's workers need besides: Dask's own worker.
LOCAL_CLUSTER_PRELOAD = (*WORKER_PRELOAD, "distributed")

Executor = Callable[[Sequence[PointTask], OnResult, ExecutorOptions], None]
EXECUTORS: Registry[Executor] = Registry("executor")
#: Per executor, what starts its workers' parent ahead of the sweep (the bench's fork server,
#: its imports preloaded): :func:`warm_up`.
WARM_UPS: Registry[Callable[[ExecutorOptions], None]] = Registry("executor warm-up")


@EXECUTORS.register("processes")
def run_on_processes(tasks: Sequence[PointTask], on_result: OnResult, options: ExecutorOptions) -> None:
    """The points over a local process pool, in chunks of :func:`chunk_sizes` points per task."""
    import os

    from afc_hil.sweeps.pool import run_in_pool

    chunks = _chunks(tasks, chunk_sizes(len(tasks), options.workers or os.cpu_count() or 1, POOL_CHUNK))
    _warm_up_pool(options)  # the fork server with the worker's imports, if nothing started it yet
    run_in_pool(run_points_in_worker, chunks, lambda i, results: _each(results, on_result), options.workers)


def _each(results: Sequence[PointResult], on_result: OnResult) -> None:
    for result in results:
        on_result(result)


@EXECUTORS.register("dask")
def run_on_dask(tasks: Sequence[PointTask], on_result: OnResult, options: ExecutorOptions) -> None:
    """The points as Dask tasks, one per point, on a LocalCluster or ``options.scheduler``'s cluster."""
    from distributed import as_completed

    if not tasks:
        return
    with dask_client(options) as client:
        workers = options.workers or len(client.scheduler_info()["workers"])
        chunks = _chunks(tasks, chunk_sizes(len(tasks), workers, DASK_CHUNK))
        futures = client.map(run_points_in_worker, chunks, pure=False,
                             key=[f"sweep-points-{c[0].point.key}-{c[0].point.index}-{len(c)}" for c in chunks])
        try:
            for future in as_completed(futures):
                for result in future.result():
                    on_result(result)
        except BaseException:
            client.cancel(futures, force=True)
            raise


def warm_up(executor: str, options: ExecutorOptions) -> None:
    """Start what ``executor``'s workers fork from now (see :data:`WARM_UPS`), so that it
    loads while the caller reads the sweep file."""
    if executor in WARM_UPS:
        WARM_UPS.get(executor)(options)


@WARM_UPS.register("processes")
def _warm_up_pool(options: ExecutorOptions) -> None:
    from afc_hil.sweeps.pool import start_server

    start_server(run_points_in_worker, also=WORKER_PRELOAD)


@WARM_UPS.register("dask")
def _warm_up_dask(options: ExecutorOptions) -> None:
    """A LocalCluster's workers fork from the same server (an existing cluster needs no
    server); and this process imports ``distributed``'s client and cluster now (about 0.4 s
    once per process, which the sweep would otherwise pay before its first point)."""
    _warm_up_local_cluster(options)
    import distributed  # noqa: F401  the client's side, imported once per process


def _warm_up_local_cluster(options: ExecutorOptions) -> None:
    from afc_hil.sweeps.pool import start_server

    if options.scheduler is None:
        start_server(run_points_in_worker, also=LOCAL_CLUSTER_PRELOAD)


def _chunks(tasks: Sequence[PointTask], sizes: Sequence[int]) -> list[list[PointTask]]:
    """``tasks`` cut into consecutive chunks of ``sizes`` points."""
    chunks, start = [], 0
    for size in sizes:
        chunks.append(list(tasks[start:start + size]))
        start += size
    return chunks


def chunk_sizes(n_tasks: int, workers: int, most: int) -> list[int]:
    """Points per task, task by task (guided self-scheduling): half of what is left per worker
    (rounded up), at most ``most`` points (a result reaches the journal at most a chunk late)
    and at least 1. Tasks are large while many points are left (less scheduling work per
    point) and shrink to single points at the end, so the workers finish together: with
    chunks of a fixed size the last one ran on one core while the other idled (up to ``most``
    points' time, 4-8 % of a 200-point sweep on 2 workers)."""
    sizes, left = [], n_tasks
    while left > 0:
        size = max(1, min(most, -(-left // (2 * max(workers, 1)))))
        sizes.append(size)
        left -= size
    return sizes


@contextmanager
def dask_client(options: ExecutorOptions):
    """A ``distributed.Client``: of ``options.scheduler``, else of a LocalCluster started here
    (every socket on 127.0.0.1, the HTTP server on a free port, ``options.workers``
    single-threaded worker processes).

    The LocalCluster's workers are forks of the bench's fork server
    (:func:`~afc_hil.sweeps.pool.start_server`, with the sweep worker and ``distributed``
    preloaded) instead of Dask's default of spawning a fresh interpreter that imports both
    (about 1.2 s of CPU per worker before its first point)."""
    import logging
    import os

    import dask
    from distributed import Client, LocalCluster

    if options.scheduler is not None:
        with Client(options.scheduler, timeout="10s") as client:
            yield client
        return
    workers = options.workers or os.cpu_count() or 1
    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        _warm_up_local_cluster(options)
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close(timeout=5)


__all__ = ["DASK_CHUNK", "EXECUTORS", "POOL_CHUNK", "ExecutorOptions", "chunk_sizes", "dask_client", "run_on_dask", "run_on_processes", "WARM_UPS", "warm_up"]

"""Where a sweep's points run: local worker processes, or a Dask cluster.

An executor runs :func:`~afc_hil.sweeps.worker.run_point_in_worker` on every task (the
point, with the worker's cache of experiments and FMU instances) and calls
``on_result(result)`` in this process as each point finishes (in any order; the table is
put in point order afterwards, so every executor gives the same table row for row).

* ``processes`` (default): :func:`~afc_hil.sweeps.pool.run_in_pool`, one worker per core;
* ``dask``: a ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes
  bound to 127.0.0.1, started for the sweep and closed after it; or, given ``scheduler``
  (``tcp://HOST:PORT``), the workers of an existing cluster. A Dask task is a chunk of up to
  :data:`DASK_CHUNK` points (:func:`dask_chunk_size`): the scheduler's and client's work, in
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

Executor = Callable[[Sequence[PointTask], OnResult, ExecutorOptions], None]
EXECUTORS: Registry[Executor] = Registry("executor")


@EXECUTORS.register("processes")
def run_on_processes(tasks: Sequence[PointTask], on_result: OnResult, options: ExecutorOptions) -> None:
    """The points over a local process pool."""
    from afc_hil.sweeps.pool import run_in_pool

    run_in_pool(run_point_in_worker, tasks, lambda i, result: on_result(result), options.workers)


@EXECUTORS.register("dask")
def run_on_dask(tasks: Sequence[PointTask], on_result: OnResult, options: ExecutorOptions) -> None:
    """The points as Dask tasks, one per point, on a LocalCluster or ``options.scheduler``'s cluster."""
    from distributed import as_completed

    if not tasks:
        return
    with dask_client(options) as client:
        size = dask_chunk_size(len(tasks), options.workers or len(client.scheduler_info()["workers"]))
        chunks = [list(tasks[i:i + size]) for i in range(0, len(tasks), size)]
        futures = client.map(run_points_in_worker, chunks, pure=False,
                             key=[f"sweep-points-{c[0].point.key}-{c[0].point.index}-{len(c)}" for c in chunks])
        try:
            for future in as_completed(futures):
                for result in future.result():
                    on_result(result)
        except BaseException:
            client.cancel(futures, force=True)
            raise


def dask_chunk_size(n_tasks: int, workers: int) -> int:
    """Points per Dask task: at least four tasks per worker (the load stays balanced), at most
    :data:`DASK_CHUNK` points (a result reaches the journal at most a chunk late)."""
    return max(1, min(DASK_CHUNK, n_tasks // (4 * max(workers, 1))))


@contextmanager
def dask_client(options: ExecutorOptions):
    """A ``distributed.Client``: of ``options.scheduler``, else of a LocalCluster started here
    (every socket on 127.0.0.1, the HTTP server on a free port, ``options.workers``
    single-threaded worker processes)."""
    import logging
    import os

    from distributed import Client, LocalCluster

    if options.scheduler is not None:
        with Client(options.scheduler, timeout="10s") as client:
            yield client
        return
    workers = options.workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close(timeout=5)


__all__ = ["DASK_CHUNK", "EXECUTORS", "ExecutorOptions", "dask_chunk_size", "dask_client", "run_on_dask", "run_on_processes"]

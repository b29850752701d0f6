"""Sweep throughput: points per second with 1 and 2 local workers and with Dask on 2 workers.

Each point is a 10 s run of ``experiments/p97_rip_lqr.toml`` in implementation conditions,
nominal, metrics only (no session), one seed per point (the file's and the ones derived from
it). The time is the whole :func:`~afc_hil.sweeps.engine.run_sweep` call: starting the pool
or the LocalCluster, every point, the table. The load average when it started is printed
with the figures: on a shared machine they are depressed by whatever else runs.

Less sensitive to that load is the CPU time of a point in a worker: ``cpu_ms_per_point_*``
are one pool worker's ``time.process_time()`` around each of ``--cpu-points`` points run one
after the other exactly as a sweep's worker runs them
(:func:`~afc_hil.sweeps.worker.run_point_in_worker`, with the worker's cache): the first
point (``first``: the experiment loaded, the FMU unpacked and instantiated; not the ~0.9 s
of imports a worker does when it starts, which are in ``first_point_s``) and the median of
the others (``warm``: everything reused).

The fork server the local workers come from is started (and waited for) before any call is
timed (``fork_server_start_s``), as ``afc-hil sweep`` starts it before it reads the sweep file:
so the 1-worker and the 2-worker calls pay the same fixed costs (an earlier version let the
1-worker call start it and the 2-worker call reuse it, which flattered the speed-up).

Dask's whole call includes starting the LocalCluster (``dask_cluster_start_s``: the scheduler,
two nannies, two worker processes forked from the same server). Not in it: this process's
first ``import distributed`` (about 0.4 s once per process), which ``afc-hil sweep --executor
dask``'s warm-up does before it reads the sweep file, as the fork server's imports are not in
the local pool's calls (``fork_server_start_s`` holds both). ``points_per_s_dask_2_workers_running`` is the
same sweep sent to a LocalCluster that was started (and its two workers connected) before the
clock started, through ``ExecutorOptions(scheduler=...)``: what a sweep on an existing cluster
sees, and what ``dask_over_local_2_running`` compares with the local pool's whole call.

    .venv/bin/python benchmarks/sweep_scaling.py [--points 200] [--cpu-points 40]

Prints JSON: ``points_per_s_1_worker``, ``points_per_s_2_workers``,
``points_per_s_dask_2_workers``, ``speedup_2_over_1``, ``dask_over_local_2`` (whole calls);
per executor ``first_point_s`` (the fixed cost of a call: pool or cluster start, a worker's
imports, its first experiment and FMU) and ``warm_points_per_s`` (from the first finished
point to the last), and ``warm_speedup_2_over_1``; ``cpu_ms_per_point_first``,
``cpu_ms_per_point_warm``; the counts and the load.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from afc_hil.sweeps.engine import run_sweep
from afc_hil.sweeps.executors import ExecutorOptions, dask_client, warm_up
from afc_hil.sweeps.point_run import PointTask
from afc_hil.sweeps.points import plan_points
from afc_hil.sweeps.pool import run_in_pool
from afc_hil.sweeps.spec import load_sweep
from afc_hil.sweeps.worker import run_point_in_worker

ROOT = Path(__file__).resolve().parents[1]


def sweep_file(folder: Path, points: int) -> Path:
    path = folder / "scaling.toml"
    path.write_text(f'name = "scaling"\nexperiments = ["{ROOT / "experiments" / "p97_rip_lqr.toml"}"]\n'
                    f'conditions = "implementation"\ndisturbance = "nominal"\nduration_s = 10.0\nseeds = {points}\n'
                    '[rules]\nkeeps_balance = "balanced == true and saturated_fraction <= 0.05"\n')
    return path


@dataclass(frozen=True)
class Rate:
    """One run_sweep call: points/s over the whole call, seconds to the first finished point
    (the pool or cluster started, a worker's imports, its first experiment and FMU), and
    points/s from the first finished point to the last (the workers warm)."""

    points_per_s: float
    first_point_s: float
    warm_points_per_s: float
    failed: int


def points_per_s(sweep, out: Path, executor: str, workers: int) -> Rate:
    finished: list[float] = []
    start = time.perf_counter()
    outcome = run_sweep(sweep, out, executor, ExecutorOptions(workers=workers),
                        progress=lambda done, total: finished.append(time.perf_counter()))
    elapsed = time.perf_counter() - start
    first, last = finished[1], finished[-1]  # finished[0]: the call before any point
    warm = (len(finished) - 2) / (last - first) if last > first else float("nan")
    return Rate(outcome.points / elapsed, first - start, warm, outcome.failed)


def running_cluster_rate(sweep, out: Path, workers: int) -> tuple[Rate, float]:
    """The sweep on a LocalCluster started beforehand (not timed), as ``--executor dask``
    starts one (:func:`~afc_hil.sweeps.executors.dask_client`); and its start-up, s."""
    start = time.perf_counter()
    with dask_client(ExecutorOptions(workers=workers)) as client:
        client.wait_for_workers(workers)
        started = time.perf_counter() - start
        finished: list[float] = []
        begin = time.perf_counter()
        outcome = run_sweep(sweep, out, "dask", ExecutorOptions(workers=workers, scheduler=client.scheduler.address),
                            progress=lambda done, total: finished.append(time.perf_counter()))
        elapsed = time.perf_counter() - begin
    first, last = finished[1], finished[-1]
    warm = (len(finished) - 2) / (last - first) if last > first else float("nan")
    return Rate(outcome.points / elapsed, first - begin, warm, outcome.failed), started


def cpu_ms_per_point(sweep, points: int) -> tuple[float, float]:
    """(first, median of the others): one worker's CPU ms for each of the sweep's first ``points``."""
    tasks = [PointTask(p, sweep.rules) for p in plan_points(sweep)[:points]]
    times: list[list[float]] = []
    run_in_pool(worker_cpu_ms, [tasks], lambda i, result: times.append(result), workers=1)
    return times[0][0], statistics.median(times[0][1:])


def worker_cpu_ms(tasks: list[PointTask]) -> list[float]:
    """In a worker: the CPU ms of each task, run one after the other as the sweep runs them."""
    times = []
    for task in tasks:
        start = time.process_time()
        result = run_point_in_worker(task)
        times.append((time.process_time() - start) * 1e3)
        if result.error:
            raise RuntimeError(result.error)
    return times


def fork_server_start() -> float:
    """Start the workers' fork server as ``afc-hil sweep`` does before it loads the sweep, and
    wait until it serves (a one-item pool); seconds. Every timed call then starts from a
    running server, as a sweep command's does, and the 1-worker and 2-worker calls pay the
    same fixed costs (their pool, their workers' first experiment and FMU). The server
    preloads what ``afc-hil sweep --executor dask`` preloads (``distributed`` besides the run
    path), so that the LocalCluster's workers start as they do under that command; the local
    pool's workers are unaffected (they fork with a module more in memory); and this process
    imports ``distributed``, as that warm-up does."""
    start = time.perf_counter()
    warm_up("dask", ExecutorOptions())  # the run path and distributed, as --executor dask preloads
    run_in_pool(abs, [0], lambda i, result: None, workers=1)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--cpu-points", type=int, default=40)
    args = parser.parse_args()
    load = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        sweep = load_sweep(sweep_file(folder, args.points))
        server_start = fork_server_start()
        one = points_per_s(sweep, folder / "one", "processes", 1)
        two = points_per_s(sweep, folder / "two", "processes", 2)
        dask = points_per_s(sweep, folder / "dask", "dask", 2)
        running, cluster_start = running_cluster_rate(sweep, folder / "dask_running", 2)
        cpu_first, cpu_warm = cpu_ms_per_point(sweep, min(args.cpu_points, args.points))
    rates = (("1_worker", one), ("2_workers", two), ("dask_2_workers", dask), ("dask_2_workers_running", running))
    print(json.dumps({
        "points": args.points, "run_s": 10.0, "cpu_count": os.cpu_count(),
        "points_per_s_1_worker": round(one.points_per_s, 3), "points_per_s_2_workers": round(two.points_per_s, 3),
        "points_per_s_dask_2_workers": round(dask.points_per_s, 3),
        "speedup_2_over_1": round(two.points_per_s / one.points_per_s, 3),
        "dask_over_local_2": round(dask.points_per_s / two.points_per_s, 3),
        "points_per_s_dask_2_workers_running": round(running.points_per_s, 3),
        "dask_over_local_2_running": round(running.points_per_s / two.points_per_s, 3),
        "dask_cluster_start_s": round(cluster_start, 3), "fork_server_start_s": round(server_start, 3),
        "first_point_s": {k: round(r.first_point_s, 3) for k, r in rates},
        "warm_points_per_s": {k: round(r.warm_points_per_s, 3) for k, r in rates},
        "warm_speedup_2_over_1": round(two.warm_points_per_s / one.warm_points_per_s, 3),
        "cpu_ms_per_point_first": round(cpu_first, 2), "cpu_ms_per_point_warm": round(cpu_warm, 2),
        "failed_points": one.failed + two.failed + dask.failed + running.failed,
        "load_average_at_start": [round(x, 2) for x in load], "load_average_at_end": [round(x, 2) for x in os.getloadavg()],
    }, indent=2))


if __name__ == "__main__":
    main()

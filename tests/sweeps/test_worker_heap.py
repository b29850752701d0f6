"""A sweep worker freezes its warm heap after its first point (afc_hil/sweeps/worker.py,
docs/performance.md round 9): once, with automatic collection left on, and its points' results
are those of points run without it.

Run in a fresh interpreter: freezing is process-wide, and the worker's cache is per process."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from helpers import write_sweep

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """
    import gc, json, sys
    from afc_hil.sweeps.spec import load_sweep
    from afc_hil.sweeps.points import plan_points
    from afc_hil.sweeps.point_run import PointTask, run_point
    from afc_hil.sweeps.worker import run_point_in_worker

    sweep = load_sweep(sys.argv[1])
    tasks = [PointTask(p, sweep.rules) for p in plan_points(sweep)]
    frozen, results = [gc.get_freeze_count()], []
    for task in tasks:
        results.append(run_point_in_worker(task))
        frozen.append(gc.get_freeze_count())
    plain = [run_point(task) for task in tasks]  # no worker, no cache: nothing frozen for them
    print(json.dumps({"frozen": frozen, "enabled": gc.isenabled(),
                      "same": [r == p for r, p in zip(results, plain)],
                      "errors": [r.error for r in results], "n_metrics": [len(r.metrics) for r in results]}))
"""


def test_a_worker_freezes_its_heap_once_after_its_first_point_and_its_results_are_the_same(tmp_path):
    sweep = write_sweep(tmp_path, 'conditions = "implementation"\ndisturbance = "nominal"\nduration_s = 2.0\n'
                                  'seeds = 3\n[rules]\nkeeps_balance = "balanced == true"\n')
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(SCRIPT), str(sweep)], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout.splitlines()[-1])
    before, after_first, *later = got["frozen"]
    assert before == 0
    assert after_first > 10_000  # the imports, the compiled laws, the cached plant
    assert all(after_first - 100 <= n <= after_first for n in later)  # once (refcounting may free a frozen object)
    assert got["enabled"]
    assert got["errors"] == ["", "", ""] and min(got["n_metrics"]) > 5
    assert got["same"] == [True, True, True]

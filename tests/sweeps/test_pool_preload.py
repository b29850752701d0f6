"""The pool's fork server: started with the bench's worker module preloaded and single-threaded,
and a module that is not the bench's is imported afresh by each pool (an edit is seen).

Each case runs in a fresh interpreter: the fork server lives as long as the process that
started it, so in the test process it may already run with another preload.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

PROBE = '''
import os

def probe(_):
    """In a worker: its fork server's threads and whether that server has numpy's library mapped."""
    server = os.getppid()
    maps = open(f"/proc/{server}/maps").read()
    return {"server_threads": len(os.listdir(f"/proc/{server}/task")),
            "server_has_numpy": "numpy" in maps, "version": VERSION}
'''


def _run(tmp_path: Path, script: str) -> list[dict]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(tmp_path)])}
    env.pop("OPENBLAS_NUM_THREADS", None)
    env["PYTHONDONTWRITEBYTECODE"] = "1"  # an edit within the same second is never hidden by a .pyc
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    return [json.loads(line) for line in done.stdout.splitlines()]


def test_the_server_preloads_the_sweep_worker_and_has_one_thread(tmp_path):
    (tmp_path / "probe_mod.py").write_text(PROBE.replace("VERSION", "1"))
    got = _run(tmp_path, """
        import json
        from afc_hil.sweeps.pool import run_in_pool, start_server
        from afc_hil.sweeps.worker import run_point_in_worker
        from probe_mod import probe
        start_server(run_point_in_worker)  # what the sweeps' executor starts it with
        out = []
        run_in_pool(probe, [0, 1], lambda i, r: out.append(r), workers=2)
        print(json.dumps(out[0]))
    """)
    assert got == [{"server_threads": 1, "server_has_numpy": True, "version": 1}]


def test_a_module_outside_the_bench_is_imported_afresh_by_each_pool(tmp_path):
    (tmp_path / "probe_mod.py").write_text(PROBE.replace("VERSION", "1"))
    got = _run(tmp_path, """
        import json, pathlib
        from afc_hil.sweeps.pool import run_in_pool
        from probe_mod import probe
        for version in (1, 2):
            text = pathlib.Path("probe_mod.py").read_text()
            pathlib.Path("probe_mod.py").write_text(text.replace('"version": ' + str(version - 1 or 1), '"version": ' + str(version)))
            out = []
            run_in_pool(probe, [0], lambda i, r: out.append(r), workers=1)
            print(json.dumps(out[0]))
    """)
    assert [g["version"] for g in got] == [1, 2]
    assert all(g["server_threads"] == 1 and not g["server_has_numpy"] for g in got)


def test_a_local_clusters_workers_fork_from_the_server_with_the_run_path_loaded(tmp_path):
    """Dask's default would spawn fresh interpreters, which import the run path at their first
    point; forked from the bench's server, a worker has it before any task."""
    got = _run(tmp_path, """
        import json, sys
        from afc_hil.sweeps.executors import ExecutorOptions, dask_client

        def loaded():
            return {"worker_module": "afc_hil.sweeps.worker" in sys.modules, "numpy": "numpy" in sys.modules,
                    "fmu_backend": "plant_emulators.fmu.backend" in sys.modules}

        if __name__ == "__main__":
            with dask_client(ExecutorOptions(workers=2)) as client:
                print(json.dumps(sorted(client.run(loaded).values(), key=str)))
    """)
    assert got == [[{"worker_module": True, "numpy": True, "fmu_backend": True}] * 2]


def test_a_sweeps_pool_workers_have_the_fmu_back_end_before_their_first_point(tmp_path):
    """The sweeps' warm-up preloads the FMU back end (fmpy) with the worker's module, which does
    not import it: a worker's first point imported it, ~0.1 s of CPU in every worker."""
    (tmp_path / "fmu_probe.py").write_text(
        "import sys\n\ndef probe(_):\n    return 'plant_emulators.fmu.backend' in sys.modules\n")
    got = _run(tmp_path, """
        import json, sys
        from afc_hil.sweeps.executors import ExecutorOptions, warm_up
        from afc_hil.sweeps.pool import run_in_pool
        import afc_hil.sweeps.worker
        from fmu_probe import probe
        assert "plant_emulators.fmu.backend" not in sys.modules  # the worker's module does not import it
        warm_up("processes", ExecutorOptions())
        out = []
        run_in_pool(probe, [0, 1], lambda i, r: out.append(r), workers=2)
        print(json.dumps(out))
    """)
    assert got == [[True, True]]

"""The same sweep file gives the same table on local processes, on a Dask LocalCluster, and on
a scheduler and two workers started here as separate processes (``dask scheduler``,
``dask worker``, all on 127.0.0.1, always stopped)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from afc_hil.sweeps.engine import run_sweep
from afc_hil.sweeps.executors import ExecutorOptions
from afc_hil.sweeps.spec import load_sweep

from tests.sweeps.helpers import KEEPS_BALANCE, differences, write_sweep

DASK = str(Path(sys.executable).with_name("dask"))


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    body = (f'disturbance = "bolts"\nduration_s = 1.5\nseeds = 2\n[[axes]]\npath = "disturbances.bolts.params.bolt_wobble_rms"\n'
            f'values = [0.004, 0.02]\n[rules]\nkeeps_balance = "{KEEPS_BALANCE}"\n')
    return load_sweep(write_sweep(folder, body, experiments=("p97_rip_lqr", "p97_rip_afl")))


@pytest.fixture(scope="module")
def local_rows(sweep, tmp_path_factory):
    rows = run_sweep(sweep, tmp_path_factory.mktemp("local"), options=ExecutorOptions(workers=2)).table.to_pylist()
    assert len(rows) == 8 and all(r["error"] == "" for r in rows)
    assert len({r["iae"] for r in rows}) > 2  # the points differ: the comparison means something
    return rows


def test_a_local_cluster_gives_the_table_of_local_processes(sweep, local_rows, tmp_path):
    rows = run_sweep(sweep, tmp_path, "dask", ExecutorOptions(workers=2)).table.to_pylist()
    assert differences(local_rows, rows) == []


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def _wait_for_workers(address: str, n: int, timeout_s: float) -> None:
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(n, timeout=timeout_s)


def test_a_scheduler_and_two_workers_in_their_own_processes_give_the_same_table(sweep, local_rows, tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    spawn = dict(cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--dashboard-address", "127.0.0.1:0", "--no-show"], **spawn)]
    try:
        time.sleep(0.5)
        procs += [subprocess.Popen([DASK, "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                                    "--nworkers", "1", "--no-dashboard"], **spawn) for _ in range(2)]
        _wait_for_workers(address, 2, 120)
        rows = run_sweep(sweep, tmp_path / "out", "dask", ExecutorOptions(scheduler=address)).table.to_pylist()
    finally:
        _stop(procs)
    assert differences(local_rows, rows) == []
    assert all(p.returncode is not None for p in procs)

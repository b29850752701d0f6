"""Unpacked FMUs live under the bench's temporary root only (plant_emulators/fmu/extract_root.py):
a run, finished or killed, leaves no fmpy-style ``tmp*`` folder in the system's temporary
folder, and the folder a killed run left in the root is removed by the next run.

Each run is a child process with its own ``TMPDIR`` (a folder of the test), so nothing else
writes there."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from tests.process_groups import wait_until

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "experiments" / "p97_rip_lqr.toml"


def _run(tmpdir: Path, out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "TMPDIR": str(tmpdir)}
    return subprocess.Popen([sys.executable, "-m", "afc_hil.cli", "run", str(EXPERIMENT), "--backend", "fmu2",
                             "--out", str(out), *extra], env=env, cwd=out.parent, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _unpacked(root: Path) -> list[Path]:
    """The unpacked FMUs (their modelDescription.xml) under ``root``."""
    return sorted(root.glob("**/modelDescription.xml"))


def test_a_finished_run_leaves_nothing_in_the_temporary_folder_but_the_empty_root(tmp_path):
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    proc = _run(tmpdir, tmp_path / "out", "--duration", "0.2")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    root = tmpdir / f"afc-hil-{os.getuid()}"
    assert [p.name for p in tmpdir.iterdir()] == [root.name]  # no fmpy mkdtemp() folder
    assert list(root.iterdir()) == []  # the process's own folder went at exit


def test_a_killed_runs_folder_stays_in_the_root_only_and_the_next_run_removes_it(tmp_path):
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    root = tmpdir / f"afc-hil-{os.getuid()}"
    proc = _run(tmpdir, tmp_path / "killed", "--duration", "600", "--pace", "1")
    try:
        assert wait_until(lambda: proc.poll() is not None or _unpacked(tmpdir), 300), "the FMU was not unpacked"
        assert proc.poll() is None, proc.communicate()[1]
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    left = _unpacked(tmpdir)
    assert left and all(root in p.parents for p in left), left  # under the root, nowhere else
    assert [p.name for p in tmpdir.iterdir()] == [root.name]
    stale = [p for p in root.iterdir() if p.name.startswith(f"fmu-{proc.pid}-")]
    assert len(stale) == 1
    nxt = _run(tmpdir, tmp_path / "next", "--duration", "0.2")
    _, err = nxt.communicate(timeout=300)
    assert nxt.returncode == 0, err
    assert not stale[0].exists() and list(root.iterdir()) == []

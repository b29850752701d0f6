"""Outputs a user can trust: Ctrl-C in ``reproduce`` and a killed ``run`` leave no process
behind and no half-written file; a run into an old folder leaves none of the old outputs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np

from afc_hil.sessions.mcap_log import read_session_status
from tests.process_groups import ctrl_c_as_in_a_terminal, group, interrupt_group, wait_until

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
BOUND_S = 10.0  # generous: Ctrl-C is meant to stop it within 2 s (the measured figure is printed)


def _cli(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "afc_hil.cli", *args], cwd=cwd, start_new_session=True, preexec_fn=ctrl_c_as_in_a_terminal,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_ctrl_c_stops_reproduce_at_once_leaving_no_process_and_no_partial_file(tmp_path):
    experiments = tmp_path / "experiments"
    experiments.mkdir()
    (experiments / "p97_rip_iafc.toml").write_text((EXPERIMENTS / "p97_rip_iafc.toml").read_text())
    out = tmp_path / "report"
    proc = _cli("reproduce", "--out", str(out), "--experiments", str(experiments), "--workers", "2", cwd=tmp_path)
    # runs have started once a worker is writing a figure (under its temporary name)
    assert wait_until(lambda: any(p.name.startswith(".") for p in (out / "figures").glob("*")), 300)
    assert len(group(proc.pid)) >= 3  # the CLI, its fork server, two workers
    err, stopped_s = interrupt_group(proc, 60)
    print(f"reproduce stopped {stopped_s:.2f} s after Ctrl-C")
    assert proc.returncode == 130 and "interrupted" in err, err
    assert stopped_s < BOUND_S
    assert wait_until(lambda: not group(proc.pid), 10), group(proc.pid)  # no worker, no server left
    leftovers = [name for name in _files(out) if Path(name).name.startswith(".")]
    assert leftovers == []
    assert all((out / name).stat().st_size > 0 for name in _files(out) if (out / name).is_file())


def test_a_killed_run_leaves_its_session_readable_no_writer_and_none_of_the_old_outputs(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    for name in ("metrics.json", "figure.png", "session.mcap"):
        (out / name).write_text("from the previous run")
    proc = _cli("run", str(EXPERIMENTS / "p97_rip_iafc.toml"), "--out", str(out), "--duration", "5000",
                cwd=tmp_path)
    try:  # well into the run: its session has several chunks under the temporary name
        assert wait_until(lambda: sum(p.stat().st_size for p in out.glob(".session*")) > 400_000, 300)
        assert _files(out) != sorted(["metrics.json", "figure.png", "session.mcap"])
        members = group(proc.pid)
        assert len(members) >= 3  # the run, the writer server, the writer
        os.kill(proc.pid, signal.SIGKILL)  # the run only: its children must notice by themselves
        proc.wait()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert wait_until(lambda: not group(proc.pid), 10), group(proc.pid)
    assert _files(out) == ["session.mcap"]  # no stale metrics or figure, no temporary
    data, status = read_session_status(out / "session.mcap")
    assert not status.complete and status.ticks > 1000  # up to its last chunk, without a footer
    t = data.channel("/control")["t"]
    np.testing.assert_allclose(np.diff(t), 0.01)
    assert data.metadata["controller"] == "rip_iafc"

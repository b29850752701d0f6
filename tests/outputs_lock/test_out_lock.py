"""One command per output folder: the lock itself, and two ``afc-hil run`` into one ``--out``."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from afc_hil.sessions.mcap_log import read_session_status
from afc_hil.sessions.out_lock import FolderInUseError, OutputLock
from tests.process_groups import wait_until

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"
DURATION_S = 40.0  # experiment s: several wall-clock seconds, so the two runs overlap


def test_a_second_lock_on_a_folder_in_use_is_refused_naming_the_folder_and_the_holder(tmp_path):
    with OutputLock(tmp_path, "--out") as first:
        assert first.held
        with pytest.raises(FolderInUseError) as refused:
            OutputLock(tmp_path, "--out").acquire()
    message = str(refused.value)
    assert str(tmp_path) in message and f"pid {os.getpid()}" in message and "\n" not in message
    with OutputLock(tmp_path) as again:  # released on leaving: the folder is free
        assert again.held
    assert list(tmp_path.iterdir()) == []  # locking the folder leaves no file in it


def test_a_lock_is_taken_only_once_the_folder_exists_and_acquire_creates_it(tmp_path):
    out = tmp_path / "not" / "yet"
    with OutputLock(out) as lock:
        assert not lock.held and not out.exists()
        lock.acquire()
        assert lock.held and out.is_dir()
        with pytest.raises(FolderInUseError):
            OutputLock(out).acquire()


def test_two_nodes_share_a_folder_but_not_a_session_file(tmp_path):
    with OutputLock(tmp_path, "--session", "rig.mcap").acquire(), \
            OutputLock(tmp_path, "--session", "controller.mcap").acquire():
        with pytest.raises(FolderInUseError, match="rig.mcap: in use"):
            OutputLock(tmp_path, "--session", "rig.mcap").acquire()
    assert list(tmp_path.iterdir()) == []  # the lock files go with their locks


def test_the_lock_of_a_killed_holder_is_free_at_once(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from afc_hil.sessions.out_lock import OutputLock; "
        f"OutputLock({str(tmp_path)!r}).acquire(); print('held', flush=True); time.sleep(600)")],
        cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(FolderInUseError, match=f"pid {holder.pid}"):
            OutputLock(tmp_path).acquire()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    with OutputLock(tmp_path) as lock:
        assert lock.held


def _run(out: Path, seed: int) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "afc_hil.cli", "run", str(EXPERIMENTS / "p97_rip_iafc.toml"),
                             "--out", str(out), "--duration", str(DURATION_S), "--seed", str(seed),
                             "--backend", "python"],
                            cwd=out.parent, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("trial", range(8))
def test_two_runs_into_one_folder_one_succeeds_the_other_is_refused_and_the_session_reads_back(tmp_path, trial):
    out = tmp_path / "out"
    if trial % 2:  # half the trials into a folder an earlier run left, half into a new one
        out.mkdir()
        (out / "metrics.json").write_text("from an earlier run")
    runs = [_run(out, seed) for seed in (1, 2)]
    outcomes = [(p.pid, *p.communicate(timeout=600), p.returncode) for p in runs]
    codes = sorted(code for *_, code in outcomes)
    assert codes == [0, 2], outcomes
    (winner, *_), (_, _, refused, _) = sorted(outcomes, key=lambda o: o[3])
    lines = refused.strip().splitlines()
    assert len(lines) == 1 and str(out) in lines[0] and "in use by another afc-hil run" in lines[0], refused
    assert f"(pid {winner})" in lines[0]
    assert sorted(p.name for p in out.iterdir()) == ["figure.png", "metrics.json", "session.mcap"]
    data, status = read_session_status(out / "session.mcap")
    assert status.complete and status.ticks == round(DURATION_S / 0.01), status
    seed = [s for (pid, *_), s in zip(outcomes, (1, 2)) if pid == winner][0]
    assert data.metadata["seed"] == str(seed)
    assert (out / "metrics.json").read_text() != "from an earlier run"


def _refused_in_one_line(capsys, what: Path) -> None:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{what}: in use by another afc-hil run (pid {os.getpid()})" in err, err


@pytest.mark.parametrize("command", ["run", "hil", "sweep", "reproduce"])
def test_every_command_that_writes_a_folder_refuses_one_in_use(tmp_path, capsys, command):
    out = tmp_path / "out"
    experiment = str(EXPERIMENTS / "p97_rip_lqr.toml")
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'name = "s"\nexperiments = ["{experiment}"]\nduration_s = 0.5\n'
                     '[[axes]]\npath = "seed"\nvalues = [1, 2]\n')
    argv = {"run": ["run", experiment, "--duration", "0.5"], "hil": ["hil", experiment, "--duration", "0.5"],
            "sweep": ["sweep", str(sweep)], "reproduce": ["reproduce"]}[command]
    from afc_hil.cli import main

    with OutputLock(out).acquire():  # as another run would hold it (flock: per open file, so also here)
        (out / "metrics.json").write_text("the other run's")
        assert main([*argv, "--out", str(out)]) == 2
        _refused_in_one_line(capsys, out)
        assert sorted(p.name for p in out.iterdir()) == ["metrics.json"]  # nothing removed, nothing written


def test_a_node_refuses_a_session_file_in_use(tmp_path, capsys):
    from afc_hil.cli import main

    session = tmp_path / "rig.mcap"
    with OutputLock(tmp_path, "--session", session.name).acquire():
        assert main(["rig", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--duration", "0.5", "--transport", "virtual",
                     "--session", str(session)]) == 2
        _refused_in_one_line(capsys, session)

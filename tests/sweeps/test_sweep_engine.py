"""A sweep's points are the bench's runs: the same metrics as ``afc-hil run``; a failing point
is recorded and the sweep goes on; Ctrl-C keeps the finished points and ``--resume`` runs
only the others; sessions kept on request."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from afc_hil.cli import main
from afc_hil.review.metrics import metrics_from_json
from afc_hil.sessions.mcap_log import read_session
from afc_hil.sweeps.engine import run_sweep
from afc_hil.sweeps.executors import ExecutorOptions
from afc_hil.sweeps.spec import load_sweep
from afc_hil.sweeps.table import read_table

from tests.process_groups import ctrl_c_as_in_a_terminal, group, interrupt_group, wait_until
from tests.sweeps.helpers import EXPERIMENTS, KEEPS_BALANCE, same, write_sweep

BOUND_S = 10.0  # generous: Ctrl-C is meant to stop a sweep within 2 s (the measured figure is printed)


def test_a_point_without_overrides_has_the_metrics_of_afc_hil_run(tmp_path):
    path = write_sweep(tmp_path, 'conditions = "implementation"\ndisturbance = "bolts"\nduration_s = 3.0\n')
    assert main(["run", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--conditions", "implementation",
                 "--disturbance", "bolts", "--duration", "3", "--out", str(tmp_path / "run")]) == 0
    expected = metrics_from_json((tmp_path / "run" / "metrics.json").read_text())
    row = run_sweep(load_sweep(path), tmp_path / "sweep", options=ExecutorOptions(workers=1)).table.to_pylist()
    assert len(row) == 1 and row[0]["error"] == "" and row[0]["seed"] == 1
    assert [k for k in expected if not same(float(expected[k]), row[0][k])] == []


def test_a_failing_point_is_recorded_and_the_sweep_goes_on(tmp_path):
    body = ('duration_s = 1.0\n[[axes]]\npath = "conditions.implementation.sensors.pend_angle.0.counts_per_rev"\n'
            'name = "counts"\nvalues = [4096, 0, 1024]\n[rules]\nkeeps = "all_finite == 1"\n')
    out = tmp_path / "out"
    assert main(["sweep", str(write_sweep(tmp_path, body)), "--out", str(out), "--workers", "2"]) == 0
    rows = read_table(out / "points.parquet").to_pylist()
    assert [r["counts"] for r in rows] == [4096, 0, 1024]
    assert rows[0]["error"] == "" and rows[2]["error"] == "" and rows[0]["rule_keeps"] is True
    assert "counts_per_rev" in rows[1]["error"] and rows[1]["rule_keeps"] is None


def test_sessions_failed_keeps_only_the_sessions_whose_rule_failed(tmp_path):
    body = ('duration_s = 1.0\n[[axes]]\npath = "conditions.implementation.actuator.1.hi"\nvalues = [5.0, 0.5]\n'
            f'[rules]\nwide = "hi >= 1 and all_finite == 1"\n')  # a rule reads the point's columns too
    out = tmp_path / "out"
    assert main(["sweep", str(write_sweep(tmp_path, body)), "--out", str(out), "--workers", "2", "--sessions", "failed"]) == 0
    rows = read_table(out / "points.parquet").to_pylist()
    kept = [r for r in rows if r["session"]]
    assert [r["hi"] for r in kept] == [0.5] and kept[0]["rule_wide"] is False and rows[0]["rule_wide"] is True
    assert sorted(p.name for p in (out / "sessions").iterdir()) == sorted(r["session"] for r in kept)
    data = read_session(out / "sessions" / kept[0]["session"])
    assert json.loads(data.metadata["seed"]) == kept[0]["seed"] and len(data.channel("/reference")["t"]) == 100


def test_a_ctrl_c_just_after_a_journal_line_leaves_that_point_in_the_table(tmp_path, monkeypatch):
    """The interruption lands between a point's journal line and its entry in memory (where a
    real Ctrl-C once landed): the table still holds every point of the journal."""
    import pytest

    import afc_hil.sweeps.engine as engine

    real, lines = engine.Journal.append, []

    def append_then_interrupt(self, result):
        real(self, result)
        lines.append(result.key)
        if len(lines) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(engine.Journal, "append", append_then_interrupt)
    sweep, out = load_sweep(write_sweep(tmp_path, "duration_s = 0.5\nseeds = 4\n")), tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, out, options=ExecutorOptions(workers=1))
    rows = read_table(out / "points.parquet").to_pylist()
    assert len(_journal(out)) == 2 and len(rows) == 2


def _journal(out: Path) -> list[str]:
    path = out / "points.jsonl"
    return path.read_text().splitlines() if path.exists() else []


#: Points of the interrupted sweep: enough work (40 runs of 10 s, ~0.5 s on two workers at round
#: 8's speed) that a Ctrl-C sent once two have finished (polled every 20 ms) lands before the
#: last; 12 runs of 2 s were all done by then once a point took ~5 ms.
INTERRUPTED_POINTS = 40


def test_ctrl_c_keeps_the_finished_points_and_resume_runs_only_the_others(tmp_path):
    body = (f'duration_s = 10.0\nseeds = {INTERRUPTED_POINTS // 4}\n[[axes]]\npath = "plant.params.tip_mass"\n'
            f'values = [0.08, 0.1, 0.12, 0.14]\n[rules]\nkeeps_balance = "{KEEPS_BALANCE}"\n')
    sweep, out = write_sweep(tmp_path, body), tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "afc_hil.cli", "sweep", str(sweep), "--out", str(out), "--workers", "2"],
                            cwd=tmp_path, start_new_session=True, preexec_fn=ctrl_c_as_in_a_terminal, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert wait_until(lambda: len(_journal(out)) >= 2, 300)
    err, stopped_s = interrupt_group(proc, 120)
    print(f"sweep stopped {stopped_s:.2f} s after Ctrl-C")
    assert proc.returncode == 130 and "--resume" in err, err
    assert stopped_s < BOUND_S
    assert wait_until(lambda: not group(proc.pid), 10), group(proc.pid)  # no worker left
    before = _journal(out)
    kept = read_table(out / "points.parquet").to_pylist()
    assert 2 <= len(kept) == len(before) < INTERRUPTED_POINTS
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "2", "--resume"]) == 0
    after = _journal(out)
    assert after[:len(before)] == before and len(after) == INTERRUPTED_POINTS  # the finished points were not run again
    rows = read_table(out / "points.parquet").to_pylist()
    assert [r["point"] for r in rows] == list(range(INTERRUPTED_POINTS))
    by_point = {r["point"]: r for r in rows}
    assert all(same(by_point[r["point"]][k], r[k]) for r in kept for k in r)

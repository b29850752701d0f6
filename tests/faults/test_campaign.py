"""``afc-hil faults``: a tiny campaign end to end (a sensor fault on the sweeps engine, a bus
fault as lockstep rig runs), its table, its survival map, --resume."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq

from afc_hil.cli import main

ROOT = Path(__file__).resolve().parents[2]

CAMPAIGN = f"""
name = "tiny"
experiments = ["{ROOT}/experiments/p97_rip_lqr.toml"]
duration_s = 0.3
seeds = 1
success = "ran"
[rules]
ran = "max_abs_u >= 0"
[[faults]]
kind = "actuator_limited"
target = "actuator"
start_s = 0.1
strengths = [1.0, 0.1]
[[faults]]
kind = "bus_drop"
target = "Command"
start_s = 0.1
duration_s = 0.1
strength = "burst"
strengths = [3]
"""


def test_a_tiny_campaign_end_to_end(tmp_path, capsys):
    path = tmp_path / "tiny.toml"
    path.write_text(CAMPAIGN)
    out = tmp_path / "out"
    assert main(["faults", str(path), "--out", str(out), "--workers", "1"]) == 0
    rows = pq.read_table(out / "points.parquet").to_pylist()
    assert [(r["fault"], r["strength"]) for r in rows] == [
        ("actuator_limited:actuator", 1.0), ("actuator_limited:actuator", 0.1), ("bus_drop:Command", 3)]
    assert all(r["error"] == "" and r["rule_ran"] is True and r["controller"] == "rip_lqr" for r in rows)
    full, weak, drop = rows
    assert weak["control_energy"] < full["control_energy"]       # the strength reached the run
    assert weak["time_to_detect_s"] is None                      # co-simulation: no bus to see it
    assert abs(drop["time_to_detect_s"] - 0.02) < 1e-9           # the third tick without a command
    assert abs(drop["safe_state_s"] - 0.18) < 1e-9               # from 0.12 s to the end: no re-arm
    assert (out / "survival_map.png").stat().st_size > 0 and (out / "points.csv").exists()
    capsys.readouterr()
    assert main(["faults", str(path), "--out", str(out), "--workers", "1", "--resume"]) == 0
    assert "(0 run now, 0 failed)" in capsys.readouterr().out    # the sweep's journal: nothing again


def test_a_bad_campaign_is_one_line(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(CAMPAIGN.replace('strength = "burst"', 'strength = "bursts"'))
    assert main(["faults", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'strength' 'bursts' is not a parameter of 'bus_drop'" in err

"""The reproduction report's robustness maps: sweep files run by the sweeps engine."""

from __future__ import annotations

import shutil
from pathlib import Path

from afc_hil.reproduction.report import EXPERIMENTS_DIR, MAP_SWEEPS, SWEEPS_DIR, map_sweep_files, reproduce
from afc_hil.reproduction.sections import map_limits
from afc_hil.sweeps.table import read_table

TINY_SWEEP = """
name = "tiny_tip_mass"
description = "two tip masses, one design, two seeds"
experiments = ["{experiment}"]
conditions = "implementation"
disturbance = "water"
duration_s = 3.0
seeds = 2

[[axes]]
path = "disturbances.water.params.tip_mass"
name = "tip_mass"
unit = "kg"
values = [0.0, 0.1]

[rules]
keeps_balance = "balanced == true and saturated_fraction <= 0.05"
"""


def test_map_limits_reads_where_balance_ends():
    levels = {0.0: (5, 5), 0.05: (5, 5), 0.1: (3, 5), 0.15: (5, 5), 0.2: (0, 5)}
    assert map_limits(levels) == (0.05, 0.15, 0.1)
    assert map_limits({0.0: (2, 2), 0.1: (2, 2)}) == (0.1, 0.1, None)
    assert map_limits({0.0: (1, 2)}) == (None, None, 0.0)


def test_project_maps_are_the_two_sweep_files(tmp_path):
    assert map_sweep_files(tmp_path) == [SWEEPS_DIR / name for name in MAP_SWEEPS]
    assert all(p.exists() for p in map_sweep_files(EXPERIMENTS_DIR))


def test_reproduce_of_a_tiny_folder_has_its_sweeps_map(tmp_path):
    experiments = tmp_path / "experiments"
    (experiments / "sweeps").mkdir(parents=True)
    shutil.copy(EXPERIMENTS_DIR / "p97_tank_fl.toml", experiments)
    sweep_file = experiments / "sweeps" / "tiny.toml"
    sweep_file.write_text(TINY_SWEEP.format(experiment=(EXPERIMENTS_DIR / "p97_rip_lqr.toml").as_posix()))
    assert map_sweep_files(experiments) == [sweep_file]
    out = tmp_path / "out"
    report_md, report_html = reproduce(out, experiments_dir=experiments, workers=2)
    text = report_md.read_text()
    assert "## Robustness maps" in text and "### Map: tiny_tip_mass" in text
    figure = out / "sweeps" / "tiny_tip_mass" / "success_map.png"
    assert figure.stat().st_size > 1000 and "sweeps/tiny_tip_mass/success_map.png" in text
    assert "sweeps/tiny_tip_mass/success_map.png" in report_html.read_text()
    rows = read_table(out / "sweeps" / "tiny_tip_mass" / "points.parquet").to_pylist()
    assert len(rows) == 4 and {r["tip_mass"] for r in rows} == {0.0, 0.1}
    kept = {m: sum(r["rule_keeps_balance"] is True for r in rows if r["tip_mass"] == m) for m in (0.0, 0.1)}
    section = text.split("### Map: tiny_tip_mass", 1)[1]
    row = next(line for line in section.splitlines() if line.startswith("| rip_lqr |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    up_to, _, first_lost = map_limits({m: (k, 2) for m, k in kept.items()})
    assert cells[1] == ("—" if up_to is None else f"{up_to:g}")
    assert cells[3].startswith("none" if first_lost is None else f"{first_lost:g} ({kept[first_lost]}/2)")


def test_a_malformed_sweep_file_of_the_folder_is_one_line_and_exit_2(tmp_path, capsys) -> None:
    from afc_hil.cli import main

    folder = tmp_path / "exps"
    (folder / "sweeps").mkdir(parents=True)
    (folder / "p97_tank_fl.toml").write_text((EXPERIMENTS_DIR / "p97_tank_fl.toml").read_text())
    (folder / "sweeps" / "bad.toml").write_text("bogus_key = 1\n")
    assert main(["reproduce", "--out", str(tmp_path / "out"), "--experiments", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.toml" in err[0] and "bogus_key" in err[0]

"""``afc-hil review`` on a session ``afc-hil run`` wrote, complete and cut short."""

from __future__ import annotations

from pathlib import Path

from afc_hil.cli import main

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _run(out: Path) -> Path:
    assert main(["run", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--out", str(out), "--duration", "4",
                 "--backend", "python"]) == 0
    return out / "session.mcap"


def test_review_a_complete_and_a_truncated_session(tmp_path, capsys):
    session = _run(tmp_path / "run")
    capsys.readouterr()
    fig = tmp_path / "review.png"
    assert main(["review", str(session), "--out", str(fig)]) == 0
    out = capsys.readouterr().out
    assert "complete (400 ticks" in out and "caught_at" in out
    assert "V²·s" in out and "rad·s" in out and "in²·s" not in out  # real units, no placeholders
    assert fig.read_bytes()[:4] == b"\x89PNG"
    blob = session.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(blob[: len(blob) * 2 // 3])
    assert main(["review", str(cut)]) == 0
    out = capsys.readouterr().out
    assert "truncated: recovered" in out and "only the recovered part" in out
    assert cut.with_suffix(".png").exists()


def test_review_refuses_what_is_not_a_session(tmp_path, capsys):
    junk = tmp_path / "junk.mcap"
    junk.write_text("hello")
    assert main(["review", str(junk)]) == 2
    assert "junk.mcap is not a readable MCAP session" in capsys.readouterr().err


def test_figure_axes_carry_the_variables_tables_units():
    from afc_hil.review.figures import FIGURE_STYLES, PlantLabels

    ball = PlantLabels.of("BallBeam")
    assert ball.label("ball_velocity") == "ball_velocity (m/s)" and ball.label(ball.input_name) == "beam_angle_ref (rad)"
    assert PlantLabels.of("TankProcess").label("voltage") == "voltage (V)"
    assert PlantLabels.of("CartPole").label("force") == "force (N)"
    assert PlantLabels.of("NoSuchPlant").label("x") == "x"
    assert FIGURE_STYLES.get("BallBeam").measured == ("ball_diode",)


def _units(plant: str, output_units: str, **extra):
    from afc_hil.review.outputs import MetricUnits

    return MetricUnits.of({"plant": plant, "output_units": output_units, **extra})


def test_metric_units_come_from_the_variables_table_and_the_condition():
    # a session written before input_units/variable_units: both from the plant's variables table
    pend = _units("RotaryPendulum", "rad")
    assert [pend.unit(m) for m in ("iae", "ise", "control_energy", "max_abs_u", "base_rate_final", "caught_at")] == \
        ["rad·s", "rad²·s", "V²·s", "V", "rad/s", "s"]
    assert pend.unit("settling_time_step2") == "s" and pend.unit("settling_band_step1") == "rad"
    assert pend.unit("step3_at") == "s" and pend.unit("balanced") == "" and pend.unit("overshoot_step1") == "of step"
    assert _units("TankProcess", "gal").unit("iae") == "gal·s"
    assert _units("TankProcess", "gal").unit("beta_hat_final") == "gal/(s.V)"
    assert _units("BallBeam", "diode").unit("iae") == "diode·s"
    assert _units("BallBeam", "diode").unit("control_energy") == "rad²·s"  # the beam angle reference
    cart = _units("CartPole", "rad")
    assert cart.unit("control_energy") == "N²·s" and cart.unit("estimation_error_e2") == "rad/s"
    # what the session says wins over the table; a compound unit is bracketed when squared
    own = _units("MyPlant", "m/s", input_units="A", variable_units='{"speed": "m/s"}')
    assert own.unit("ise") == "(m/s)²·s" and own.unit("control_energy") == "A²·s"
    # an unknown unit prints no unit rather than a wrong one
    assert _units("NoSuchPlant", "").unit("iae") == "" and _units("NoSuchPlant", "").unit("settling_time") == "s"


# ----------------------------------------------------------------------------- the report's runs and seeds


def _result(stem: str, controller: str, disturbance: str, replicate: int, balanced: bool, error: str = "",
            seed: int | None = None, **overrides):
    from afc_hil.reproduction.sweep import Job, JobResult

    job = Job(EXPERIMENTS / f"{stem}.toml", "implementation", disturbance, seed=seed, replicate=replicate, **overrides)
    metrics = {"balanced": balanced, "saturated_fraction": 0.0 if balanced else 0.5, "caught_at": 2.5, "falls": 0.0 if balanced else 1.0,
               "time_to_first_saturation": float("nan") if balanced else 4.0}
    return JobResult(job, controller, "RotaryPendulum", "", metrics, error, units={"caught_at": "s"})


def test_plan_repeats_the_pendulum_runs_and_the_sweep_cells_under_five_seeds_and_both_protocols(tmp_path):
    from afc_hil.reproduction.plan import REPLICATES, SWEEPS, plan
    from afc_hil.reproduction.sweep import replicate_seeds

    jobs = plan(sorted(EXPERIMENTS.glob("*.toml")), tmp_path)
    assert REPLICATES == 5
    for variant in ("", "balance_only"):  # protocol (a), from hanging; (b), balance only (issue 10)
        lqr_bolts = [j for j in jobs if j.experiment.stem == "p97_rip_lqr" and j.disturbance == "bolts"
                     and not j.disturbance_params and j.variant == variant]
        assert [j.seed for j in lqr_bolts] == list(replicate_seeds(1, REPLICATES))
        assert [j.figure is not None for j in lqr_bolts] == [True] + [False] * 4  # one figure, the file's seed
    tank_pump = [j for j in jobs if j.experiment.stem == "p97_tank_fl" and j.disturbance == "pump"]
    assert len(tank_pump) == 2 and all(j.replicate == 0 for j in tank_pump)  # ideal and implementation, once
    nominal = [j for j in jobs if j.experiment.stem == "p97_rip_lqr" and j.disturbance == "nominal"]
    assert len(nominal) == 2 * REPLICATES * 2  # both conditions, every seed, both protocols
    cells = [j for j in jobs if j.disturbance_params]
    assert len(cells) == 7 * sum(len(s.levels) for s in SWEEPS) * REPLICATES * 2


def test_main_results_keep_seed_order_and_drop_runs_with_a_failed_seed():
    from afc_hil.reproduction.claims import Run
    from afc_hil.reproduction.plan import main_results

    results = [_result("p97_rip_lqr", "rip_lqr", "bolts", i, b) for i, b in ((2, False), (0, True), (1, True))]
    results += [_result("p97_rip_fl", "rip_fl", "bolts", i, True, error="RunError: x" if i == 1 else "") for i in range(3)]
    results += [_result("p97_rip_lqr", "rip_lqr", "nominal", 0, True)]
    main = main_results(results)
    assert [m["balanced"] for m in main[Run("rip_lqr", disturbance="bolts")]] == [True, True, False]
    assert isinstance(main[Run("rip_lqr")], dict)  # made once: one mapping
    assert Run("rip_fl", disturbance="bolts") not in main


def test_cell_status_counts_the_seeds_and_marks_identical_runs():
    from afc_hil.reproduction.seed_status import CellStatus

    kept = {"balanced": True, "saturated_fraction": 0.0, "caught_at": 2.5, "falls": 0.0}
    lost = {"balanced": False, "caught_at": 2.5, "falls": 1.0}
    never = {"balanced": False, "caught_at": float("nan")}
    saturated = {**kept, "saturated_fraction": 0.06}  # balanced, but over 5 % at the limit: fails
    assert CellStatus.of([kept, lost, {**kept, "x": 1.0}]).text == "keeps balance 2/3"
    assert CellStatus.of([kept, kept, kept]).text == "keeps balance 3/3 ="
    assert CellStatus.of([kept, {**kept, "falls": 1.0}]).text == "keeps balance 1/2"  # a fall does not keep balance
    assert CellStatus.of([lost, never, saturated]).text == "fails 2/3 (1 not caught)"
    assert CellStatus.of([never, never]).text == "not caught 2/2 ="


def test_report_on_repeated_runs_prints_the_seed_counts(tmp_path):
    from afc_hil.reproduction.report import write_report
    from afc_hil.reproduction.plan import without_duplicates
    from afc_hil.reproduction.sweep import Job

    results = [_result("p97_rip_lqr", "rip_lqr", "bolts", i, b, seed=s)
               for i, (b, s) in enumerate(((True, 1), (False, 7), (True, 9)))]
    results += [_result("p97_rip_lqr", "rip_lqr", "water", i, True, seed=s) for i, s in enumerate((1, 7, 9))]
    results += [_result("p97_rip_lqr", "rip_lqr", "bolts", i, b, seed=s, disturbance_params=(("bolt_wobble_rms", 0.01),))
                for i, (b, s) in enumerate(((False, 1), (False, 7), (False, 9)))]
    md, page = write_report(results, tmp_path, 1.0)
    text = md.read_text()
    assert "| rip_lqr | bolts | keeps balance 2/3 | keeps balance (seed 1) | fails (seed 7) | keeps balance (seed 9) |" in text
    assert "the LQR's robustness depends on the seed" in text.replace("The LQR's", "the LQR's")
    sweep_row = next(line for line in text.splitlines() if line.startswith("| rip_lqr |") and "fails 3/3 =" in line)
    assert sweep_row.count("—") == 4  # one measured level of five, three identical runs
    assert "rip_lqr: first loses balance under a seed at bolt_wobble_rms = 0.01 m, under every seed at 0.01 m" in text
    assert "caught_at (s)" in text and "keeps balance 2/3" in page.read_text()
    a = Job(EXPERIMENTS / "h13_cartpole_dfls.toml", "ideal", "nominal", "printed", figure=tmp_path / "x.png")
    assert without_duplicates([Job(a.experiment, "ideal", "nominal", "printed")], [a]) == []

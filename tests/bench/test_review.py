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
    from afc_hil.bench.figures import FIGURE_STYLES, PlantLabels

    ball = PlantLabels.of("BallBeam")
    assert ball.label("ball_velocity") == "ball_velocity (m/s)" and ball.label(ball.input_name) == "beam_angle_ref (rad)"
    assert PlantLabels.of("TankProcess").label("voltage") == "voltage (V)"
    assert PlantLabels.of("CartPole").label("force") == "force (N)"
    assert PlantLabels.of("NoSuchPlant").label("x") == "x"
    assert FIGURE_STYLES.get("BallBeam").measured == ("ball_diode",)


def _units(plant: str, output_units: str, **extra):
    from afc_hil.bench.session_outputs import MetricUnits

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

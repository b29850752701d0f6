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

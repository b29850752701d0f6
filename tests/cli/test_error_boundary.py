"""The CLI's error boundary: a user's mistake is one line and exit 2 (and creates nothing); a
bug is its traceback, with the tick and the time, and exit 1."""

from __future__ import annotations

from pathlib import Path

import pytest

from afc_hil.cli import main

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith("afc-hil: error: ")
    return err


def _with_w_alpha(tmp_path: Path, value: str) -> Path:
    text = (EXPERIMENTS / "p97_rip_iafc.toml").read_text()
    lines = [f"w_alpha = {value}" if line.startswith("w_alpha =") else line for line in text.splitlines()]
    assert lines != text.splitlines()
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("value", ["nan", "-1.0"])
def test_a_bad_pendulum_gain_is_one_line_naming_it_and_creates_no_folder(tmp_path, capsys, value):
    out = tmp_path / "runs" / "r"
    assert main(["run", str(_with_w_alpha(tmp_path, value)), "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert "w_alpha" in err and value.lstrip("-") in err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("changes", [{"w_alpha": float("nan")}, {"w_alpha": -1.0}, {"poles": (1.0, -2.0)}])
def test_pendulum_controllers_refuse_their_parameters_with_config_error(changes):
    from afc_hil.controllers.base import ConfigError
    from afc_hil.controllers.rotary_pendulum.fl import FeedbackLinearizing
    from afc_hil.controllers.rotary_pendulum.iafc import IafcDesign1

    cls = FeedbackLinearizing if "poles" in changes else IafcDesign1
    with pytest.raises(ConfigError, match=next(iter(changes)).rstrip("s")):
        cls.from_config(changes, 0.01)


def test_run_out_on_an_existing_file_is_one_line(tmp_path, capsys):
    out = tmp_path / "taken"
    out.write_text("not a folder")
    assert main(["run", str(EXPERIMENTS / "p97_tank_fl.toml"), "--out", str(out), "--duration", "0.1"]) == 2
    assert "exists and is not a folder" in _one_line_error(capsys)
    assert out.read_text() == "not a folder"


@pytest.mark.parametrize("where", ["/proc/afc-hil-no-such/run", "{file}/run"])
def test_run_out_where_nothing_can_be_written_is_one_line(tmp_path, capsys, where):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    out = where.format(file=a_file)
    assert main(["run", str(EXPERIMENTS / "p97_tank_fl.toml"), "--out", out, "--duration", "0.1"]) == 2
    assert out in _one_line_error(capsys)


@pytest.fixture(scope="module")
def session(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "r"
    assert main(["run", str(EXPERIMENTS / "p97_tank_fl.toml"), "--out", str(out), "--duration", "2"]) == 0
    return out / "session.mcap"


def test_review_out_in_an_unknown_format_lists_matplotlibs(session, tmp_path, capsys):
    assert main(["review", str(session), "--out", str(tmp_path / "fig.xyz")]) == 2
    err = _one_line_error(capsys)
    assert "'.xyz'" in err and ".png" in err and ".svg" in err and ".pdf" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target", ["folder", "missing/fig.png", "/proc/afc-hil-no-such/fig.png"])
def test_review_out_where_no_figure_can_be_written_is_one_line(session, tmp_path, capsys, target):
    (tmp_path / "folder").mkdir()
    out = target if target.startswith("/") else str(tmp_path / target)
    assert main(["review", str(session), "--out", out]) == 2
    assert out in _one_line_error(capsys)


def test_review_replaces_an_existing_figure_whole(session, tmp_path, capsys):
    out = tmp_path / "fig.svg"
    out.write_text("old")
    assert main(["review", str(session), "--out", str(out)]) == 0
    assert out.read_text().lstrip().startswith("<?xml") and [p.name for p in tmp_path.iterdir()] == ["fig.svg"]


_BUGGY = '''
from dataclasses import dataclass

from afc_hil.controllers.base import Controller


@dataclass(frozen=True)
class NoParams:
    pass


class Buggy(Controller):
    """Fine for 30 ticks, then a TypeError: a bug in a user's controller."""

    plant = ""
    Params = NoParams

    def reset(self):
        pass

    def compute(self, k, t, sensors, reference):
        if k == 30:
            return None + 1.0
        return 0.0

    def diagnostics(self):
        return {}
'''


def test_a_bug_in_a_users_controller_is_a_traceback_with_the_tick_and_exit_1(tmp_path, capsys):
    (tmp_path / "buggy.py").write_text(_BUGGY)
    exp = tmp_path / "buggy.toml"
    exp.write_text(f'''
name = "buggy"
paper_figure = "none"
duration_s = 1.0

[plant]
name = "CartPole"

[controller]
class = "buggy:Buggy"
python_path = "{tmp_path}"

[reference]
kind = "constant"
value = 0.0

[conditions.implementation]
period_s = 0.01
''')
    assert main(["run", str(exp), "--out", str(tmp_path / "out"), "--backend", "python"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "TypeError" in err and "buggy.py" in err
    assert "tick 30" in err and "t = 0.3" in err
    assert err.strip().splitlines()[-1].startswith("afc-hil: internal error (TypeError)")

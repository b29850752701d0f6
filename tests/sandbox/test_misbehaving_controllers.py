"""A user's controller cannot end or stall a run unseen: ``sys.exit`` at import or in compute
is a one-line error, exit 2, naming the module and the call; a tick that overruns its
wall-time deadline (afc_hil.loop.deadline) stops the run naming the tick, the side and the
controller, and the session so far reads back."""

from __future__ import annotations

from pathlib import Path

import pytest

from afc_hil.experiment.loading import ExperimentError, load_experiment
from afc_hil.experiment.runner import run_experiment, tick_deadline
from afc_hil.loop.deadline import DeadlineExceeded
from afc_hil.loop.master import RunError
from afc_hil.sessions.mcap_log import McapSessionWriter, read_session
from tests.user_experiment import run_cli, write_toy_experiment

HERE = Path(__file__).resolve().parent


@pytest.fixture
def experiment(tmp_path: Path, crashing_fmu):
    """``experiment(params, class_path)``: a 0.5 s run of a working user FMU (x1' = −x1) under
    ``class_path`` with ``[controller.params]`` ``params``."""
    fmu = crashing_fmu("working", 2)

    def write(params: str, class_path: str = "misbehaving.controllers:Misbehaving") -> Path:
        return write_toy_experiment(tmp_path / "misbehaving.toml", fmu, duration_s=0.5,
                                    controller_class=class_path, python_path=HERE, params=params)

    return write


def test_sys_exit_in_compute_is_one_line_exit_2_naming_the_module_and_the_call(tmp_path, experiment):
    path = experiment("exit_code = 0\nat_tick = 3")
    done = run_cli("run", str(path), "--conditions", "ideal", "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "run stopped at tick 3 (t = 0.03 s): sys.exit(0) called in misbehaving.controllers.compute()" in lines[0]
    assert "misbehaving.controllers:Misbehaving" in lines[0]
    data = read_session(tmp_path / "out" / "session.mcap")
    assert len(data.channels["/control"]["t"]) == 3  # ticks 0, 1, 2 were recorded


def test_sys_exit_at_import_is_one_line_exit_2_naming_the_module(tmp_path, experiment):
    path = experiment("", class_path="misbehaving.exits_at_import:Nothing")
    done = run_cli("run", str(path), "--conditions", "ideal", "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "exits_at_import.py" in lines[0] and "called sys.exit(0)" in lines[0], done.stderr
    assert not (tmp_path / "out").exists()


def test_a_tick_over_its_deadline_stops_the_run_naming_tick_side_and_controller(tmp_path, experiment):
    exp = load_experiment(experiment("sleep_s = 30.0\nat_tick = 4"))
    session = tmp_path / "session.mcap"
    with pytest.raises(RunError) as info:
        run_experiment(exp, "ideal", observers=(McapSessionWriter(session),), tick_deadline_s=0.3)
    message = str(info.value)
    assert isinstance(info.value.__cause__, DeadlineExceeded)
    assert message.startswith("run stopped at tick 4 (t = 0.04 s) on the controller side: DeadlineExceeded: ")
    assert "'misbehaving.controllers:Misbehaving'" in message and "deadline" in message
    data = read_session(session)
    assert len(data.channels["/plant/state"]["t"]) == 4


def test_the_file_sets_the_deadline_and_a_bad_value_is_one_line(tmp_path, experiment):
    exp = load_experiment(experiment("sleep_s = 0.0"))
    assert tick_deadline(exp).seconds == 1.0
    assert tick_deadline(exp, float("inf")).active is False
    for bad in (0.0, -1.0, float("nan"), "1"):
        with pytest.raises(ExperimentError, match="tick_deadline_s must be a number of seconds > 0"):
            tick_deadline(exp, bad)


def test_a_slow_but_finishing_controller_under_the_deadline_runs_to_the_end(tmp_path, experiment):
    exp = load_experiment(experiment("sleep_s = 0.02\nat_tick = 0"))
    data = run_experiment(exp, "ideal", duration=0.1, tick_deadline_s=5.0)
    assert len(data.channels["/control"]["t"]) == 10


def test_run_tick_deadline_option_stops_a_stalled_controller_in_one_line_exit_2(tmp_path, experiment):
    path = experiment("sleep_s = 30.0\nat_tick = 2")
    done = run_cli("run", str(path), "--conditions", "ideal", "--out", str(tmp_path / "out"), "--tick-deadline", "0.3")
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "tick 2 took more than 0.3 s of wall time" in lines[0], done.stderr
    assert "on the controller side" in lines[0]
    assert len(read_session(tmp_path / "out" / "session.mcap").channels["/control"]["t"]) == 2


def test_run_tick_deadline_s_from_the_file_stops_a_stalled_controller(tmp_path, experiment):
    path = experiment("sleep_s = 30.0\nat_tick = 3")
    path.write_text(path.read_text() + "\n[run]\ntick_deadline_s = 0.3\n")
    exp = load_experiment(path)  # [run] is a known table
    assert tick_deadline(exp).seconds == 0.3
    with pytest.raises(RunError, match=r"run stopped at tick 3 .* more than 0.3 s of wall time") as info:
        run_experiment(exp, "ideal")
    assert isinstance(info.value.__cause__, DeadlineExceeded)


@pytest.mark.parametrize("table, wrong", [("tick_deadline_s = -1.0", "tick_deadline_s must be a number"),
                                          ("tick_deadline = 1.0", "only tick_deadline_s")])
def test_a_bad_run_table_in_the_file_is_one_line(tmp_path, experiment, table, wrong):
    path = experiment("sleep_s = 0.0")
    path.write_text(path.read_text() + f"\n[run]\n{table}\n")
    with pytest.raises(ExperimentError, match=rf"misbehaving.toml: \[run\].*{wrong}"):
        run_experiment(load_experiment(path), "ideal")


def test_the_run_table_is_read_from_each_texts_own_run_table(tmp_path, experiment):
    path = experiment("sleep_s = 0.0")
    base = path.read_text()
    seen = []
    for seconds in (0.3, 0.7, 0.3):  # parsed once per text: an edited file is read again
        path.write_text(base + f"\n[run]\ntick_deadline_s = {seconds}\n")
        seen.append(tick_deadline(load_experiment(path)).seconds)
    assert seen == [0.3, 0.7, 0.3]

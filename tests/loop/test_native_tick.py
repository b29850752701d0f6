"""The tick's glue in C (afc_hil/loop/native_tick.py, docs/performance.md round 9) records the
Python tick's numbers bit for bit in every experiment, condition and disturbance, and stops on
the same errors with the same words, tick and side; a loop it does not take says why."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from afc_hil.controllers.base import ConfigError
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _loop, _make_plant, make_controller, run_experiment
from afc_hil.loop import native_tick
from afc_hil.loop.controller_side import ControllerSide
from afc_hil.loop.master import run_loop
from afc_hil.loop.rig import RigSide
from tests.same_bits import assert_same_bits

ROOT = Path(__file__).resolve().parents[2]
CASES = [(path.name, cond, dist) for path in sorted((ROOT / "experiments").glob("*.toml"))
         for exp in [load_experiment(path)] for cond in exp.conditions_available for dist in exp.disturbances_for(cond)]
#: The experiments whose loops the C tick takes (in both conditions, but the tank's implementation).
TAKEN = ("h13_cartpole_dfls", "p97_rip_")


def _run(monkeypatch, flag: str, name: str, cond: str, dist: str):
    monkeypatch.setenv(native_tick.SWITCH, flag)
    return run_experiment(load_experiment(ROOT / "experiments" / name), cond, dist, backend="fmu2")


@pytest.mark.parametrize("name, cond, dist", CASES)
def test_the_c_tick_records_the_python_ticks_numbers_bit_for_bit(monkeypatch, name, cond, dist):
    python, native = (_run(monkeypatch, flag, name, cond, dist) for flag in ("0", "1"))
    assert_same_bits(python, native)


def _loop_of(name: str, cond: str = "implementation", ticks: int = 200):
    exp = load_experiment(ROOT / "experiments" / name)
    plant, _ = _make_plant(exp, "fmu2")
    loop = _loop(exp, exp.condition(cond), exp.disturbance("nominal", cond), plant,
                 make_controller(exp, cond), exp.duration, exp.seed)
    return plant, dataclasses.replace(loop, n_ticks=ticks)


def _reason(loop) -> str:
    rig, ctrl = RigSide.of(loop), ControllerSide.of(loop)
    return native_tick.native_ticks(rig, ctrl, 0, float, (), loop.n_ticks, loop.period_s, None)[1]


@pytest.mark.parametrize("name, cond", [(p.name, c) for p in sorted((ROOT / "experiments").glob("*.toml"))
                                        for c in ("ideal", "implementation")])
def test_it_takes_the_pendulums_and_the_cartpoles_loops_and_says_why_not_the_others(monkeypatch, name, cond):
    monkeypatch.delenv(native_tick.SWITCH, raising=False)
    plant, loop = _loop_of(name, cond)
    try:
        why = _reason(loop)
    finally:
        plant.close()
    taken = name.startswith(TAKEN) or (name.startswith("p97_tank") and cond == "ideal")
    assert (why == "") == taken, why
    if name.startswith("p97_ballbeam"):
        assert why == "sensor 'ball_diode': its chain is not empty nor one encoder"


def test_the_switch_turns_it_off_and_a_bad_value_is_one_clear_error(monkeypatch):
    plant, loop = _loop_of("p97_rip_lqr.toml")
    try:
        monkeypatch.setenv(native_tick.SWITCH, "0")
        assert _reason(loop) == f"{native_tick.SWITCH}=0"
        monkeypatch.setenv(native_tick.SWITCH, "yes")
        with pytest.raises(ConfigError, match=f"{native_tick.SWITCH} must be 0 or 1, got 'yes'"):
            _reason(loop)
    finally:
        plant.close()


class Rows:
    def __init__(self, fail_at: int | None = None) -> None:
        self.rows, self.fail_at = [], fail_at

    def start(self, metadata, fields) -> None:
        self.rows = []

    def record_rows(self, t, rows) -> None:
        if len(self.rows) == self.fail_at:
            raise OSError(f"disk full at t = {t}")
        self.rows.append((t, rows))

    def finish(self) -> None:
        pass


def _both(monkeypatch, name: str, patch, observer_fail_at: int | None = None, progress: bool = False):
    """(what each way gave: the rows, the progress and the error as (type, message, notes)) for flag 0, 1."""
    out = {}
    for flag in ("0", "1"):
        monkeypatch.setenv(native_tick.SWITCH, flag)
        plant, loop = _loop_of(name)
        patch(plant, loop.controller)
        obs, seen = Rows(observer_fail_at), []
        error = None
        try:
            run_loop(loop, [obs], {}, progress=seen.append if progress else None)
        except Exception as exc:  # compared below, both ways
            error = (type(exc).__name__, str(exc), getattr(exc, "__notes__", None))
        finally:
            plant.close()
        out[flag] = (repr(obs.rows), seen, error)
    return out


def _at_tick(k_bad: int, real, bad):
    """A function calling ``real`` but at its call number ``k_bad``, where it gives ``bad(value)``."""
    calls = [0]

    def fn(*args):
        value = real(*args)
        calls[0] += 1
        return bad(value) if calls[0] == k_bad + 1 else value

    return fn


def _nan_angle(plant, ctrl):
    plant.outputs = _at_tick(37, plant.outputs, lambda y: (math.nan, *y[1:]))


def _nan_command(plant, ctrl):
    ctrl.update = _at_tick(23, ctrl.update, lambda u: math.nan)


@pytest.mark.parametrize("patch, where, words", [(_nan_angle, "tick 37 rig", "angle is nan"),
                                                 (_nan_command, "tick 23 controller", "input is nan")],
                         ids=["into an encoder", "into the DAC"])
def test_a_nan_stops_the_run_the_same_way(monkeypatch, patch, where, words):
    got = _both(monkeypatch, "p97_rip_lqr.toml", patch)
    assert got["0"] == got["1"]
    kind, message, _ = got["1"][2]
    tick, side = where.rsplit(" ", 1)
    assert kind == "RunError" and tick in message and side in message and words in message


def test_commands_of_other_number_types_give_the_same_rows(monkeypatch):
    def patch(plant, ctrl):
        update = _at_tick(11, ctrl.update, lambda u: 2)
        ctrl.update = _at_tick(12, update, lambda u: np.float64(-1.25))

    got = _both(monkeypatch, "p97_rip_lqr.toml", patch)
    assert got["0"] == got["1"] and got["1"][2] is None


def test_a_bug_in_the_controller_propagates_as_itself_with_the_same_note(monkeypatch):
    def patch(plant, ctrl):
        def broken(value):
            raise ZeroDivisionError("the law divided by zero")
        ctrl.update = _at_tick(58, ctrl.update, broken)

    got = _both(monkeypatch, "p97_rip_iafc_known.toml", patch)
    assert got["0"] == got["1"]
    kind, message, notes = got["1"][2]
    assert kind == "ZeroDivisionError" and notes and "tick 58" in notes[0] and "controller" in notes[0]


def test_a_diagnostics_row_of_the_wrong_length_is_the_same_run_error(monkeypatch):
    def patch(plant, ctrl):
        ctrl.diagnostics_row = _at_tick(90, ctrl.diagnostics_row, lambda row: row[:-1])

    got = _both(monkeypatch, "p97_rip_lqr.toml", patch)
    assert got["0"] == got["1"]
    assert got["1"][2][0] == "RunError" and "diagnostics values for its" in got["1"][2][1]


def test_an_observer_failing_and_the_progress_are_the_same(monkeypatch):
    got = _both(monkeypatch, "p97_rip_lqr.toml", lambda plant, ctrl: None, observer_fail_at=150, progress=True)
    assert got["0"] == got["1"]
    assert "tick 150" in got["1"][2][1] and "observer" in got["1"][2][1]
    got = _both(monkeypatch, "h13_cartpole_dfls.toml", lambda plant, ctrl: None, progress=True)
    assert got["0"] == got["1"] and got["1"][1][-1] == 1.0 and len(got["1"][1]) == 101


def test_a_stalled_tick_on_the_c_tick_is_interrupted_and_named(monkeypatch):
    import time

    from afc_hil.loop.deadline import TickDeadline, TickWatchdog
    from afc_hil.loop.errors import RunError

    monkeypatch.setenv(native_tick.SWITCH, "1")
    plant, loop = _loop_of("p97_rip_lqr.toml")

    def stall(u):
        time.sleep(30.0)
        return u

    loop.controller.update = _at_tick(40, loop.controller.update, stall)
    try:
        assert _reason(loop) == ""
        with TickWatchdog(plant, loop.period_s, loop.n_ticks, TickDeadline(0.3, first_tick_s=5.0), "run") as dog:
            dog.arm()
            started = time.monotonic()
            with pytest.raises(RunError, match=r"run stopped at tick 40 \(t = 0.4 s\) on the controller side: "
                                               r"DeadlineExceeded: .*tick 40 took more than 0.3 s"):
                run_loop(loop, [Rows()], {})
            assert time.monotonic() - started < 10.0
    finally:
        plant.close()


def _kept_rows(monkeypatch, patch=None) -> list[tuple]:
    """The rows the C tick handed an observer, ticks 1 on (tick 0 is the Python tick's)."""
    monkeypatch.setenv(native_tick.SWITCH, "1")
    plant, loop = _loop_of("p97_rip_lqr.toml", ticks=50)
    if patch is not None:
        patch(loop.controller)
    obs = Rows()
    try:
        run_loop(loop, [obs], {})
    finally:
        plant.close()
    return [rows for _, rows in obs.rows[1:]]


def test_the_c_tick_untracks_rows_of_numbers_and_strings_as_the_collector_would(monkeypatch):
    import gc

    kept = _kept_rows(monkeypatch)
    assert len(kept) == 49
    # every channel's row and the tick's tuple of them: never traversed by a collection again
    assert not any(gc.is_tracked(rows) or any(map(gc.is_tracked, rows)) for rows in kept)


def test_a_row_holding_a_container_stays_tracked(monkeypatch):
    import gc

    def patch(ctrl):
        real = ctrl.diagnostics_row
        ctrl.diagnostics_row = lambda: (*real()[:-1], [0.0])  # a list can be in a cycle

    kept = _kept_rows(monkeypatch, patch)
    assert all(gc.is_tracked(rows) and gc.is_tracked(rows[4]) for rows in kept)
    assert not any(gc.is_tracked(rows[2]) for rows in kept)  # the reference's row is still numbers


def test_building_the_helper_is_not_counted_in_tick_0(monkeypatch):
    """A slow build (a compiler in an emulated VM took over 10 s) happens before the observers
    start, so before the run's tick deadline is armed."""
    import time

    from afc_hil.experiment.runner import armed_after_start
    from afc_hil.loop.deadline import TickDeadline, TickWatchdog

    real_load = native_tick._load

    def slow_load(target):
        time.sleep(1.0)
        return real_load(target)

    monkeypatch.setenv(native_tick.SWITCH, "1")
    monkeypatch.setattr(native_tick, "_load", slow_load)
    plant, loop = _loop_of("p97_rip_lqr.toml", ticks=20)
    obs = Rows()
    try:
        with TickWatchdog(plant, loop.period_s, loop.n_ticks, TickDeadline(0.3, first_tick_s=0.5), "run") as dog:
            run_loop(loop, armed_after_start([obs], dog.arm), {})
    finally:
        plant.close()
    assert len(obs.rows) == 20

"""The replay that times the master's own work without timers (benchmarks/replay_loop.py,
docs/performance.md round 9) hands the instruments, the reference and the recorder the real
run's values: the replayed rows are the recorded run's to the bit, and a replay given other
values does not pass for it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _loop, _make_plant, make_controller
from benchmarks import replay_loop

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(params=["p97_rip_lqr.toml", "p97_rip_iafc_known.toml", "p97_tank_iafc.toml", "p97_ballbeam_dafc.toml", "h13_cartpole_dfls.toml"])
def loop(request):
    exp = load_experiment(ROOT / "experiments" / request.param)
    cond, dist = exp.condition("implementation"), exp.disturbance("nominal", "implementation")
    plant, _ = _make_plant(exp, "fmu2")
    lp = _loop(exp, cond, dist, plant, make_controller(exp, "implementation"), exp.duration, exp.seed)
    yield dataclasses.replace(lp, n_ticks=300)
    plant.close()


def test_a_replayed_run_gives_the_recorded_rows_to_the_bit(loop):
    rec = replay_loop.record_run(loop)
    assert len(rec.outputs) == len(rec.u) == len(rec.diagnostics) == len(rec.rows) == 300
    assert replay_loop.replayed_rows_match(loop, rec)


def test_the_real_plant_and_controller_are_whole_again_after_recording(loop):
    rec = replay_loop.record_run(loop)
    again = replay_loop.record_run(loop)  # wrappers put back: a second recording sees the same run
    assert repr(again.rows) == repr(rec.rows)
    assert "update" not in vars(loop.controller)


def test_a_replay_of_other_values_does_not_match(loop):
    rec = replay_loop.record_run(loop)
    k = 150
    rec.u[k] = rec.u[k] + 1e-3 if not isinstance(rec.u[k], tuple) else tuple(v + 1e-3 for v in rec.u[k])
    assert not replay_loop.replayed_rows_match(loop, rec)


def test_the_tick_loop_is_timed_per_tick_and_the_master_put_back(loop):
    from afc_hil.loop import master

    ticks = master._ticks
    rec = replay_loop.record_run(loop)
    us = replay_loop.tick_loop_us(replay_loop.replay(loop, rec), 2)
    assert 0 < us["best"] <= us["median"]
    assert master._ticks is ticks
    assert replay_loop.replay_calls_us(loop, rec, 1) > 0

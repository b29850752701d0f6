"""Each sensor and actuator fault changes what it should, and nothing outside its window."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.faults import make_fault
from afc_hil.faults.experiment import with_faults

EXPERIMENT = "experiments/p97_rip_lqr.toml"
START, LENGTH, RUN = 0.5, 0.2, 1.0


def _run(faults, conditions="ideal"):
    exp = with_faults(load_experiment(EXPERIMENT), faults)
    return run_experiment(exp, conditions, backend="python", duration=RUN)


@pytest.fixture(scope="module")
def clean():
    return {c: _run([], c) for c in ("ideal", "implementation")}


def _window(data, channel="/sensors"):
    t = data.channel(channel)["t"]
    return t, (t >= START) & (t < START + LENGTH)


def test_stuck_sensor_reads_the_last_value_over_exactly_the_window(clean):
    data = _run([make_fault("sensor_stuck", "pend_angle", START, LENGTH)])
    t, w = _window(data)
    y, y0 = data.channel("/sensors")["pend_angle"], clean["ideal"].channel("/sensors")["pend_angle"]
    first = np.flatnonzero(w)[0]
    assert np.all(y[w] == y0[first - 1])                    # the value of the tick before the window
    assert np.array_equal(y[:first], y0[:first])             # untouched before it
    assert y[np.flatnonzero(w)[-1] + 1] != y[first]          # and it moves again after it


@pytest.mark.parametrize("kind, params, expected", [
    ("sensor_offset", {"offset": 0.05}, lambda t: 0.05 + 0 * t),
    ("sensor_drift", {"rate_per_s": 0.2}, lambda t: 0.2 * (t - START)),
])
def test_offset_and_drift_add_exactly_their_term_inside_the_window(clean, kind, params, expected):
    data = _run([make_fault(kind, "base_angle", START, LENGTH, params)])
    t, w = _window(data)
    # the first faulty tick's reading differs by exactly the term; the loop reacts afterwards
    y, y0 = data.channel("/sensors")["base_angle"], clean["ideal"].channel("/sensors")["base_angle"]
    first = np.flatnonzero(w)[0]
    assert np.array_equal(y[:first], y0[:first])
    assert y[first] - y0[first] == pytest.approx(expected(t[first]), abs=1e-12)


def test_noise_burst_only_inside_the_window_and_on_its_own_stream(clean):
    data = _run([make_fault("sensor_noise", "pend_rate", START, LENGTH, {"sigma": 0.5})])
    t, w = _window(data)
    y, y0 = data.channel("/sensors")["pend_rate"], clean["ideal"].channel("/sensors")["pend_rate"]
    first = np.flatnonzero(w)[0]
    assert np.array_equal(y[:first], y0[:first])
    assert np.std(y[w] - y0[w]) > 0.1


def test_missed_counts_are_whole_counts_and_stay_lost(clean):
    # implementation: 4096-count encoders; 50 counts/s for 0.2 s loses floor(50 * (t - start))
    data = _run([make_fault("encoder_missed_counts", "base_angle", START, LENGTH, {"rate_hz": 50.0})], "implementation")
    t, w = _window(data)
    y = data.channel("/sensors")["base_angle"]
    truth = data.channel("/plant/state")["base_angle"]
    step = 2 * math.pi / 4096
    first = np.flatnonzero(w)[0]
    y0 = clean["implementation"].channel("/sensors")["base_angle"]
    assert np.array_equal(y[:first], y0[:first])
    lost_end = math.floor(50.0 * (t[np.flatnonzero(w)[-1]] - START))
    # after the window the reading lags the truth by the lost counts (± the quantization count)
    err = (truth[~w & (t >= START)] - y[~w & (t >= START)]) / step
    assert np.all(np.abs(err - lost_end) <= 1.0 + 1e-9)


def test_photodiode_dark_reads_diode_zero():
    exp = with_faults(load_experiment("experiments/p97_ballbeam_dafc.toml"),
                      [make_fault("photodiode_dark", "ball_diode", START, LENGTH)])
    data = run_experiment(exp, "implementation", backend="python", duration=RUN)
    t, w = _window(data)
    y = data.channel("/sensors")["ball_diode"]
    assert np.all(y[w] == 0.0) and np.any(y[~w] != 0.0)


def test_actuator_stuck_holds_the_last_applied_input(clean):
    data = _run([make_fault("actuator_stuck", "actuator", START, LENGTH)])
    t, w = _window(data, "/control")
    u = data.channel("/control")["u_applied"]
    first = np.flatnonzero(w)[0]
    assert np.all(u[w] == u[first - 1])
    assert np.array_equal(u[:first], clean["ideal"].channel("/control")["u_applied"][:first])


def test_actuator_limited_and_dead_zone_bound_the_applied_input():
    data = _run([make_fault("actuator_limited", "actuator", START, LENGTH, {"fraction": 0.1})], "implementation")
    t, w = _window(data, "/control")
    assert np.max(np.abs(data.channel("/control")["u_applied"][w])) <= 0.5 + 1e-12  # 0.1 x the 5 V amplifier
    data = _run([make_fault("actuator_dead_zone", "actuator", START, LENGTH, {"growth_per_s": 10.0})])
    t, w = _window(data, "/control")
    control = data.channel("/control")
    u, ua = control["u"][w], control["u_applied"][w]
    width = 10.0 * (t[w] - START)
    assert np.all(np.where(np.abs(u) <= width, ua == 0.0, np.isclose(np.abs(ua), np.abs(u) - width)))


def test_no_faults_is_the_same_experiment():
    exp = load_experiment(EXPERIMENT)
    assert with_faults(exp, []) is exp and exp.faults == ()

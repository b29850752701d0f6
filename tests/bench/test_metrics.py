"""Metrics against closed-form values on synthetic sessions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afc_hil.bench.metrics import MetricsError, compute_metrics, metrics_from_json, metrics_json, wrap_angle
from synthetic_session import first_order_step, session_from_arrays


def test_first_order_step_matches_closed_form():
    amplitude, tau, duration = 2.0, 1.5, 20.0
    m = compute_metrics(first_order_step(amplitude, tau, duration, dt_s=0.001))
    decay = math.exp(-duration / tau)
    assert m["iae"] == pytest.approx(amplitude * tau * (1 - decay), rel=1e-6)
    assert m["ise"] == pytest.approx(amplitude**2 * tau / 2 * (1 - decay**2), rel=1e-6)
    assert m["rms_error"] == pytest.approx(math.sqrt(amplitude**2 * tau / 2 / duration), rel=1e-6)
    assert m["max_abs_error"] == pytest.approx(amplitude)
    # first tick inside the 2 % band: tau ln(1/0.02), to one tick
    assert m["settling_time"] == pytest.approx(tau * math.log(1 / 0.02), abs=1.001e-3)
    assert m["overshoot"] == 0.0
    assert m["steady_state_error"] == pytest.approx(amplitude * math.exp(-19 / tau), rel=0.2)
    assert m["control_energy"] == pytest.approx(amplitude**2 * duration)
    assert m["mean_u"] == pytest.approx(amplitude)
    assert m["saturated_fraction"] == 0.0 and math.isnan(m["time_to_first_saturation"])
    assert m["all_finite"] == 1.0


def test_underdamped_step_overshoot_and_last_step():
    # y = r(1 - e^{-ζωt}(cos ω_d t + ζ/sqrt(1-ζ²) sin ω_d t)), a second step at 10 s from 1 to 3
    zeta, wn, dt = 0.3, 4.0, 1e-3
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.arange(0, 20 + dt / 2, dt)

    def response(s):
        return 1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * s))

    ref = np.where(t < 10, 1.0, 3.0)
    y = np.where(t < 10, response(t), 1.0 + 2.0 * response(np.clip(t - 10, 0, None)))
    m = compute_metrics(session_from_arrays(t, y, ref, 0.0, band=0.05 * 2.0))
    assert m["overshoot"] == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=2e-3)
    # envelope bound: the 5 % settling of the second step, within one oscillation half-period
    assert 2.0 < m["settling_time"] < 3.2


def test_saturation_fraction_and_first_time():
    dt = 1e-3
    t = np.arange(0, 2 * math.pi * 5 + dt / 2, dt)
    u_cmd = 6 * np.sin(t)
    u = np.clip(u_cmd, -5, 5)
    m = compute_metrics(session_from_arrays(t, np.zeros_like(t), 0.0, u_cmd, u_applied=u, u_min=-5, u_max=5))
    assert m["saturated_fraction"] == pytest.approx(1 - 2 / math.pi * math.asin(5 / 6), abs=2e-3)
    assert m["time_to_first_saturation"] == pytest.approx(math.asin(5 / 6), abs=dt)
    assert m["max_abs_u"] == pytest.approx(5.0)
    assert m["mean_u"] == pytest.approx(0.0, abs=1e-3)


def _pendulum(fall_at=None, rate=0.3, catch=2.0, dt=0.01, duration=10.0):
    t = np.arange(int(round(duration / dt)) + 1) * dt
    after = np.clip(t - catch, 0, None)
    angle = np.where(t < catch, np.pi - 0.5 * t, 0.3 * np.exp(-after / 0.2) * np.cos(8 * after))
    if fall_at is not None:
        angle = np.where(t < fall_at, angle, 2.0 * (t - fall_at))
    angle = angle + 2 * np.pi * (t >= catch)  # continuous, not wrapped: one turn more
    base = rate * after
    mode = np.where(t < catch, "swing_up", "balance").astype(object)
    state = {"pend_angle": angle, "pend_rate": np.gradient(angle, dt), "base_angle": base,
             "base_rate": np.full_like(t, rate)}
    return session_from_arrays(t, wrap_angle(angle), 0.0, -1.2, mode=mode, plant="RotaryPendulum",
                               u_min=-5, u_max=5, band=0.05, state=state)


def test_pendulum_metrics_count_from_one_second_after_the_catch():
    m = compute_metrics(_pendulum())
    assert m["caught_at"] == pytest.approx(2.0)
    assert m["window_start"] == pytest.approx(3.0)
    assert m["balanced"] is True
    assert m["base_drift"] == pytest.approx(0.3 * 7.0)
    assert m["base_excursion_final"] == pytest.approx(0.3 * 5.0)
    assert m["base_rate_final"] == pytest.approx(0.3)
    # error window [3, 10] only: the catch's 0.3 rad does not count, the decayed tail does
    s = np.arange(100, 801) * 0.01
    assert m["max_abs_error"] == pytest.approx(np.max(np.abs(0.3 * np.exp(-s / 0.2) * np.cos(8 * s))), rel=1e-9)
    assert m["max_abs_error"] < 0.3 * math.exp(-5)
    assert m["mean_u"] == pytest.approx(-1.2)


def test_pendulum_that_falls_is_not_balanced():
    m = compute_metrics(_pendulum(fall_at=8.5, rate=0.0))
    assert m["balanced"] is False and m["base_drift"] == 0.0
    assert m["max_abs_angle_after_catch"] == pytest.approx(2.0 * 1.5)  # 2 rad/s for 1.5 s


def test_nan_metrics_survive_json_and_missing_fields_are_named():
    m = compute_metrics(first_order_step(duration_s=2.0, dt_s=0.01))
    back = metrics_from_json(metrics_json(m))
    assert math.isnan(back["time_to_first_saturation"]) and back["iae"] == m["iae"]
    data = first_order_step(duration_s=1.0, dt_s=0.01)
    del data.channels["/control"]["u_applied"]
    with pytest.raises(MetricsError, match="'/control' has no field 'u_applied'"):
        compute_metrics(data)
    data = first_order_step(duration_s=1.0, dt_s=0.01)
    data.metadata["settling_band"] = "wide"
    with pytest.raises(MetricsError, match="settling_band"):
        compute_metrics(data)

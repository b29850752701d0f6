"""Metrics against closed-form values on synthetic sessions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afc_hil.review.metrics import MetricsError, compute_metrics, metrics_from_json, metrics_json, wrap_angle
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


def _second_order(zeta, wn, s):
    """Unit step response of ω_n²/(s² + 2ζω_n s + ω_n²) at times s ≥ 0."""
    wd = wn * math.sqrt(1 - zeta**2)
    return 1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * s))


def _peak_overshoot(zeta):
    return math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))


def test_overshoot_is_per_step_and_the_worst_counts():
    # the ball's pattern (models.md C.7): a large overshoot on the first step, little on the last;
    # step 1: 5 -> 12 with zeta 0.3, step 2 at 10 s: 12 -> 8 with zeta 0.7
    dt, wn = 1e-3, 4.0
    t = np.arange(0, 20 + dt / 2, dt)
    ref = np.where(t < 10, 12.0, 8.0)
    y = np.where(t < 10, 5.0 + 7.0 * _second_order(0.3, wn, t), 12.0 - 4.0 * _second_order(0.7, wn, np.clip(t - 10, 0, None)))
    m = compute_metrics(session_from_arrays(t, y, ref, 0.0, band=1.0))
    assert m["steps"] == 2 and m["step1_at"] == 0.0 and m["step2_at"] == pytest.approx(10.0)
    assert m["overshoot_step1"] == pytest.approx(_peak_overshoot(0.3), rel=2e-3)
    assert m["overshoot_step2"] == pytest.approx(_peak_overshoot(0.7), rel=2e-2)
    assert m["overshoot"] == m["overshoot_step1"]


def test_settling_and_steady_error_per_step_match_first_order_closed_forms():
    # step 1: 0 -> 2 (tau 1.5 s); step 2 at 10 s: y(10) -> 1 (tau 0.5 s) with a steady offset 0.01
    dt, tau1, tau2, b = 1e-3, 1.5, 0.5, 0.04
    t = np.arange(0, 20 + dt / 2, dt)
    y10 = 2.0 * (1 - math.exp(-10 / tau1))
    s = np.clip(t - 10, 0, None)
    y = np.where(t < 10, 2.0 * (1 - np.exp(-t / tau1)), 1.01 + (y10 - 1.01) * np.exp(-s / tau2))
    m = compute_metrics(session_from_arrays(t, y, np.where(t < 10, 2.0, 1.0), 0.0, band=b))
    assert m["settling_time_step1"] == pytest.approx(tau1 * math.log(2.0 / b), abs=1.001e-3)
    # |e| = 0.01 + (y10 - 1.01) e^{-s/tau2} <= b  <=>  s >= tau2 ln((y10 - 1.01)/(b - 0.01))
    assert m["settling_time_step2"] == pytest.approx(tau2 * math.log((y10 - 1.01) / (b - 0.01)), abs=1.001e-3)
    assert m["settling_time"] == m["settling_time_step1"]
    # steady error: the mean over the last 10 % of each segment
    tail1 = np.arange(9.0, 10.0 - dt / 2, dt)
    assert m["steady_state_error_step1"] == pytest.approx(np.mean(2.0 * np.exp(-tail1 / tau1)), rel=1e-3)
    assert m["steady_state_error_step2"] == pytest.approx(0.01, rel=1e-3)
    assert m["steady_state_error"] == m["steady_state_error_step2"]  # the worst of the two


def test_band_is_two_percent_of_each_steps_own_size():
    # step 1: 0 -> 4 (tau 1.5 s, size 4, band 0.08); step 2 at 10 s: 4 -> 3 (tau 0.5 s, size 1, band 0.02)
    dt, tau1, tau2 = 1e-3, 1.5, 0.5
    t = np.arange(0, 20 + dt / 2, dt)
    y10 = 4.0 * (1 - math.exp(-10 / tau1))
    s = np.clip(t - 10, 0, None)
    y = np.where(t < 10, 4.0 * (1 - np.exp(-t / tau1)), 3.0 + (y10 - 3.0) * np.exp(-s / tau2))
    ref = np.where(t < 10, 4.0, 3.0)
    m = compute_metrics(session_from_arrays(t, y, ref, 0.0, band_fraction=0.02))
    assert m["settling_band_step1"] == pytest.approx(0.08) and m["settling_band_step2"] == pytest.approx(0.02)
    # first order: |e| = S e^{-s/tau} <= 0.02 S  <=>  s >= tau ln(1/0.02), for either size
    assert m["settling_time_step1"] == pytest.approx(tau1 * math.log(4.0 / 0.08), abs=1.001e-3)
    assert m["settling_time_step2"] == pytest.approx(tau2 * math.log((y10 - 3.0) / 0.02), abs=1.001e-3)
    # one band for the run (2 % of the span of y(0) and r, 0.08) would settle step 2 earlier
    whole_run = compute_metrics(session_from_arrays(t, y, ref, 0.0, band=0.08))
    assert whole_run["settling_time_step2"] == pytest.approx(tau2 * math.log((y10 - 3.0) / 0.08), abs=1.001e-3)
    assert whole_run["settling_time_step2"] < m["settling_time_step2"] - 0.6


def test_first_segment_steps_from_the_initial_output_and_a_rise_by_its_span():
    # the tank's rise 3 -> 6(1 - e^{-5}) + ... : size = its span from y(0) = 3; then the step to 4 gal
    dt = 0.25
    t = np.arange(0, 400 + dt / 2, dt)
    rise = t < 200
    ref = np.where(rise, 3 + 3 * (1 - np.exp(-t / 40)), 4.0)
    rate = np.where(rise, 3 / 40 * np.exp(-t / 40), 0.0)
    m = compute_metrics(session_from_arrays(t, ref, ref, 0.0, band_fraction=0.02, rate=rate))
    end_of_rise = 3 + 3 * (1 - math.exp(-199.75 / 40))
    assert m["settling_band_step1"] == pytest.approx(0.02 * (end_of_rise - 3.0), rel=1e-12)
    assert m["settling_band_step2"] == pytest.approx(0.02 * (end_of_rise - 4.0), rel=1e-12)


def test_old_sessions_with_one_absolute_band_still_read_and_bad_rules_are_named():
    data = first_order_step(duration_s=4.0, dt_s=0.01)
    del data.metadata["settling_band_fraction"]
    data.metadata["settling_band"] = "0.5"  # a session written before the band was per step
    m = compute_metrics(data)
    assert m["settling_band_step1"] == 0.5
    assert m["settling_time_step1"] == pytest.approx(1.5 * math.log(2.0 / 0.5), abs=0.0101)
    for key, value, message in (("settling_band_fraction", "1.5", "not in \\(0, 1\\)"),
                                ("settling_band_fraction", "nan", "not in"), ("settling_band", "-1", "> 0")):
        bad = first_order_step(duration_s=1.0, dt_s=0.01)
        bad.metadata.pop("settling_band_fraction")
        bad.metadata[key] = value
        with pytest.raises(MetricsError, match=f"'{key}' = .*{message}"):
            compute_metrics(bad)
    bare = first_order_step(duration_s=1.0, dt_s=0.01)
    del bare.metadata["settling_band_fraction"]
    with pytest.raises(MetricsError, match="neither 'settling_band_fraction' nor 'settling_band'"):
        compute_metrics(bare)


def test_a_step_that_never_settles_makes_the_aggregate_never():
    dt = 1e-2
    t = np.arange(0, 20 + dt / 2, dt)
    ref = np.where(t < 10, 2.0, 1.0)
    y = np.where(t < 10, 2.0, 1.5)  # the first segment starts settled, the second never reaches the band
    m = compute_metrics(session_from_arrays(t, y, ref, 0.0, band=0.1))
    assert m["settling_time_step1"] == 0.0 and math.isnan(m["overshoot_step1"])  # no step at t = 0
    assert math.isnan(m["settling_time_step2"]) and math.isnan(m["settling_time"])


def test_tank_profile_exponential_rise_is_one_segment_then_the_step():
    # models.md B.2: V_r = 3 + 3(1 - e^{-t/40}) on [0, 200) s, then 4 gal; y tracks the rise exactly,
    # then follows the step first-order (tau 20 s); 0.25 s ticks, the reference's rate given
    dt, tau, b = 0.25, 20.0, 0.06
    t = np.arange(0, 400 + dt / 2, dt)
    rise = t < 200
    ref = np.where(rise, 3 + 3 * (1 - np.exp(-t / 40)), 4.0)
    rate = np.where(rise, 3 / 40 * np.exp(-t / 40), 0.0)
    v200 = 3 + 3 * (1 - math.exp(-200 / 40))
    y = np.where(rise, ref, 4.0 + (v200 - 4.0) * np.exp(-np.clip(t - 200, 0, None) / tau))
    m = compute_metrics(session_from_arrays(t, y, ref, 0.0, band=b, rate=rate))
    assert m["steps"] == 2 and m["step2_at"] == 200.0
    assert m["settling_time_step1"] == 0.0 and math.isnan(m["overshoot_step1"])
    assert m["overshoot_step2"] == 0.0 and m["overshoot"] == 0.0
    assert m["settling_time_step2"] == pytest.approx(tau * math.log((v200 - 4.0) / b), abs=dt + 1e-9)
    # without its rate the exponential would read as a jump at every tick
    m_no_rate = compute_metrics(session_from_arrays(t, y, ref, 0.0, band=b))
    assert m_no_rate["steps"] > 700


def test_a_sine_sampled_at_its_peak_is_one_segment():
    # [H13]'s (pi/30) sin t at 1 ms, one tick on the extremum t = 2.5 pi (r' = 0 there): not a jump
    dt, amplitude = 1e-3, math.pi / 30
    t = np.arange(0, 20 + dt / 2, dt)
    t[7854] = 2.5 * math.pi
    data = session_from_arrays(t, amplitude * np.sin(t), amplitude * np.sin(t), 0.0, band_fraction=0.02,
                               rate=amplitude * np.cos(t))
    data.channels["/reference"]["accel"] = -amplitude * np.sin(t)
    assert compute_metrics(data)["steps"] == 1
    del data.channels["/reference"]["accel"]  # from the rate alone the extremum reads as a jump
    assert compute_metrics(data)["steps"] == 2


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


def test_pendulum_input_peak_from_the_catch_on():
    # swing-up at 4.9 V, a catch transient peaking at 3 V at 2.2 s, then 0.2 V: the window (from 3 s)
    # sees 0.2 V only, the balance peak from the catch on is 3 V
    data = _pendulum()
    t = data.channel("/control")["t"]
    u = np.where(t < 2.0, 4.9, 0.2)
    u = np.where(np.isclose(t, 2.2), 3.0, u)
    data.channels["/control"]["u"] = data.channels["/control"]["u_applied"] = u
    m = compute_metrics(data)
    assert m["max_abs_u_balance"] == pytest.approx(3.0) and m["max_abs_u"] == pytest.approx(0.2)
    never = _pendulum()
    never.channels["/control"]["mode"] = np.full(len(t), "swing_up", dtype=object)
    assert math.isnan(compute_metrics(never)["max_abs_u_balance"])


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
    data.metadata["settling_band_fraction"] = "wide"
    with pytest.raises(MetricsError, match="settling_band_fraction"):
        compute_metrics(data)


def test_the_tanks_true_k1_is_the_runs_effective_parameter():
    # implementation sets the rig's k1 = 0.0114 (plant_conditions); the metrics measure beta_hat
    # against that, not against the experiment file's or the variables table's value
    import json
    from pathlib import Path

    from afc_hil.experiment.loading import load_experiment
    from afc_hil.experiment.runner import run_experiment
    from plant_emulators.variables import plant_spec

    exp = load_experiment(Path(__file__).resolve().parents[2] / "experiments" / "p97_tank_iafc.toml")
    data = run_experiment(exp, "implementation", duration=5.0, backend="python")
    params = json.loads(data.metadata["plant_params"])
    assert params["k1"] == 0.0114 and params["delta1"] == 2.1  # the condition's rig constants
    m = compute_metrics(data)
    assert m["k1_true"] == 0.0114
    assert m["beta_hat_relative_error"] == abs(m["beta_hat_final"] - 0.0114) / 0.0114
    del data.metadata["plant_params"]  # a session written before plant_params: the old rule
    assert compute_metrics(data)["k1_true"] == float(plant_spec("TankProcess").parameter_defaults["k1"])

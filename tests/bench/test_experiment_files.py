"""Every experiment file loads and runs briefly in each of its conditions; bad files give one
clear line; runs are deterministic; disturbances switch at tick round(t/dt)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from afc_hil.experiment.loading import ExperimentError, load_experiment
from afc_hil.experiment.runner import run_experiment

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "experiments").glob("*.toml"))
METADATA = ("experiment_file", "experiment_toml", "plant", "plant_backend", "fmu_path", "fmu_sha256", "controller",
            "conditions", "disturbance", "seed", "period_s", "duration_s", "u_min", "u_max", "output_name",
            "output_units", "input_name", "input_units", "variable_units", "afc_hil_version", "fmpy_version", "numpy_version", "paper_figure")
#: The settling band's rule per plant (docs/metrics.md): one photodiode for the ball, else 2 % of each step.
BAND_RULE = {"BallBeam": ("settling_band", "1.0"), "RotaryPendulum": ("settling_band_fraction", "0.02"),
             "TankProcess": ("settling_band_fraction", "0.02"), "CartPole": ("settling_band_fraction", "0.02")}
INPUT_UNITS = {"BallBeam": "rad", "RotaryPendulum": "V", "TankProcess": "V", "CartPole": "N"}
EXPECTED_DURATION = {"RotaryPendulum": 10.0, "TankProcess": 400.0, "BallBeam": 20.0, "CartPole": 20.0}




def test_there_is_one_file_per_paper_design():
    assert {p.stem for p in FILES} >= {
        "p97_rip_lqr", "p97_rip_fl", "p97_rip_afl", "p97_rip_iafc", "p97_rip_iafc_known", "p97_rip_dafc_fl",
        "p97_rip_dafc_lqr", "p97_tank_fl", "p97_tank_iafc", "p97_ballbeam_fuzzy", "p97_ballbeam_dafc",
        "h13_cartpole_dfls"}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_file_loads_with_its_figure_duration_and_panels(path):
    exp = load_experiment(path, check_controller=False)
    assert exp.name == path.stem and exp.paper_figure
    assert exp.duration == EXPECTED_DURATION[exp.plant]
    assert exp.conditions_available == ("ideal", "implementation")
    assert exp.panels and {p.conditions for p in exp.panels} == {"ideal", "implementation"}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_file_runs_briefly_in_each_condition(path):
    exp = load_experiment(path)  # the controller id must be registered
    for cond in exp.conditions_available:
        period = exp.condition(cond).period_s
        data = run_experiment(exp, cond, "nominal", duration=20 * period)
        assert set(METADATA) <= set(data.metadata)
        assert data.metadata["conditions"] == cond and data.metadata["period_s"] == repr(period)
        key, value = BAND_RULE[exp.plant]
        assert data.metadata[key] == value
        assert {"settling_band", "settling_band_fraction"} - {key} - set(data.metadata) == \
            {"settling_band", "settling_band_fraction"} - {key}  # one rule, never both
        assert data.metadata["input_units"] == INPUT_UNITS[exp.plant]
        for name in ("/plant/state", "/sensors", "/reference", "/control", "/controller/diagnostics"):
            assert len(data.channel(name)["t"]) == 20
        ref = data.channel("/reference")
        assert np.all(np.isfinite(ref["y"])) and np.allclose(ref["error"], ref["value"] - ref["y"])


def test_same_seed_same_payloads_other_seed_other_noise():
    exp = load_experiment(ROOT / "experiments" / "p97_tank_fl.toml")
    a = run_experiment(exp, "implementation", "pump", duration=10.0, backend="python")
    b = run_experiment(exp, "implementation", "pump", duration=10.0, backend="python")
    c = run_experiment(exp, "implementation", "pump", duration=10.0, backend="python", seed=2)
    for name in a.channels:
        for field, values in a.channel(name).items():
            assert np.array_equal(values, b.channel(name)[field]), (name, field)
    assert not np.array_equal(a.channel("/sensors")["volume"], c.channel("/sensors")["volume"])
    assert np.array_equal(a.channel("/reference")["value"], c.channel("/reference")["value"])


def test_disturbance_switches_exactly_at_tick_round_t_over_dt(tmp_path):
    text = (ROOT / "experiments" / "p97_tank_fl.toml").read_text()
    path = tmp_path / "late_pump.toml"
    path.write_text(text + "\n[disturbances.pump]\nat_s = 1.3\n")
    exp = load_experiment(path)
    late = run_experiment(exp, "ideal", "pump", duration=5.0, backend="python").channel("/plant/state")["volume"]
    calm = run_experiment(exp, "ideal", "nominal", duration=5.0, backend="python").channel("/plant/state")["volume"]
    k = round(1.3 / 0.25)  # 5: the event is applied before tick 5's step, so volume differs from tick 6
    assert np.array_equal(late[: k + 1], calm[: k + 1])
    assert np.all(late[k + 1:] < calm[k + 1:])  # P3 drains the tank


def test_bolts_in_ideal_is_a_clear_error():
    exp = load_experiment(ROOT / "experiments" / "p97_rip_lqr.toml", check_controller=False)
    with pytest.raises(ExperimentError, match="disturbance 'bolts' acts only in implementation, not in 'ideal'"):
        run_experiment(exp, "ideal", "bolts")


def _bad(tmp_path: Path, old: str, new: str) -> Path:
    path = tmp_path / "x.toml"
    path.write_text((ROOT / "experiments" / "p97_tank_fl.toml").read_text().replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, message", [
    ('id = "tank_fl"', 'id = "tank_fl"\ngian = 2.0', r"\[controller\] unknown key 'gian'"),
    ('duration_s = 400.0', 'duraton_s = 400.0', r"\[top level\] unknown key 'duraton_s' \(did you mean 'duration_s'\?\)"),
    ('duration_s = 400.0', 'duration_s = "long"', r"\[top level\] 'duration_s' must be a number, got 'long'"),
    ('id = "tank_fl"', 'id = "tank_fll"', r"\[controller\] unknown controller 'tank_fll'"),
    ('id = "tank_fl"', 'id = "tank_fl"\n[controller.params]\nk_pp = 1.0', r"\[controller.params\] unknown parameter 'k_pp'"),
    ('volume = 3.0', 'volum = 3.0', r"\[plant.initial\] initial-value parameter 'volum_0' does not exist"),
    ('backend = "fmu2"', 'backend = "fmu4"', r"\[plant\] backend 'fmu4' is not one of"),
    ('kind = "piecewise"', 'kind = "piecewize"', r"\[reference\] unknown reference kind 'piecewize'"),
    ('[logging]', '[conditions.implementation]\nactuator = [{kind = "delay", samples = -2}]\n[logging]',
     r"\[conditions.implementation.actuator\]\[0\]: instrument 'delay': samples must be >= 0"),
    ('[logging]', '[conditions.ideal]\nparams = { k1 = nan }\n[logging]', r"\[conditions.ideal.params\] 'k1' must be a number"),
    ('disturbance = "pump"', 'disturbance = "bolts"', r"\[\[panels\]\] #1: TankProcess has no disturbance 'bolts'"),
])
def test_bad_file_gives_one_clear_line(tmp_path, old, new, message):
    with pytest.raises(ExperimentError, match=r"x\.toml: " + message) as info:
        load_experiment(_bad(tmp_path, old, new))
    assert "\n" not in str(info.value)


def test_missing_file_and_broken_toml(tmp_path):
    with pytest.raises(ExperimentError, match=r"nope\.toml: no such experiment file"):
        load_experiment(tmp_path / "nope.toml")
    (tmp_path / "broken.toml").write_text("name = \n")
    with pytest.raises(ExperimentError, match=r"broken\.toml: not valid TOML"):
        load_experiment(tmp_path / "broken.toml")


def test_condition_specific_controller_params_reach_that_condition_only():
    from afc_hil.experiment.loading import make_controller

    exp = load_experiment(ROOT / "experiments" / "h13_cartpole_dfls.toml")
    assert make_controller(exp, "implementation").params.u_max_N == 200.0
    assert make_controller(exp, "ideal").params.u_max_N == 2000.0


@pytest.mark.parametrize("stem", ["p97_rip_iafc", "p97_rip_iafc_known", "p97_rip_dafc_fl", "p97_rip_dafc_lqr"])
def test_adaptive_pendulum_files_use_the_lab_column_in_implementation_only(stem):
    # models.md A.8-A.9, A.11: the laboratory values, as the controllers' own implementation_defaults()
    from afc_hil.experiment.loading import make_controller

    exp = load_experiment(ROOT / "experiments" / f"{stem}.toml")
    lab, sim = make_controller(exp, "implementation").params, make_controller(exp, "ideal").params
    assert lab == type(lab).implementation_defaults()
    assert sim == type(sim)() and sim != lab


def test_variants_change_only_what_they_name():
    # the static-tilt alternative turns the pendulum encoder's upright by STATIC_TILT_RAD in implementation only;
    # a controller variant goes over [controller.conditions.implementation] too
    import math

    from afc_hil.experiment.loading import make_controller
    from afc_hil.reproduction.sweep import STATIC_TILT_RAD, with_variant

    exp = load_experiment(ROOT / "experiments" / "p97_rip_iafc_known.toml")
    tilted = with_variant(exp, "static_tilt")
    sensors = {s.name: s for s in tilted.condition("implementation").sensors}
    assert sensors["pend_angle"].instruments[0]["start_reading"] == pytest.approx(math.pi + STATIC_TILT_RAD)
    assert tilted.condition("ideal") == exp.condition("ideal")
    assert make_controller(tilted, "implementation").params == make_controller(exp, "implementation").params
    prior = with_variant(load_experiment(ROOT / "experiments" / "p97_rip_iafc.toml"), "identified_prior")
    lab = make_controller(prior, "implementation").params
    assert lab.prior.a2 == 49.1 and lab.w_alpha == 2.0  # the lab column kept, the prior replaced
    fl = with_variant(load_experiment(ROOT / "experiments" / "p97_rip_fl.toml"), "catch_0.6")
    assert make_controller(fl, "ideal").params.supervisor.theta_sw_rad == 0.6

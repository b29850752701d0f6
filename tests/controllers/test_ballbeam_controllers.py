"""Ball-and-beam controllers (models.md C.5–C.7) in closed loop with the Python emulator.

The loop: the controller at its period, the plant stepped one period holding θ_r, the
sensor the shadowed diode's index clip(round(x/0.01905), 0, 31) (as the paper used in
simulation too, models.md C.1), the reference 12 then 8 units (C.4).
"""

import math

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS, Reference
from afc_hil.controllers.ballbeam import BallBeamDAFCParams, BallBeamFuzzyParams, WindowedDifference
from afc_hil.controllers.base import ConfigError
from plant_emulators.plant import make_plant

DIODE_PITCH_M = 0.01905


def diode_index(position_m: float) -> float:
    return float(min(max(round(position_m / DIODE_PITCH_M), 0), 31))


def closed_loop(controller, duration_s: float, level_offset: float = 0.0):
    """Positions (units, true), diode indices and the controller's outputs at every tick."""
    plant = make_plant("BallBeam", backend="python")
    plant.reset({"level_offset": level_offset})
    T = controller.period
    n = round(duration_s / T)
    positions, diodes, outputs = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        x_m = plant.outputs()[0]
        positions[k], diodes[k] = x_m / DIODE_PITCH_M, diode_index(x_m)
        r_d = 12.0 if k * T < 10.0 else 8.0
        outputs[k] = controller.update(k, k * T, {"ball_diode": diodes[k]}, Reference(r_d))
        plant.step(outputs[k], T)
    return positions, diodes, outputs


def test_fuzzy_controller_reaches_diode_12_without_overshoot_in_ideal_conditions():
    c = CONTROLLERS.get("ballbeam_fuzzy")(period=0.001)
    positions, diodes, outputs = closed_loop(c, 8.0)
    assert diodes[0] == 5.0
    first_12 = int(np.argmax(diodes == 12.0))
    assert diodes[first_12] == 12.0 and first_12 * 0.001 < 3.0
    assert diodes.max() == 12.0  # never shadows diode 13
    assert positions.max() < 12.5
    assert np.all(diodes[-1000:] == 12.0)
    assert np.abs(outputs).max() <= 0.08 + 1e-12


def test_windowed_difference_uses_the_tick_indices():
    d = WindowedDifference(period=0.01, window=0.2)
    assert d.n == 20
    assert d.update(0, 5.0) == 0.0
    assert d.update(10, 6.0) == pytest.approx(1.0 / 0.1)
    assert d.update(20, 7.0) == pytest.approx(2.0 / 0.2)
    assert d.update(30, 7.0) == pytest.approx(1.0 / 0.2)  # window slid: tick 10 vs 30


def test_dafc_adapts_its_centres_in_ideal_conditions():
    c = CONTROLLERS.get("ballbeam_dafc")(period=0.001)
    assert c.diagnostics()["centres_shift_norm"] == 0.0
    positions, diodes, _ = closed_loop(c, 5.0)
    assert c.diagnostics()["centres_shift_norm"] > 1e-3
    assert np.all(np.abs(c.centres) <= 0.1)
    assert diodes.max() == 12.0 and np.all(diodes[-500:] == 12.0)


@pytest.fixture(scope="module")
def with_level_offset():
    """Both controllers with the 0.01 rad levelling offset (models.md C.7), at 100 Hz."""
    out = {}
    for cid in ("ballbeam_fuzzy", "ballbeam_dafc"):
        out[cid] = closed_loop(CONTROLLERS.get(cid)(period=0.01), 20.0, level_offset=0.01)
    return out


def steady_error(positions, r_d, t_end_s, T=0.01, window_s=2.0):
    """Mean |r_d − x| over the last ``window_s`` before ``t_end_s`` (true position)."""
    k = round(t_end_s / T)
    return float(np.mean(np.abs(r_d - positions[k - round(window_s / T):k])))


def test_dafc_reaches_a_smaller_steady_error_than_fc_with_a_level_offset(with_level_offset):
    fc, dafc = with_level_offset["ballbeam_fuzzy"][0], with_level_offset["ballbeam_dafc"][0]
    for r_d, t_end in ((12.0, 10.0), (8.0, 20.0)):
        e_fc, e_dafc = steady_error(fc, r_d, t_end), steady_error(dafc, r_d, t_end)
        assert e_fc > 1.0  # C.7: FC keeps ≈1.4 units
        assert e_dafc < 0.6 * e_fc  # C.7: DAFC ≈0.6 units
    iae_fc = np.sum(np.abs(np.where(np.arange(fc.size) < 1000, 12.0, 8.0) - fc)) * 0.01
    iae_dafc = np.sum(np.abs(np.where(np.arange(dafc.size) < 1000, 12.0, 8.0) - dafc)) * 0.01
    assert iae_dafc < 0.8 * iae_fc


@pytest.mark.parametrize("cid", ["ballbeam_fuzzy", "ballbeam_dafc"])
def test_nan_gives_the_safe_output_and_recovers(cid):
    c = CONTROLLERS.get(cid)(period=0.01)
    assert c.update(0, 0.0, {"ball_diode": 5.0}, Reference(12.0)) > 0.05
    assert c.update(1, 0.01, {"ball_diode": math.nan}, Reference(12.0)) == 0.0
    assert c.invalid_measurement == 1 and c.mode == "safe"
    assert c.diagnostics()["invalid_measurement"] == 1.0
    u = c.update(2, 0.02, {"ball_diode": 5.0}, Reference(12.0))
    assert u > 0.05 and math.isfinite(u) and c.mode == "run" and c.invalid_measurement == 0


def test_bad_parameters_are_named():
    with pytest.raises(ConfigError, match="derivative_window"):
        BallBeamFuzzyParams(derivative_window=0.0)
    with pytest.raises(ConfigError, match="eta_c"):
        BallBeamDAFCParams(eta_c=-1.0)
    with pytest.raises(ConfigError, match="rule_base.n_pts"):
        CONTROLLERS.get("ballbeam_fuzzy").from_config({"rule_base": {"n_pts": 3}}, 0.01)
    c = CONTROLLERS.get("ballbeam_dafc").from_config({"eta_c": 3e-3, "k0": 2}, 0.01)
    assert c.params.eta_c == 3e-3 and c.params.k0 == 2.0


def test_dafc_one_tick_is_the_euler_step_of_c_dot():
    c = CONTROLLERS.get("ballbeam_dafc")(period=0.01)
    c0 = c.centres.copy()
    xi = np.array(c.system.basis((2.0, 0.0)))  # first tick: ẏ = 0, so e = 2, ė = 0
    u = c.update(0, 0.0, {"ball_diode": 10.0}, Reference(12.0))
    assert u == pytest.approx(float(xi @ c0), rel=1e-12)
    assert c.centres == pytest.approx(c0 + 0.01 * 1e-3 * xi * (0.0 + 1.5 * 2.0), rel=1e-12)


def test_fuzzy_diagnostics_name_the_fired_rules_as_activation_does():
    c = CONTROLLERS.get("ballbeam_fuzzy")(period=0.01)
    for k, diode in enumerate([None, 5.0, 7.0, 11.0, 13.0]):
        if diode is not None:
            c.update(k, k * 0.01, {"ball_diode": diode}, Reference(12.0, 1.3))
        d = c.diagnostics()
        fired = c.system.activation((d["error_units"], d["error_rate_units_s"]))
        assert d["strongest_rule"] == float(fired[0].rule)
        assert d["rules_fired"] == float(len(fired))


INPUTS_EDE = [(0.0, 0.0), (2.3, -1.7), (-5.0, 3.2), (6.0, 2.0), (-9.0, 0.5), (0.5, 12.0)]


@pytest.mark.parametrize("e, de", INPUTS_EDE)
def test_the_centre_of_gravity_is_the_centre_average_of_the_min_premise_strengths(e, de):
    from afc_hil.controllers.ballbeam import BallBeamRuleBase

    rb = BallBeamRuleBase()
    m = rb.mamdani()
    w = np.array(m.strengths((e, de)))
    centres = np.array([rb.output_centres_rad[k] for _, _, k in rb.table()])
    assert m.infer((e, de)) == pytest.approx(float(w @ centres / w.sum()), abs=1e-12)
    old = BallBeamRuleBase(defuzzification="centroid_of_max").mamdani()  # the max aggregation, still selectable
    assert old.defuzzification == "centroid_of_max" and math.isfinite(old.infer((e, de)))


def test_dafc_starts_from_exactly_the_fuzzy_controller():
    """[P97]: "the fuzzy system described above without any modifications": at every input the
    DAFC's first output is the fuzzy controller's (before its centres have moved)."""
    for e in (0.0, 2.3, -5.0, 6.0, -9.0, 15.0):  # the first tick's e (its rate is 0)
        fc = CONTROLLERS.get("ballbeam_fuzzy")(period=0.01)
        dafc = CONTROLLERS.get("ballbeam_dafc")(period=0.01)
        ref = Reference(value=12.0 + e)
        y = 12.0
        out_fc = fc.update(0, 0.0, {"ball_diode": y}, ref)
        out_dafc = dafc.update(0, 0.0, {"ball_diode": y}, ref)
        assert isinstance(out_fc, float) and out_dafc == pytest.approx(out_fc, abs=1e-12)

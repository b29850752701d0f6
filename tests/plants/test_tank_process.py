"""TankProcess, eqs. (24)-(25) of [P97] (models.md B.2): the Python emulator against
analytic solutions and an independent flow balance, the walls of the tank, the dead zones,
and refused values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant_emulators.plant import PlantError, make_plant

DEFAULTS = dict(delta1=2.0, k1=0.012, delta2=1.0, q2=0.06, delta3=3.0, k3=0.006, leak=0.001)
DT = 0.25  # the paper's sampling period (s)


def oracle_pump_flow(u_V: np.ndarray, p: dict) -> np.ndarray:
    """f(u) of eq. (25), written independently of the emulator (vectorized)."""
    fill = p["k1"] * (np.minimum(u_V, 10.0) - p["delta1"])
    return np.where(u_V > p["delta1"], fill, np.where(u_V < -p["delta2"], -p["q2"], 0.0))


def oracle_disturbance(volume_gal: np.ndarray, p: dict) -> np.ndarray:
    """d(V) of eq. (24) with u3 = 5 + 0.4 V."""
    return p["k3"] * np.maximum(5.0 + 0.4 * volume_gal - p["delta3"], 0.0)


def chirp_voltage(t_s: np.ndarray) -> np.ndarray:
    """A chirp sweeping the whole -8.5..10 V range from 0.005 Hz to 0.1 Hz over 200 s."""
    phase = 2 * np.pi * (0.005 * t_s + (0.1 - 0.005) * t_s**2 / (2 * 200.0))
    return 0.75 + 9.25 * np.sin(phase)


def run(plant, u_of_k, n_steps: int, dt: float = DT) -> np.ndarray:
    """Volumes at k = 0..n_steps, holding u_of_k(k) over step k."""
    volumes = [plant.outputs()[0]]
    for k in range(n_steps):
        plant.step(float(u_of_k(k)), dt)
        volumes.append(plant.outputs()[0])
    return np.array(volumes)


@pytest.fixture
def tank():
    return make_plant("TankProcess")


def test_degraded_pump_matches_the_analytic_solution(tank):
    # With P3 running and u = 6 V held: dV/dt = c - k V, c = k1 (6 - d1) - k3 (5 - d3) - w,
    # k = 0.4 k3, so V(t) = c/k + (V0 - c/k) exp(-k t).
    tank.reset({"pump_degraded": 1}, {"volume": 2.0})
    p = DEFAULTS
    c = p["k1"] * (6.0 - p["delta1"]) - p["k3"] * (5.0 - p["delta3"]) - p["leak"]
    k = 0.4 * p["k3"]
    volumes = run(tank, lambda k_: 6.0, 400)
    t_s = DT * np.arange(401)
    expected = c / k + (2.0 - c / k) * np.exp(-k * t_s)
    np.testing.assert_allclose(volumes, expected, rtol=0, atol=1e-10)


def test_volume_change_equals_the_integrated_net_flow(tank):
    tank.reset({"pump_degraded": 1}, {"volume": 5.0})
    n = 800  # 200 s
    u_V = chirp_voltage(DT * np.arange(n))
    volumes = run(tank, lambda k: u_V[k], n)
    assert 0.2 < volumes.min() and volumes.max() < 9.8  # the walls play no part here
    assert np.ptp(volumes) > 1.0  # the run did move the level
    # Over step k, u is held, so f(u_k) and w are constant; d(V) by the trapezoid rule.
    d = oracle_disturbance(volumes, DEFAULTS)
    inflow = (oracle_pump_flow(u_V, DEFAULTS) - DEFAULTS["leak"]) * DT
    outflow = 0.5 * (d[:-1] + d[1:]) * DT
    np.testing.assert_allclose(np.diff(volumes), inflow - outflow, rtol=0, atol=1e-8)
    assert volumes[-1] - volumes[0] == pytest.approx(np.sum(inflow - outflow), abs=1e-6)


def test_nominal_plant_has_no_disturbance_outflow(tank):
    tank.reset({"pump_degraded": 0}, {"volume": 4.0})
    volumes = run(tank, lambda k: 5.0, 200)  # 50 s at u = 5 V
    assert volumes[-1] == pytest.approx(4.0 + 50.0 * (DEFAULTS["k1"] * 3.0 - DEFAULTS["leak"]), abs=1e-10)


def test_empty_tank_with_the_ac_pump_on_stays_empty(tank):
    tank.reset({"pump_degraded": 1}, {"volume": 0.0})
    volumes = run(tank, lambda k: -8.5, 80)
    assert np.all(volumes == 0.0)


def test_draining_stops_at_empty(tank):
    tank.reset({"pump_degraded": 0}, {"volume": 0.5})
    volumes = run(tank, lambda k: -8.5, 80)  # 20 s; empty after 0.5 / 0.061 = 8.2 s
    t_empty = 0.5 / (DEFAULTS["q2"] + DEFAULTS["leak"])
    k_empty = math.ceil(t_empty / DT)
    expected = np.maximum(0.5 - (DEFAULTS["q2"] + DEFAULTS["leak"]) * DT * np.arange(81), 0.0)
    np.testing.assert_allclose(volumes, expected, atol=1e-10)
    assert np.all(volumes[k_empty:] == 0.0) and volumes[k_empty - 1] > 0.0


def test_full_tank_with_the_dc_pump_on_overflows(tank):
    tank.reset({"pump_degraded": 0}, {"volume": 10.0})
    volumes = run(tank, lambda k: 10.0, 80)
    assert np.all(volumes == 10.0)
    tank.reset({"pump_degraded": 0}, {"volume": 9.9})
    volumes = run(tank, lambda k: 10.0, 80)
    assert volumes.max() == 10.0 and volumes[-1] == 10.0


@pytest.mark.parametrize("u_V", [0.0, 0.5, 2.0, -0.3, -1.0])
def test_dead_zones_give_zero_flow(tank, u_V):
    tank.reset({"leak": 0.0, "pump_degraded": 0}, {"volume": 5.0})
    assert np.all(run(tank, lambda k: u_V, 40) == 5.0)


def test_flow_just_outside_the_dead_zones_and_saturation(tank):
    tank.reset({"leak": 0.0}, {"volume": 5.0})
    run(tank, lambda k: 2.5, 40)  # 10 s at 0.5 V past delta1
    assert tank.outputs()[0] == pytest.approx(5.0 + 10.0 * DEFAULTS["k1"] * 0.5, abs=1e-10)
    tank.reset({"leak": 0.0}, {"volume": 5.0})
    run(tank, lambda k: -1.01, 40)  # P2 on
    assert tank.outputs()[0] == pytest.approx(5.0 - 10.0 * DEFAULTS["q2"], abs=1e-10)
    finals = []
    for u_V in (10.0, 14.0):  # P1 saturates at 10 V
        tank.reset({"leak": 0.0}, {"volume": 5.0})
        run(tank, lambda k: u_V, 40)
        finals.append(tank.outputs()[0])
    assert finals[0] == finals[1] == pytest.approx(5.0 + 10.0 * DEFAULTS["k1"] * 8.0, abs=1e-10)


def test_degraded_pump_switches_on_during_a_run(tank):
    tank.reset({"pump_degraded": 0, "leak": 0.0}, {"volume": 5.0})
    run(tank, lambda k: 0.0, 4)
    assert tank.outputs()[0] == 5.0
    tank.set_parameters({"pump_degraded": 1})
    tank.step(0.0, DT)
    d0 = DEFAULTS["k3"] * (5.0 + 0.4 * 5.0 - DEFAULTS["delta3"])
    assert tank.outputs()[0] == pytest.approx(5.0 - d0 * DT, rel=1e-4)


@pytest.mark.parametrize(
    "params",
    [{"k1": -0.01}, {"q2": -1.0}, {"leak": -0.001}, {"pump_degraded": 2}, {"volume_0": 10.5},
     {"delta1": 10.0}, {"substep": 0.0}, {"k3": float("nan")}],
)
def test_bad_parameters_are_refused(tank, params):
    name = next(iter(params))
    with pytest.raises(PlantError, match=name):
        tank.reset(params)


def test_bad_input_and_untunable_changes_are_refused(tank):
    with pytest.raises(PlantError, match="voltage"):
        tank.step(float("nan"), DT)
    with pytest.raises(PlantError, match="k1"):
        tank.set_parameters({"k1": 0.02})


# --- the FMUs (FMI 2 and 3) against the Python emulator ----------------------------------

def run_with_event(plant, u_V: np.ndarray, params: dict, x0: dict, event: dict, k_event: int) -> np.ndarray:
    """Volumes at k = 0..len(u_V); the tunable ``event`` is set before step ``k_event``."""
    plant.reset(params, x0)
    volumes = [plant.outputs()[0]]
    for k, u in enumerate(u_V):
        if k == k_event:
            plant.set_parameters(event)
        plant.step(float(u), DT)
        volumes.append(plant.outputs()[0])
    return np.array(volumes)


# params, x0, tunable event, its step, the wall the run must reach (None: neither)
FMU_CASES = {
    "nominal": ({}, {"volume": 5.0}, {}, -1, None),
    "degraded pump, near empty": ({"pump_degraded": 1}, {"volume": 0.2}, {}, -1, 0.0),
    "P3 switched on at 100 s, near full": ({}, {"volume": 9.5}, {"pump_degraded": 1, "u3_gain": 0.5}, 400, 10.0),
}


@pytest.mark.parametrize("case", FMU_CASES)
def test_fmus_match_the_emulator_over_400_s(fmu_file, case):
    params, x0, event, k_event, wall = FMU_CASES[case]
    u_V = chirp_voltage(DT * np.arange(1600))
    expected = run_with_event(make_plant("TankProcess"), u_V, params, x0, event, k_event)
    assert wall is None or np.count_nonzero(expected == wall) > 10  # the wall is exercised
    for version in (2, 3):
        fmu = make_plant("TankProcess", backend=f"fmu{version}", path=fmu_file("TankProcess", version))
        try:
            actual = run_with_event(fmu, u_V, params, x0, event, k_event)
        finally:
            fmu.close()
        np.testing.assert_allclose(actual, expected, rtol=1e-9, atol=1e-9, err_msg=f"FMI {version}, {case}")


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("params, name", [({"k1": -0.01}, "k1"), ({"delta1": 10.0}, "delta1"),
                                          ({"pump_degraded": 2}, "pump_degraded")])
def test_fmus_refuse_bad_parameters(fmu_file, version, params, name):
    fmu = make_plant("TankProcess", backend=f"fmu{version}", path=fmu_file("TankProcess", version))
    try:
        with pytest.raises(PlantError, match=name):
            fmu.reset(params)
        fmu.reset()
        with pytest.raises(PlantError, match="voltage"):
            fmu.step(float("nan"), DT)
    finally:
        fmu.close()


@pytest.mark.parametrize("version", [2, 3])
def test_fmus_pass_fmpy_validation(fmu_file, version):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu_file("TankProcess", version))) == []

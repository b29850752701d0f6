"""The RotaryPendulum FMUs (FMI 2 and 3) against the Python emulator, bit for bit up to the
contract's 1e-9 + 1e-9 |value| over 10 s of a chirp; validation; bad values as fmiError."""

from __future__ import annotations

import math

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from plant_emulators.plant import PlantError, make_plant

CASES = {
    "model3": {"model": 1},
    "rig": {"model": 2},
    "rig_bolts": {"model": 2, "disturbance": 1},
    "rig_bolts_negative_seed": {"model": 2, "disturbance": 1, "seed": -123456},
    "rig_water": {"model": 2, "disturbance": 2},
    "rig_water_stop_coulomb": {"model": 2, "disturbance": 2, "slosh_stop": 0.005, "coulomb_friction": 0.01},
}


def chirp(t: float) -> float:
    """1.5 V sweeping 0.1 -> 3.1 Hz over 10 s: swings the pendulum over the top on the rig."""
    return 1.5 * math.sin(2.0 * math.pi * (0.1 + 0.15 * t) * t)


def trajectory(plant, params, seconds=10.0, dt=0.01, events=None):
    plant.reset(params)
    rows = []
    for i in range(round(seconds / dt)):
        if events and i in events:
            plant.set_parameters(events[i])
        plant.step(chirp(i * dt), dt)
        rows.append(plant.outputs())
    return rows


def assert_same(fmu_rows, py_rows):
    worst = max(abs(a - b) / (1e-9 + 1e-9 * abs(b)) for ra, rb in zip(fmu_rows, py_rows) for a, b in zip(ra, rb))
    assert len(fmu_rows) == len(py_rows) and worst <= 1.0, f"worst error / tolerance = {worst}"


@pytest.fixture(scope="module")
def python_rows():
    plant = make_plant("RotaryPendulum", backend="python")
    return {name: trajectory(plant, params) for name, params in CASES.items()}


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_validates(fmu_file, version):
    assert validate_fmu(str(fmu_file("RotaryPendulum", version))) == []


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("case", sorted(CASES))
def test_fmu_and_python_agree_under_a_chirp(fmu_file, python_rows, version, case):
    plant = make_plant("RotaryPendulum", backend=f"fmu{version}", path=fmu_file("RotaryPendulum", version))
    try:
        rows = trajectory(plant, CASES[case])
    finally:
        plant.close()
    assert_same(rows, python_rows[case])
    if case.startswith("rig"):  # the run really left the hanging rest state
        assert max(abs(r[0] - math.pi) for r in rows) > 0.5


@pytest.mark.parametrize("version", [2, 3])
def test_tuning_disturbances_and_seed_mid_run_agree(fmu_file, version):
    """Scenario events: water switched on, bolts with a new seed, then off; same numbers."""
    params = {"model": 2}
    events = {100: {"disturbance": 2}, 300: {"disturbance": 1, "seed": 42}, 500: {"seed": 43, "tip_mass": 0.2},
              700: {"disturbance": 0}}
    py = trajectory(make_plant("RotaryPendulum", backend="python"), params, events=events)
    plant = make_plant("RotaryPendulum", backend=f"fmu{version}", path=fmu_file("RotaryPendulum", version))
    try:
        assert_same(trajectory(plant, params, events=events), py)
    finally:
        plant.close()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize(
    "params, words",
    [
        ({"m_p": -0.1}, "m_p"),
        ({"l_p": 0.0}, "l_p"),
        ({"Jp0": 1e-3}, "parallel-axis"),
        ({"model": 1, "disturbance": 2}, "rig only"),
        ({"tip_moving_fraction": 2.0}, "tip_moving_fraction"),
    ],
)
def test_fmu_refuses_bad_values(fmu_file, version, params, words):
    plant = make_plant("RotaryPendulum", backend=f"fmu{version}", path=fmu_file("RotaryPendulum", version))
    try:
        with pytest.raises(PlantError, match=words):
            plant.reset(params)
    finally:
        plant.close()


def test_fmi2_status_of_a_refused_value_is_error(fmu_file):
    """Through fmpy's own FMU2Slave: a disturbance on model (3) fails exitInitializationMode
    with fmi2Error (3)."""
    path = str(fmu_file("RotaryPendulum", 2))
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="RotaryPendulum")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setInteger([vr["model"], vr["disturbance"]], [1, 1])
    with pytest.raises(FMICallException) as info:
        slave.exitInitializationMode()
    assert info.value.status == 3
    slave.freeInstance()

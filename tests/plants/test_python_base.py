"""The back ends' parameter checks (plant_emulators/plant.py integer_value): an Integer
parameter takes whole numbers only, and says which parameter and value it refused."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from plant_emulators.plant import integer_value
from plant_emulators.plant import PlantError, make_plant


@pytest.mark.parametrize("value", [1, 1.0, np.int32(1), np.float64(1.0)])
def test_a_whole_number_of_any_type_sets_an_integer_parameter(value):
    tank = make_plant("TankProcess", backend="python")
    tank.reset({"pump_degraded": value})
    assert tank.p["pump_degraded"] == 1 and type(tank.p["pump_degraded"]) is int
    nominal = make_plant("TankProcess", backend="python")
    nominal.reset({"pump_degraded": 0})
    for plant in (tank, nominal):
        plant.step(2.0, 5.0)
    # the degraded pump drains the tank (models.md B.2): the value really switched it on
    assert tank.outputs()[0] < nominal.outputs()[0]


@pytest.mark.parametrize("value", [1.5, 0.999, float("nan"), float("inf"), True, np.bool_(False), "1", None])
def test_a_value_that_is_not_a_whole_number_is_refused_naming_parameter_and_value(value):
    tank = make_plant("TankProcess", backend="python")
    with pytest.raises(PlantError, match=r"TankProcess: Integer parameter pump_degraded .*" + _quoted(value)):
        tank.reset({"pump_degraded": value})
    with pytest.raises(PlantError, match=r"pump_degraded"):
        tank.set_parameters({"pump_degraded": value})
    assert tank.p["pump_degraded"] == 0  # a refused value leaves the plant as it was


def test_a_fraction_for_the_pendulum_model_switch_is_refused():
    pendulum = make_plant("RotaryPendulum", backend="python")
    with pytest.raises(PlantError, match=r"RotaryPendulum: Integer parameter model .*1\.5"):
        pendulum.reset({"model": 1.5})


def test_a_whole_number_outside_the_bounds_is_still_refused_by_the_bounds():
    with pytest.raises(PlantError, match=r"pump_degraded = 2 is outside \[0"):
        make_plant("TankProcess", backend="python").reset({"pump_degraded": 2.0})
    assert integer_value("P", "n", -3.0) == -3


def _quoted(value: object) -> str:
    return re.escape(repr(value))


@pytest.mark.parametrize("version", [2, 3])
def test_the_fmu_back_end_refuses_a_fraction_for_an_integer_parameter_too(fmu_file, version):
    plant = make_plant("TankProcess", backend=f"fmu{version}", path=fmu_file("TankProcess", version))
    try:
        with pytest.raises(PlantError, match=r"pump_degraded must be a whole number, got 1\.5"):
            plant.reset({"pump_degraded": 1.5})
        plant.reset({"pump_degraded": 1.0})
        plant.set_parameters({"pump_degraded": 0})
        with pytest.raises(PlantError, match="pump_degraded"):
            plant.set_parameters({"pump_degraded": True})
    finally:
        plant.close()


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
@pytest.mark.parametrize("name", ["CartPole", "TankProcess", "BallBeam", "RotaryPendulum"])
def test_the_python_back_end_refuses_a_non_finite_real_parameter_as_the_fmus_do(name, value):
    """Every Real parameter, bounded or not, at reset and (tunable ones) between steps."""
    plant = make_plant(name, backend="python")
    reals = [v for v in plant.spec.of("parameter") if v.type == "Real"]
    assert reals
    for v in reals:
        with pytest.raises(PlantError, match=rf"{name}: parameter {v.name} = {re.escape(repr(value))} is not a finite number"):
            plant.reset({v.name: value})
    plant.reset()
    for v in reals:
        if v.variability == "tunable":
            before = plant.p[v.name]
            with pytest.raises(PlantError, match=rf"parameter {v.name} = {re.escape(repr(value))} is not a finite"):
                plant.set_parameters({v.name: value})
            assert plant.p[v.name] == before
    plant.step(0.0, 0.01)
    assert all(math.isfinite(y) for y in plant.outputs())


@pytest.mark.parametrize("version", [2, 3])
def test_an_unknown_parameter_name_is_refused_alike_by_both_back_ends(fmu_file, version):
    """One check (plant.check_parameter_names), before any value is looked at."""
    messages = []
    for plant in (make_plant("CartPole", backend="python"),
                  make_plant("CartPole", backend=f"fmu{version}", path=fmu_file("CartPole", version))):
        try:
            for call in (lambda: plant.reset({"m": math.nan, "mass": 2.0}), lambda: plant.set_parameters({"mass": 2.0})):
                with pytest.raises(PlantError, match=r"^CartPole has no parameter 'mass' \(known: .*m_c") as info:
                    call()
                messages.append(str(info.value))
        finally:
            plant.close()
    assert len(set(messages)) == 1

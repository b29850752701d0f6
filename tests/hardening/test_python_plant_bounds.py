"""The Python back end's own checks, the twins of the FMUs': a state beyond the bound ends the
step with PlantError naming it (the ideal plant's input is not clipped), a step of more than
1e9 substeps is refused, an Integer parameter beyond Int32 is refused."""

from __future__ import annotations

import pytest

from plant_emulators.models.base import STATE_BOUND
from plant_emulators.plant import PlantError, make_plant


def test_a_command_of_1e300_volts_ends_the_step_naming_the_state_and_time():
    plant = make_plant("RotaryPendulum", backend="python")
    plant.reset()
    with pytest.raises(PlantError, match=r"RotaryPendulum: state x\[\d\] = .* is beyond the bound of 1e\+09 at t = 0.001 s"):
        plant.step(1e300, 0.001)


@pytest.mark.parametrize("plant_name", ["BallBeam", "CartPole"])
def test_a_diverging_python_plant_is_a_plant_error_not_a_math_error(plant_name):
    plant = make_plant(plant_name, backend="python")
    plant.reset()
    with pytest.raises(PlantError, match=f"{plant_name}: (state x|the integration failed)"):
        for _ in range(3):
            plant.step(1e300, 0.01)


def test_a_command_within_reason_is_not_touched():
    plant = make_plant("RotaryPendulum", backend="python")
    plant.reset()
    plant.step(5.0, 0.001)
    assert all(abs(v) < STATE_BOUND for v in plant.outputs())
    assert plant.time == pytest.approx(0.001)


def test_a_step_of_more_than_1e9_substeps_is_refused_before_it_starts():
    plant = make_plant("RotaryPendulum", backend="python")
    plant.reset({"substep": 1e-12})
    with pytest.raises(PlantError, match="more than 1e9 substeps"):
        plant.step(0.0, 0.01)
    assert plant.time == 0.0


@pytest.mark.parametrize("seed", [2**31, -(2**31) - 1])
def test_an_integer_parameter_beyond_int32_is_refused(seed):
    plant = make_plant("RotaryPendulum", backend="python")
    with pytest.raises(PlantError, match="seed .* outside the Int32 range"):
        plant.reset({"seed": seed})


@pytest.mark.parametrize("backend", ["fmu2", "fmu3"])
@pytest.mark.parametrize("seed", [2**31, -(2**31) - 1, 2**32 + 5])
def test_an_integer_parameter_beyond_int32_is_refused_by_the_fmus_too_not_wrapped(backend, seed):
    plant = make_plant("RotaryPendulum", backend=backend)
    try:
        with pytest.raises(PlantError, match=rf"RotaryPendulum: Integer parameter seed = {seed} is outside the Int32 range"):
            plant.reset({"seed": seed})
        plant.reset({"seed": 2**31 - 1})  # the edge is taken
    finally:
        plant.close()

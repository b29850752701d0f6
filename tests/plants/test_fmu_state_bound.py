"""The C framework bounds the state as the Python back end does: a state beyond ±1e9 (or NaN)
ends the step with one line naming the state and the time, on every back end. BallBeam under a
1e300 V command used to finish on the FMUs (their states stayed finite) while its Python twin
refused it."""

from __future__ import annotations

import pytest

from plant_emulators.plant import PlantError, make_plant


@pytest.mark.parametrize("backend", ["python", "fmu2", "fmu3"])
@pytest.mark.parametrize("name", ["BallBeam", "RotaryPendulum"])
def test_a_diverged_state_is_one_line_naming_it_on_every_back_end(backend, name):
    plant = make_plant(name, backend=backend)
    try:
        plant.reset()
        with pytest.raises(PlantError) as info:
            for _ in range(50):
                plant.step(1e300, 0.01)
        message = str(info.value)
        assert "\n" not in message
        assert message.startswith(name) and "state x[" in message and "beyond the bound of 1e+09 at t = " in message, message
    finally:
        plant.close()


@pytest.mark.parametrize("backend", ["fmu2", "fmu3"])
def test_a_valid_run_is_not_touched_by_the_bound(backend):
    plant = make_plant("BallBeam", backend=backend)
    try:
        plant.reset()
        for _ in range(100):
            plant.step(1.0, 0.01)
        assert plant.time == pytest.approx(1.0) and all(abs(v) < 1e9 for v in plant.outputs())
    finally:
        plant.close()

"""The tick's error boundary: a plant refusing a value is a one-line RunError naming the tick,
the time and the side; a bug (in a controller or on the rig) propagates as itself, with the
tick, the time and the side in its notes; every observer's finish() is called either way."""

from __future__ import annotations

import pytest

from afc_hil.loop.master import RunError, run_loop
from afc_hil.loop.scenario import Scenario, ScenarioEvent
from plant_emulators.plant import PlantError

from tick_wiring import Rows, pendulum_implementation


def _failing_controller(loop, at_tick: int, error: Exception):
    update = loop.controller.update

    def update_or_fail(k, t, sensors, reference):
        if k == at_tick:
            raise error
        return update(k, t, sensors, reference)

    loop.controller.update = update_or_fail
    return loop


@pytest.mark.parametrize("error", [TypeError("unsupported operand"), AttributeError("no attribute 'gain'"),
                                   ZeroDivisionError("float division by zero"), ValueError("math domain error")])
def test_a_bug_in_the_controller_propagates_as_itself_with_the_tick_and_side_in_its_notes(error):
    loop = _failing_controller(pendulum_implementation(1.0), 37, error)
    rows = Rows()
    with pytest.raises(type(error)) as raised:
        run_loop(loop, [rows], {})
    assert raised.value is error and not isinstance(raised.value, RunError)
    assert raised.value.__notes__ == ["afc-hil: raised at tick 37 (t = 0.37 s) on the controller side"]
    assert rows.finished == 1 and len(rows.ticks) == 37


def test_a_bug_on_the_rig_side_names_the_rig():
    loop = pendulum_implementation(1.0)
    step = loop.plant.step

    calls: list[float] = []

    def broken_step(u, dt):
        calls.append(u)
        if len(calls) == 5:  # the step of tick 4
            raise AttributeError("'NoneType' object has no attribute 'x'")
        step(u, dt)

    loop.plant.step = broken_step
    rows = Rows()
    with pytest.raises(AttributeError) as raised:
        run_loop(loop, [rows], {})
    assert raised.value.__notes__ == ["afc-hil: raised at tick 4 (t = 0.04 s) on the rig side"]
    assert rows.finished == 1 and len(rows.ticks) == 5  # tick 4 was recorded before the step


def test_a_plant_refusing_a_value_is_a_one_line_run_error_at_its_tick():
    loop = pendulum_implementation(1.0)
    loop.scenario = Scenario([ScenarioEvent(0.12, {"slosh_freq": 0.0}, "bad")], loop.period_s)
    rows = Rows()
    with pytest.raises(RunError) as raised:
        run_loop(loop, [rows], {})
    message = str(raised.value)
    assert message.startswith("run stopped at tick 12 (t = 0.12 s) on the rig side: PlantError: ")
    assert "\n" not in message
    assert isinstance(raised.value.__cause__, PlantError)
    assert rows.finished == 1 and len(rows.ticks) == 12


def test_a_plant_refusing_its_start_values_is_a_run_error_before_tick_0():
    loop = pendulum_implementation(1.0)
    loop.plant_params = {**loop.plant_params, "m_p": -1.0}
    with pytest.raises(RunError, match=r"^run could not start \(the reset before tick 0 on the rig side\): PlantError"):
        run_loop(loop, [Rows()], {})


def test_a_bug_in_an_observer_names_the_observer_and_all_finish():
    class Broken(Rows):
        def record_rows(self, t, rows):
            if len(self.ticks) == 3:
                raise KeyError("/sensors")
            super().record_rows(t, rows)

    first, broken = Rows(), Broken()
    with pytest.raises(KeyError) as raised:
        run_loop(pendulum_implementation(1.0), [first, broken], {})
    assert raised.value.__notes__ == ["afc-hil: raised at tick 3 (t = 0.03 s) on the observer side"]
    assert (first.finished, broken.finished) == (1, 1)

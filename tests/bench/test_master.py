"""The co-simulation master on a tiny plant whose closed loop has an exact discrete solution.

The plant is a first-order lag dy/dt = (g·u − y)/τ held by a zero-order hold, so with a
proportional controller the sampled closed loop is the recursion
y[k+1] = a·y[k] + (1 − a)·g·u[k], a = exp(−dt/τ), computed here independently of the bench.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pytest

from afc_hil.loop.master import Loop, RunError, SensorPath, run_loop
from afc_hil.loop.references import Constant
from afc_hil.loop.scenario import Scenario, ScenarioEvent
from afc_hil.sessions.data import Recorder
from afc_hil.controllers.base import Controller
from plant_emulators.instruments import Chain, build_instrument
from plant_emulators.models.base import PythonPlant
from plant_emulators.plant import PlantError
from plant_emulators.variables import PlantSpec, Variable


def _spec() -> PlantSpec:
    rows = [
        ("u", "input", "continuous", 0.0), ("y", "output", "continuous", 0.0),
        ("gain_now", "output", "continuous", 0.0), ("tau", "parameter", "fixed", 0.5),
        ("gain", "parameter", "tunable", 2.0), ("substep", "parameter", "fixed", 0.001),
        ("y_0", "parameter", "fixed", 0.0),
    ]
    variables = tuple(Variable(name=n, causality=c, type="Real", start=s, value_reference=i + 1, variability=v)
                      for i, (n, c, v, s) in enumerate(rows))
    return PlantSpec("Lag", "first-order lag", variables, Path("<test>"))


class Lag(PythonPlant):
    """dy/dt = (gain·u − y)/tau."""

    spec = _spec()

    def initialize(self) -> None:
        self.x = [float(self.p["y_0"])]

    def derivatives(self, t, x):
        return [(self.p["gain"] * self.u - x[0]) / self.p["tau"]]

    def output_values(self):
        return (self.x[0], self.p["gain"])


@dataclass(frozen=True)
class PParams:
    kp: float = 1.5
    fail_at_tick: int = -1


class Proportional(Controller):
    plant = "Lag"
    Params = PParams

    def reset(self) -> None:
        self.last_e = 0.0

    def compute(self, k, t, sensors, reference):
        if k == self.params.fail_at_tick:
            raise ZeroDivisionError("the law divided by zero")
        self.last_e = reference.value - sensors["y"]
        return self.params.kp * self.last_e

    def diagnostics(self):
        return {"error": self.last_e}


class Watcher(Recorder):
    finished = 0

    def finish(self) -> None:
        self.finished += 1


def _loop(*, sensor=(), actuator=(), events=(), kp=1.5, fail_at=-1, n=50, seed=7, dt=0.01) -> Loop:
    chain = Chain([build_instrument(c) for c in sensor])
    return Loop(
        plant=Lag(), controller=Proportional(PParams(kp, fail_at), dt),
        sensors=[SensorPath("y", 0, chain)], actuator=Chain([build_instrument(c) for c in actuator]),
        reference=Constant(1.0), reference_output_index=0, period_s=dt, n_ticks=n, seed=seed,
        scenario=Scenario(list(events), dt),
    )


def _run(loop: Loop) -> Watcher:
    rec = Watcher()
    run_loop(loop, [rec], {"plant": "Lag"})
    return rec


def test_closed_loop_matches_the_exact_discrete_recursion():
    data = _run(_loop()).data()
    a = math.exp(-0.01 / 0.5)
    y, expected = 0.0, []
    for _ in range(50):
        expected.append(y)
        y = a * y + (1 - a) * 2.0 * 1.5 * (1.0 - y)
    assert data.channel("/plant/state")["y"] == pytest.approx(expected, rel=1e-10, abs=1e-12)
    ref = data.channel("/reference")
    assert list(ref["error"]) == pytest.approx(list(1.0 - ref["y"]))


def test_time_is_the_tick_index_times_the_period():
    data = _run(_loop(n=300, dt=0.001)).data()
    assert list(data.channel("/control")["t"]) == [k * 0.001 for k in range(300)]


def test_same_seed_same_payloads_other_seed_other_noise():
    noisy = [{"kind": "gaussian_noise", "sigma": 0.05}]
    a = _run(_loop(sensor=noisy, seed=3)).data().channel("/sensors")["y"]
    b = _run(_loop(sensor=noisy, seed=3)).data().channel("/sensors")["y"]
    c = _run(_loop(sensor=noisy, seed=4)).data().channel("/sensors")["y"]
    assert list(a) == list(b)
    assert list(a) != list(c)


def test_rerunning_one_loop_gives_the_same_numbers():
    loop = _loop(sensor=[{"kind": "gaussian_noise", "sigma": 0.05}])
    first = _run(loop).data().channel("/plant/state")["y"]
    assert list(_run(loop).data().channel("/plant/state")["y"]) == list(first)


def test_event_switches_the_parameter_exactly_at_round_t_over_dt():
    data = _run(_loop(events=[ScenarioEvent(0.0537, {"gain": 5.0}, "more gain")])).data()
    gain = list(data.channel("/plant/state")["gain_now"])
    assert gain.index(5.0) == round(0.0537 / 0.01) == 5
    assert set(gain[:5]) == {2.0} and set(gain[5:]) == {5.0}


def test_two_sample_actuator_delay_in_the_loop():
    data = _run(_loop(actuator=[{"kind": "delay", "samples": 2}])).data().channel("/control")
    assert list(data["u_applied"][2:]) == list(data["u"][:-2])
    assert list(data["u_applied"][:2]) == [0.0, 0.0]


def test_a_bug_in_the_controller_propagates_with_its_tick_and_observers_finish():
    rec = Watcher()
    with pytest.raises(ZeroDivisionError, match="divided by zero") as raised:
        run_loop(_loop(fail_at=7), [rec], {})
    assert raised.value.__notes__ == ["afc-hil: raised at tick 7 (t = 0.07 s) on the controller side"]
    assert rec.finished == 1
    assert len(rec.data().channel("/control")["u"]) == 7


def test_plant_error_from_an_event_stops_the_run_at_its_tick():
    rec = Watcher()
    with pytest.raises(RunError, match=r"tick 3 \(t = 0\.03 s\) on the rig side: PlantError.*tau") as raised:
        run_loop(_loop(events=[ScenarioEvent(0.03, {"tau": 1.0})]), [rec], {})
    assert rec.finished == 1
    assert isinstance(raised.value.__cause__, PlantError)  # the plant's own error, chained
    assert "tau" in str(raised.value.__cause__)


def test_diagnostics_and_mode_are_recorded():
    data = _run(_loop()).data()
    assert data.channel("/controller/diagnostics")["error"][0] == pytest.approx(1.0)
    assert set(data.channel("/control")["mode"]) == {"run"}


def test_progress_goes_from_zero_to_one():
    seen = []
    run_loop(_loop(n=250), [Recorder()], {}, progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == 1.0 and seen == sorted(seen)

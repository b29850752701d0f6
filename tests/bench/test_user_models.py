"""A user's own FMU (its own variable names, mapped to bench signals) and a controller from
outside the package run exactly as the bench's own (docs/user_models.md)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from plant_emulators.fmu.locate import fmu_path

from afc_hil.experiment.loading import ExperimentError, load_experiment
from afc_hil.experiment.runner import run_experiment
from plant_emulators.instruments import instrument_rng

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def cartpole_fmu() -> Path:
    return fmu_path("CartPole", 2)


def _user_file(tmp_path: Path, fmu: Path, outputs: str = 'theta = "pole_angle", omega = "pole_rate"') -> Path:
    path = tmp_path / "my_pole.toml"
    path.write_text(f'''
name = "my_pole"
paper_figure = "none: a user's own plant"
duration_s = 3.0
seed = 5

[plant]
name = "MyPole"
fmu = "{fmu}"

[plant.map]
input = {{ push = "force" }}
outputs = {{ {outputs} }}
reference_output = "theta"
reference_units = "rad"
period_s = 0.01

[plant.initial]
theta = 0.3

[controller]
class = "user_controller_example:UserPd"
python_path = "{HERE}"

[controller.params]
kp = 400.0
kd = 150.0
sensor = "theta"

[reference]
kind = "constant"
value = 0.0

[conditions.implementation]
sensors = {{ theta = [ {{ kind = "encoder", counts_per_rev = 4096 }} ] }}
actuator = [ {{ kind = "saturation", lo = -200.0, hi = 200.0 }} ]
''')
    return path


def _bench_file(tmp_path: Path) -> Path:
    path = tmp_path / "bench_pole.toml"
    path.write_text(f'''
name = "bench_pole"
paper_figure = "none"
duration_s = 3.0
seed = 5

[plant]
name = "CartPole"
backend = "fmu2"

[plant.initial]
pole_angle = 0.3

[controller]
class = "user_controller_example:UserPd"
python_path = "{HERE}"

[controller.params]
sensor = "pole_angle"

[reference]
kind = "constant"
value = 0.0

[conditions.implementation]
period_s = 0.01
''')
    return path


def _toml_chain(chain) -> str:
    """An instrument chain (tuple of config mappings) as a TOML array of inline tables."""
    def value(v):
        return json.dumps(v) if isinstance(v, str) else repr(v)
    return "[ " + ", ".join("{ " + ", ".join(f"{k} = {value(v)}" for k, v in c.items()) + " }" for c in chain) + " ]"


def test_user_fmu_and_controller_run_as_the_bench_runs_its_own(tmp_path, cartpole_fmu):
    # same encoder and actuator chain as the bench's cart-pole implementation condition (its
    # chain copied into the user's file); the bench's encoder draws its power-on phase from its
    # own stream (seed 5, its path), the user's is given it
    bench_exp = load_experiment(_bench_file(tmp_path))
    bench_phase = instrument_rng(5, "sensor/pole_angle/encoder#0").random()
    user_file = _user_file(tmp_path, cartpole_fmu)
    user_file.write_text(user_file.read_text().replace(
        "counts_per_rev = 4096 }", f"counts_per_rev = 4096, initial_phase = {bench_phase!r} }}").replace(
        'actuator = [ { kind = "saturation", lo = -200.0, hi = 200.0 } ]',
        f"actuator = {_toml_chain(bench_exp.condition('implementation').actuator)}"))
    user = run_experiment(load_experiment(user_file), "implementation")
    bench = run_experiment(bench_exp, "implementation")
    theta = user.channel("/plant/state")["theta"]
    assert np.array_equal(theta, bench.channel("/plant/state")["pole_angle"])
    assert abs(theta[0]) == pytest.approx(0.3) and np.max(np.abs(theta[-50:])) < 0.02  # the PD balances it
    assert user.metadata["plant"] == "MyPole" and user.metadata["plant_backend"] == "fmu2"
    assert user.metadata["controller"] == "user_controller_example:UserPd"
    assert len(user.metadata["fmu_sha256"]) == 64


def test_user_plant_takes_instruments_from_the_file(tmp_path, cartpole_fmu):
    exp = load_experiment(_user_file(tmp_path, cartpole_fmu))
    data = run_experiment(exp, "implementation", duration=0.5)
    step = 2 * np.pi / 4096
    counts = (data.channel("/sensors")["theta"] - 0.3) / step
    assert np.allclose(counts, np.round(counts), atol=1e-9)
    assert data.metadata["u_max"] == "200.0"
    ideal = run_experiment(exp, "ideal", duration=0.5)  # no instruments given: exact outputs, no limit
    assert np.array_equal(ideal.channel("/sensors")["theta"], ideal.channel("/plant/state")["theta"])
    assert ideal.metadata["u_max"] == "inf"


def test_a_mapped_variable_the_fmu_lacks_is_an_error_before_the_run(tmp_path, cartpole_fmu):
    path = _user_file(tmp_path, cartpole_fmu, outputs='theta = "pole_angel"')
    with pytest.raises(ExperimentError, match=r"my_pole.toml: \[plant.map.outputs\] 'theta' -> 'pole_angel'.*no variable"):
        load_experiment(path)


def test_a_class_that_is_not_a_controller_is_refused(tmp_path, cartpole_fmu):
    path = _user_file(tmp_path, cartpole_fmu)
    path.write_text(path.read_text().replace("user_controller_example:UserPd", "user_controller_example:PdParams"))
    with pytest.raises(ExperimentError, match="is not a subclass of afc_hil.controllers.Controller"):
        load_experiment(path)


def test_an_integer_parameter_of_a_user_fmu_refuses_a_fraction():
    # as the bench's own back ends do (plant_emulators.plant.integer_value): 1.5 is not truncated to 1
    from plant_emulators.fmu.backend import FmuPlant, NameMap
    from plant_emulators.plant import PlantError

    names = NameMap(inputs={"u": "voltage"}, outputs={"alpha": "pend_angle"}, parameters={"rng_seed": "seed"})
    plant = FmuPlant("MyPendulum", path=fmu_path("RotaryPendulum", 2), names=names)
    try:
        plant.reset({"rng_seed": 2.0})  # a whole number of any type is taken
        with pytest.raises(PlantError, match=r"Integer parameter rng_seed must be a whole number, got 1.5"):
            plant.reset({"rng_seed": 1.5})
        with pytest.raises(PlantError, match=r"Integer parameter rng_seed must be a whole number, got the bool"):
            plant.set_parameters({"rng_seed": True})
    finally:
        plant.close()


def test_the_user_fmu_is_read_once_when_the_experiment_loads(tmp_path, cartpole_fmu, monkeypatch):
    from afc_hil.experiment import user_models

    calls = []
    parse = user_models.read_fmu
    monkeypatch.setattr(user_models, "read_fmu", lambda path: calls.append(path) or parse(path))
    exp = load_experiment(_user_file(tmp_path, cartpole_fmu))
    run_experiment(exp, "ideal", duration=0.1)
    assert len(calls) == 1


def test_backend_must_be_the_user_fmus_fmi_version(tmp_path, cartpole_fmu):
    path = _user_file(tmp_path, cartpole_fmu)
    text = path.read_text()
    for backend, message in (("fmu3", r"backend 'fmu3' does not fit fmu 'CartPole.fmu', an FMI 2.0 FMU"),
                             ("python", r"backend 'python' cannot run fmu")):
        path.write_text(text.replace('fmu = "', f'backend = "{backend}"\nfmu = "'))
        with pytest.raises(ExperimentError, match=message):
            load_experiment(path)
    path.write_text(text.replace('fmu = "', 'backend = "fmu2"\nfmu = "'))
    exp = load_experiment(path)
    assert exp.plant_config.backend == "fmu2"
    with pytest.raises(ExperimentError, match=r"backend .fmu3. does not fit fmu .CartPole.fmu., an FMI 2.0 FMU"):
        run_experiment(exp, "ideal", duration=0.1, backend="fmu3")

"""The fused step (plant_emulators/fmu/fused_step.py): set the inputs, doStep and get the
outputs in one native call, with the numbers and the errors of the three calls made one by
one from Python (``FmuPlant(..., fused=False)``)."""

from __future__ import annotations

import math

import pytest

from plant_emulators.fmu import fused_step
from plant_emulators.fmu.build import file_sha256
from plant_emulators.fmu.backend import FmuPlant, NameMap
from plant_emulators.fmu.locate import fmu_path
from plant_emulators.plant import PlantError

VERSIONS = (2, 3)
TOY_NAMES = NameMap(inputs={"u1": "u1", "u2": "u2"}, outputs={"y1": "y1", "y2": "y2"})


def _pendulum_run(plant: FmuPlant, steps: int = 1500) -> tuple[list[tuple[float, ...]], float]:
    """The rig model with the water's slosh, driven by a sine; every tick's outputs."""
    plant.reset({"model": 2, "disturbance": 2})
    rows = [plant.outputs()]
    for k in range(steps):
        plant.step(3.0 * math.sin(0.013 * k), 0.01)
        rows.append(plant.outputs())
    return rows, plant.time


@pytest.mark.parametrize("version", VERSIONS)
def test_the_fused_step_gives_the_three_calls_numbers_bit_for_bit(version):
    with FmuPlant("RotaryPendulum", version) as fused, FmuPlant("RotaryPendulum", version, fused=False) as three:
        assert fused.fused and not three.fused
        assert _pendulum_run(fused) == _pendulum_run(three)


@pytest.mark.parametrize("version", VERSIONS)
def test_the_fused_steps_own_clock_is_the_plants_bit_for_bit_across_steps_of_two_sizes_and_a_reset(version):
    with FmuPlant("RotaryPendulum", version) as fused, FmuPlant("RotaryPendulum", version, fused=False) as three:
        for plant in (fused, three):
            plant.reset({"model": 2})
        for dt in (0.01,) * 7 + (0.0025,) * 5 + (0.01,) * 3:  # h changed twice
            fused.step(0.5, dt)
            three.step(0.5, dt)
            assert fused._fused_plan.t == fused.time == three.time
            assert fused.outputs() == three.outputs()
        fused.reset({"model": 2})
        three.reset({"model": 2})
        assert fused._fused_plan.t == 0.0
        fused.step(0.5, 0.01)  # doStep refuses a communication point that is not the FMU's time
        three.step(0.5, 0.01)
        assert fused.outputs() == three.outputs() and fused._fused_plan.t == fused.time == 0.01


@pytest.mark.parametrize("version", VERSIONS)
def test_several_inputs_step_fused_with_the_same_numbers_and_the_same_step_error(toy_fmu, version):
    path = toy_fmu("StateSpace2", version)
    with FmuPlant("StateSpace2", path=path, names=TOY_NAMES) as fused, \
            FmuPlant("StateSpace2", path=path, names=TOY_NAMES, fused=False) as three:
        assert fused.fused and not three.fused
        runs = []
        for plant in (fused, three):
            plant.reset({"c": 0.3})
            runs.append([plant.step((0.1 * k, -0.05), 0.01) or plant.outputs() for k in range(200)])
        assert runs[0] == runs[1]
        errors = []
        for plant in (fused, three):
            plant.reset({"fail_after": 0.0})
            with pytest.raises(PlantError) as info:
                plant.step((0.0, 0.0), 0.01)
            errors.append((str(info.value), plant.time))
        assert errors[0] == errors[1]
        assert "doStep(t = 0.0, h = 0.01) failed: the model fails after t = 0 s" in errors[0][0]


@pytest.mark.parametrize("version", VERSIONS)
def test_a_failed_read_of_the_outputs_is_raised_by_outputs_as_without_fusing(toy_fmu, version):
    path = toy_fmu("StateSpace2", version)
    seen = []
    for fused in (True, False):
        with FmuPlant("StateSpace2", path=path, names=TOY_NAMES, fused=fused) as plant:
            plant._out_vrs[1] = 999  # no such variable: every read of the outputs now fails
            plant.step((0.0, 0.0), 0.01)  # the step itself is done
            with pytest.raises(PlantError) as info:
                plant.outputs()
            seen.append((str(info.value), plant.time))
    assert seen[0] == seen[1]
    assert "get outputs failed" in seen[0][0] and "999" in seen[0][0]


@pytest.mark.parametrize("version", VERSIONS)
def test_after_a_reset_or_a_parameter_the_outputs_are_read_from_the_fmu_again(version):
    with FmuPlant("RotaryPendulum", version) as plant:
        assert plant.fused
        plant.reset({"model": 2})
        for _ in range(20):
            plant.step(5.0, 0.01)
        plant.reset({"model": 2}, {"pend_angle": 0.3})
        assert plant.outputs()[0] == 0.3  # not the last step's outputs
        reads = []
        get = plant._step_get
        plant._step_get = lambda *args: reads.append(args) or get(*args)
        plant.step(1.0, 0.01)
        plant.outputs()
        assert reads == []  # the step's own read
        plant.set_parameters({"tip_mass": 0.01})
        plant.outputs()
        assert len(reads) == 1  # a parameter may change the outputs: read again


def test_a_supervised_fmu_is_stepped_by_three_calls():
    names = []
    with FmuPlant("RotaryPendulum", 2, on_call=names.append) as plant:
        assert not plant.fused
        names.clear()
        plant.step(0.0, 0.01)
        assert names == ["fmi2SetReal", "fmi2DoStep"]  # each call named before it is made


def test_the_library_is_built_stamped_and_rebuilt_when_replaced(tmp_path):
    assert fused_step.library(tmp_path) is not None
    lib = fused_step.library_path(tmp_path)
    stamp = lib.with_name(lib.name + ".stamp")
    assert stamp.read_text().splitlines()[1] == f"fmu_sha256 {file_sha256(lib)}"
    planted = lib.with_name("planted")
    planted.write_bytes(b"not a library")
    planted.replace(lib)  # a new file under the name (writing into the loaded one would SIGBUS this process)
    fused_step._load.cache_clear()
    assert fused_step.library(tmp_path) is not None  # rebuilt: only a library it built is loaded
    assert file_sha256(lib) == stamp.read_text().split()[-1]


def test_without_a_compiler_the_plant_steps_by_three_calls(tmp_path, monkeypatch):
    path = fmu_path("RotaryPendulum", 2)  # built (or found) before the compiler goes
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setenv("AFC_HIL_FMU_DIR", str(tmp_path / "fmus"))
    fused_step._load.cache_clear()
    try:
        assert fused_step.library() is None
        assert "no C compiler" in fused_step.unavailable_reason()
        with FmuPlant("RotaryPendulum", 2, path=path) as plant:
            assert not plant.fused
            plant.reset({"model": 2})
            plant.step(1.0, 0.01)
            assert plant.time == 0.01 and plant.outputs()[3] != 0.0
    finally:
        fused_step._load.cache_clear()

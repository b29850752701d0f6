"""The FMU framework, build and fmpy back end, on every plant in fmus/*/ (FMI 2 and 3)."""

from __future__ import annotations

import math
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from plant_emulators.fmu.backend import FmuPlant
from plant_emulators.fmu.build import build_fmu, plant_names
from plant_emulators.fmu.errors import FmuFileError
from plant_emulators.fmu.testing import assert_close, one_step_vs_substeps
from plant_emulators.models.base import rk4
from plant_emulators.plant import PlantError, make_plant
from plant_emulators.variables import FMU_SOURCE_DIR

VERSIONS = (2, 3)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", plant_names())
def test_every_fmu_passes_fmpy_validation(fmu_file, name, version):
    assert validate_fmu(str(fmu_file(name, version))) == []


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", plant_names())
def test_every_fmu_carries_its_sources(fmu_file, name, version):
    with zipfile.ZipFile(fmu_file(name, version)) as zf:
        names = set(zf.namelist())
    expected = {"sources/framework.c", "sources/framework.h", "sources/variables.h", "sources/model.c",
                "sources/config.h", f"sources/fmi{version}Functions.c"}
    if version == 3:
        expected.add("sources/buildDescription.xml")
    assert expected <= names


@pytest.mark.parametrize("version", VERSIONS)
def test_one_step_equals_ten_substep_steps(fmu_file, version):
    path = fmu_file("CartPole", version)
    one, many = one_step_vs_substeps(lambda: FmuPlant("CartPole", version, path), u=150.0,
                                     big_step=0.01, n=10, params={"substep": 0.001})
    assert_close(one, many, atol=1e-14, rtol=1e-12, what="one 10 ms step vs ten 1 ms steps")
    assert abs(one[0] - 0.5) > 1e-4  # it moved


@pytest.mark.parametrize("version", VERSIONS)
def test_last_substep_is_shorter(fmu_file, version):
    """0.0025 s with substep 0.001: substeps of 1, 1 and 0.5 ms (architecture.md)."""
    fmu = FmuPlant("CartPole", version, fmu_file("CartPole", version))
    emulator = make_plant("CartPole", backend="python")
    fmu.step(80.0, 0.0025)
    emulator.step(80.0, 0.0025)
    assert_close(fmu.outputs(), emulator.outputs(), atol=1e-15, rtol=1e-13, what="FMU vs emulator")
    x = list(emulator.outputs())  # an independent schedule: RK4 from base.rk4 by hand
    manual = make_plant("CartPole", backend="python")
    manual.u = 80.0
    state = manual.x
    for h in (0.001, 0.001, 0.0005):
        state = rk4(manual.derivatives, 0.0, state, h)
    assert_close(x, state, atol=1e-15, rtol=1e-13, what="emulator vs hand schedule")
    full = make_plant("CartPole", backend="python")
    full.step(80.0, 0.003)
    assert np.max(np.abs(np.subtract(full.outputs(), x))) > 1e-7  # three full substeps differ
    assert fmu.time == pytest.approx(0.0025, abs=1e-15)
    fmu.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_bad_values_raise_plant_error_with_the_fmus_message(fmu_file, version):
    plant = FmuPlant("CartPole", version, fmu_file("CartPole", version))
    with pytest.raises(PlantError, match=r"m_c = -1 is below its minimum 0"):
        plant.reset({"m_c": -1.0})
    with pytest.raises(PlantError, match=r"m = 0 must be > 0 \(pole mass"):
        plant.reset({"m": 0.0})
    with pytest.raises(PlantError, match=r"l = nan is not a finite number"):
        plant.reset({"l": math.nan})
    plant.reset()
    with pytest.raises(PlantError, match=r"force = nan is not a finite number"):
        plant.step(math.nan, 0.01)
    for dt in (0.0, -0.01):
        with pytest.raises(PlantError, match=r"communication step size .* must be > 0"):
            plant.step(1.0, dt)
    with pytest.raises(PlantError, match=r"fixed parameter m_c cannot be set after initialization"):
        plant.set_parameters({"m_c": 2.0})
    with pytest.raises(PlantError, match=r"has no parameter 'mass'"):
        plant.reset({"mass": 2.0})
    # the process and the instance survive: a clean run still matches the emulator
    emulator = make_plant("CartPole", backend="python")
    plant.reset({"m_c": 1.0, "m": 0.1, "l": 0.5})
    emulator.reset({"m_c": 1.0, "m": 0.1, "l": 0.5})
    for _ in range(20):
        plant.step(2.0, 0.01)
        emulator.step(2.0, 0.01)
    assert_close(plant.outputs(), emulator.outputs(), what="after the errors")
    plant.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_tunable_parameter_can_change_between_steps_and_is_revalidated(fmu_file, version):
    """A tuned value acts from the next step on, in the FMU as in the Python emulator; a value
    inside the table's bounds that model_validate refuses (or a non-finite one) is a
    PlantError, and the whole set call is undone: the old values stay in force."""
    spec = _spec("RotaryPendulum")
    tip_mass, slosh_freq = spec.variable("tip_mass"), spec.variable("slosh_freq")
    assert tip_mass.variability == slosh_freq.variability == "tunable"
    assert slosh_freq.min == 0.0 and slosh_freq.max is None  # 0 is inside the table's bounds
    params = {"model": 2, "disturbance": 2}  # the rig with water: both parameters act
    fmu = FmuPlant("RotaryPendulum", version, fmu_file("RotaryPendulum", version))
    emulator, untuned = make_plant("RotaryPendulum", backend="python"), make_plant("RotaryPendulum", backend="python")
    plants = (fmu, emulator, untuned)
    step = 0

    def run(n, who=plants):
        nonlocal step
        for _ in range(n):
            u = 1.5 * math.sin(2.0 * math.pi * 0.8 * step * 0.01)
            for plant in who:
                plant.step(u, 0.01)
            step += 1

    for plant in plants:
        plant.reset(params)
    run(50)
    new_mass = 0.3
    assert new_mass != tip_mass.start and new_mass >= tip_mass.min
    for plant in (fmu, emulator):
        plant.set_parameters({tip_mass.name: new_mass})
    run(100)
    assert_close(fmu.outputs(), emulator.outputs(), what="FMU vs emulator after tuning tip_mass")
    assert max(abs(a - b) for a, b in zip(emulator.outputs(), untuned.outputs())) > 1e-6  # it acted
    refused = r"slosh_freq \(slosh frequency\) = 0(\.0)? must be > 0"
    for plant in (fmu, emulator):  # all or nothing: tip_mass is not changed either
        with pytest.raises(PlantError, match=refused):
            plant.set_parameters({tip_mass.name: 0.5, slosh_freq.name: 0.0})
        with pytest.raises(PlantError, match=tip_mass.name):
            plant.set_parameters({tip_mass.name: math.inf})
    assert emulator.p[slosh_freq.name] == slosh_freq.start and emulator.p[tip_mass.name] == new_mass
    reference = make_plant("RotaryPendulum", backend="python")  # the same run, never sent the refused values
    reference.reset(params)
    step = 0
    run(50, (reference,))
    reference.set_parameters({tip_mass.name: new_mass})
    run(100, (reference,))
    assert reference.outputs() == emulator.outputs()
    run(50, (fmu, emulator, reference))
    for plant in (fmu, emulator, reference):  # a later tuning recomputes from all the current values
        plant.set_parameters({"slosh_damping": 0.06})
    run(150, (fmu, emulator, reference))
    assert reference.outputs() == emulator.outputs()
    assert_close(fmu.outputs(), emulator.outputs(), what="FMU vs emulator after the refused values")
    fmu.close()


def _spec(name):
    from plant_emulators.variables import plant_spec

    return plant_spec(name)


def test_missing_file_is_an_fmu_file_error(tmp_path):
    missing = tmp_path / "nowhere" / "CartPole.fmu"
    with pytest.raises(FmuFileError, match=str(missing)):
        make_plant("CartPole", backend="fmu2", path=missing)


def test_corrupt_file_is_an_fmu_file_error(tmp_path):
    corrupt = tmp_path / "CartPole.fmu"
    corrupt.write_bytes(b"PK\x03\x04 this is not a zip archive")
    with pytest.raises(FmuFileError, match=str(corrupt)):
        make_plant("CartPole", backend="fmu3", path=corrupt)


@pytest.mark.parametrize("version", VERSIONS)
def test_model_description_missing_a_variable_is_an_fmu_file_error(fmu_file, tmp_path, version):
    edited = tmp_path / "CartPole.fmu"
    with zipfile.ZipFile(fmu_file("CartPole", version)) as src, zipfile.ZipFile(edited, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = _drop_variable(data.decode(), "cart_velocity_0", version).encode()
            dst.writestr(item, data)
    with pytest.raises(FmuFileError, match=rf"{edited}.*'cart_velocity_0' is missing"):
        FmuPlant("CartPole", version, edited)


def _drop_variable(xml: str, name: str, version: int) -> str:
    lines = xml.splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if f'name="{name}"' in line)
    end = start + (3 if version == 2 else 1)  # ScalarVariable spans 3 lines in FMI 2
    return "".join(lines[:start] + lines[end:])


def test_wrong_fmi_version_is_an_fmu_file_error(fmu_file):
    with pytest.raises(FmuFileError, match="expected FMI 3"):
        FmuPlant("CartPole", 3, fmu_file("CartPole", 2))


def _copy_sources(tmp_path: Path) -> Path:
    """framework/ and CartPole/ plus a renamed twin CartPoleTwin/ in a scratch source tree."""
    src = tmp_path / "fmus"
    shutil.copytree(FMU_SOURCE_DIR / "framework", src / "framework")
    shutil.copytree(FMU_SOURCE_DIR / "CartPole", src / "CartPole")
    shutil.copytree(FMU_SOURCE_DIR / "CartPole", src / "CartPoleTwin")
    table = src / "CartPoleTwin" / "variables.toml"
    table.write_text(table.read_text().replace('name = "CartPole"', 'name = "CartPoleTwin"', 1))
    return src


def test_changed_source_is_rebuilt_unchanged_one_is_not(tmp_path):
    src, out = _copy_sources(tmp_path), tmp_path / "out"
    first = [build_fmu(n, out, 2, source_dir=src) for n in ("CartPole", "CartPoleTwin")]
    assert [r.built for r in first] == [True, True]
    again = [build_fmu(n, out, 2, source_dir=src) for n in ("CartPole", "CartPoleTwin")]
    assert [r.built for r in again] == [False, False]
    model = src / "CartPole" / "model.c"
    model.write_text(model.read_text() + "\n/* edited */\n")
    after = [build_fmu(n, out, 2, source_dir=src) for n in ("CartPole", "CartPoleTwin")]
    assert [r.built for r in after] == [True, False]
    assert validate_fmu(str(after[0].path)) == []


def test_fmus_build_command_builds_then_skips(tmp_path, capsys):
    from afc_hil.cli import main

    assert main(["fmus", "build", "--out", str(tmp_path), "--plant", "CartPole"]) == 0
    first = capsys.readouterr().out.splitlines()
    assert main(["fmus", "build", "--out", str(tmp_path), "--plant", "CartPole"]) == 0
    second = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in first] == ["built", "built", "fused", "session"]
    assert [line.split()[:3] for line in second[:2]] == [["up", "to", "date"]] * 2
    assert first[2] == second[2] == f"fused step {tmp_path / 'native' / 'fused_step.so'}"
    assert first[3] == second[3] == f"session records {tmp_path / 'native' / 'session_records.so'}"
    assert (tmp_path / "fmi2" / "CartPole.fmu").is_file() and (tmp_path / "fmi3" / "CartPole.fmu").is_file()


def test_a_variable_name_that_is_no_c_identifier_is_refused(tmp_path):
    from plant_emulators.fmu.codegen import variables_header
    from plant_emulators.variables import VariablesTableError, read_table

    table = tmp_path / "variables.toml"
    table.write_text('[model]\nname = "Bad"\n[[variables]]\nname = "pole-angle"\ncausality = "output"\n'
                     'type = "Real"\nstart = 0.0\n')
    with pytest.raises(VariablesTableError, match="pole-angle"):
        variables_header(read_table(table), "{x}")

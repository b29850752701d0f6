"""A foreign FMU on the bench's one FMU back end (issue 7, item 4), with FMUs the test suite
builds from its own C sources (sources/, toy_fmus.py): wrong types refused at load naming
the variable, the first error shown and everything released after a failed step, start
values on the FMU's own variables, several inputs and outputs, ``fmus inspect``."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from afc_hil.cli import main
from afc_hil.experiment.loading import ExperimentError, load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.experiment.user_models import commands_in_order
from afc_hil.loop.master import RunError
from plant_emulators.fmu.backend import FmuPlant, NameMap
from plant_emulators.fmu.extract_root import process_folder
from plant_emulators.fmu.name_map import FmuMapError
from plant_emulators.plant import PlantError

from tests.user_experiment import write_toy_experiment
from toy_fmus import STATE_SPACE

VERSIONS = (2, 3)
#: (mapped FMU variable, its type as the error names it, FMI versions that have it)
WRONG_TYPES = [("Int32_output", "Int32", VERSIONS), ("Boolean_output", "Boolean", VERSIONS),
               ("String_output", "String", VERSIONS), ("Float32_continuous_output", "Float32", (3,)),
               ("Float64_array_output", r"Float64\[2\]", (3,))]
WRONG_INPUTS = [("Int32_input", "Int32", VERSIONS), ("Boolean_input", "Boolean", VERSIONS),
                ("String_input", "String", VERSIONS), ("Float32_continuous_input", "Float32", (3,)),
                ("Float64_array_input", r"Float64\[2\]", (3,))]


def _experiment(tmp_path: Path, fmu: Path, map_text: str, extra: str = "") -> Path:
    return write_toy_experiment(tmp_path / "toy.toml", fmu, duration_s=0.2, map_text=map_text, plant_extra=extra)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("variable, type_name, versions", WRONG_TYPES)
def test_a_mapped_output_of_the_wrong_type_is_refused_at_load_naming_it(tmp_path, toy_fmu, version, variable,
                                                                       type_name, versions):
    if version not in versions:
        pytest.skip(f"FMI {version} has no {variable}")
    fmu = toy_fmu("Feedthrough", version)
    path = _experiment(tmp_path, fmu, f'input = {{ u = "Float64_continuous_input" }}\n'
                                      f'outputs = {{ y = "{variable}" }}')
    with pytest.raises(ExperimentError) as info:
        load_experiment(path)
    message = str(info.value)
    assert "\n" not in message
    assert f"[plant.map.outputs] 'y' -> '{variable}'" in message
    assert re.search(rf"is a {type_name} output of Feedthrough.fmu", message)
    assert "scalar Float64" in message


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("variable, type_name, versions", WRONG_INPUTS)
def test_a_mapped_input_of_the_wrong_type_is_refused_before_any_instance(toy_fmu, version, variable, type_name,
                                                                         versions):
    if version not in versions:
        pytest.skip(f"FMI {version} has no {variable}")
    names = NameMap(inputs={"u": variable}, outputs={"y": "Float64_continuous_output"})
    with pytest.raises(FmuMapError, match=rf"'u' -> '{variable}': '{variable}' is a {type_name} input") as info:
        FmuPlant("Toy", path=toy_fmu("Feedthrough", version), names=names)
    assert info.value.table == "inputs"


@pytest.mark.parametrize("version", VERSIONS)
def test_a_mapped_parameter_of_a_type_the_bench_cannot_set_is_refused(tmp_path, toy_fmu, version):
    fmu = toy_fmu("Feedthrough", version)
    path = _experiment(tmp_path, fmu, 'input = { u = "Float64_continuous_input" }\n'
                                      'outputs = { y = "Float64_continuous_output" }\n'
                                      'parameters = { flag = "Boolean_parameter" }')
    with pytest.raises(ExperimentError, match=r"\[plant.map.parameters\] 'flag' -> 'Boolean_parameter': "
                                              r"'Boolean_parameter' is a Boolean parameter"):
        load_experiment(path)


@pytest.mark.parametrize("version", VERSIONS)
def test_the_float64_pair_runs_and_an_int32_parameter_is_set(toy_fmu, version):
    names = NameMap(inputs={"u": "Float64_continuous_input"}, outputs={"y": "Float64_continuous_output"},
                    parameters={"k": "gain"})
    with FmuPlant("Toy", path=toy_fmu("Feedthrough", version), names=names) as plant:
        assert plant.spec.input_names == ("u",) and plant.spec.output_names == ("y",)
        plant.reset({"k": 2.5, "Int32_parameter": 4})
        plant.step(1.5, 0.01)
        assert plant.outputs() == (3.75,)
        with pytest.raises(PlantError, match=r"parameter Boolean_parameter is a Boolean"):
            plant.reset({"Boolean_parameter": 1})


@pytest.mark.parametrize("version", VERSIONS)
def test_after_a_failed_step_the_first_error_is_shown_and_everything_is_released(tmp_path, toy_fmu, version):
    fmu = toy_fmu("StateSpace2", version)
    unzip_root = process_folder("fmu")  # the back end unpacks under this process's bench folder
    before = set(unzip_root.iterdir())
    path = _experiment(tmp_path, fmu, 'input = { u = "u1" }\noutputs = { y = "y1", v = "y2" }',
                       extra="[plant.params]\nfail_after = 0.05")
    exp = load_experiment(path)
    with pytest.raises(RunError) as info:
        run_experiment(exp, "ideal")
    message = str(info.value)
    assert "the model fails after t = 0.05 s" in message and "doStep" in message
    assert "terminate" not in message and "terminate" not in repr(info.value.__context__)
    assert set(unzip_root.iterdir()) == before  # the unpacked FMU is gone


@pytest.mark.parametrize("version", VERSIONS)
def test_close_after_a_failed_step_frees_without_terminate(tmp_path, toy_fmu, version):
    names = NameMap(inputs={"u1": "u1", "u2": "u2"}, outputs={"y1": "y1", "y2": "y2"})
    plant = FmuPlant("StateSpace2", path=toy_fmu("StateSpace2", version), names=names)
    unzip = Path(plant._unzip_dir)
    assert unzip.parent == process_folder("fmu") and unzip.is_dir()
    plant.reset({"fail_after": 0.0})
    with pytest.raises(PlantError, match=r"doStep\(t = 0.0, h = 0.01\) failed: the model fails after t = 0 s"):
        plant.step((0.0, 0.0), 0.01)
    plant.close()  # would raise "terminate: the instance is in the error state" if it asked
    assert not unzip.exists() and list(tmp_path.iterdir()) == []
    plant.close()  # twice is harmless


@pytest.mark.parametrize("version", VERSIONS)
def test_a_reset_after_a_failure_runs_again(toy_fmu, version):
    names = NameMap(inputs={"u1": "u1", "u2": "u2"}, outputs={"y1": "y1", "y2": "y2"})
    with FmuPlant("StateSpace2", path=toy_fmu("StateSpace2", version), names=names) as plant:
        plant.reset({"fail_after": 0.0})
        with pytest.raises(PlantError):
            plant.step((0.0, 0.0), 0.01)
        plant.reset()
        plant.step((0.0, 0.0), 0.01)
        assert plant.time == 0.01


def _rk4_reference(x0, u, k, c, dt, n):
    """x1' = x2 + u1, x2' = -k x1 - c x2 + u2 by RK4 (the same substeps as state_space.c)."""
    def f(x):
        return np.array([x[1] + u[0], -k * x[0] - c * x[1] + u[1]])
    x = np.array(x0, dtype=float)
    h = dt / max(int(np.ceil(dt / 0.001 - 1e-9)), 1)
    for _ in range(n * round(dt / h)):
        k1 = f(x); k2 = f(x + 0.5 * h * k1); k3 = f(x + 0.5 * h * k2); k4 = f(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize("version", VERSIONS)
def test_start_values_on_the_fmus_own_variables_are_honoured(toy_fmu, version):
    start = {v.name: v.start for v in STATE_SPACE}
    names = NameMap(inputs={"force": "u1", "torque": "u2"}, outputs={"pos": "y1", "vel": "y2"})
    with FmuPlant("StateSpace2", path=toy_fmu("StateSpace2", version), names=names) as plant:
        plant.reset()
        assert plant.outputs() == (start["x1"], start["x2"])  # the FMU's own start values
        plant.reset(x0={"x1": 0.25, "x2": 0.75})  # the states, by their FMU names
        assert plant.outputs() == (0.25, 0.75)
        with pytest.raises(PlantError, match=r"has no initial value 'vel'.*known: x1, x2\)"):
            plant.reset(x0={"vel": 0.75})  # y2 is calculated: it has no start of its own
        plant.reset()
        assert plant.outputs() == (start["x1"], start["x2"])  # a reset restores the FMU's starts
        with pytest.raises(PlantError, match=r"has no initial value 'speed'"):
            plant.reset(x0={"speed": 1.0})


@pytest.mark.parametrize("version", VERSIONS)
def test_plant_initial_keys_are_checked_at_load(tmp_path, toy_fmu, version):
    fmu = toy_fmu("StateSpace2", version)
    good = _experiment(tmp_path, fmu, 'input = { u = "u1" }\noutputs = { y = "y1", v = "y2" }',
                       extra="[plant.initial]\nx1 = 0.3")
    data = run_experiment(load_experiment(good), "ideal", duration=0.01)
    assert data.channel("/plant/state")["y"][0] == 0.3
    bad = _experiment(tmp_path, fmu, 'input = { u = "u1" }\noutputs = { y = "y1", v = "y2" }',
                      extra="[plant.initial]\nx3 = 0.3")
    with pytest.raises(ExperimentError, match=r"\[plant.initial\] 'x3': StateSpace2.fmu has neither a parameter "
                                              r"x3_0 nor a variable 'x3' with a start value"):
        load_experiment(bad)


@pytest.mark.parametrize("version", VERSIONS)
def test_several_inputs_and_outputs_are_mapped_in_order(toy_fmu, version):
    names = NameMap(inputs={"torque": "u2", "force": "u1"}, outputs={"vel": "y2", "pos": "y1"},
                    parameters={"stiffness": "k"})
    with FmuPlant("StateSpace2", path=toy_fmu("StateSpace2", version), names=names) as plant:
        assert plant.spec.input_names == ("torque", "force") and plant.spec.output_names == ("vel", "pos")
        plant.reset({"stiffness": 3.0, "c": 0.2}, {"x1": 0.1, "x2": 0.0})
        for _ in range(5):
            plant.step((0.5, -1.0), 0.01)  # torque -> u2, force -> u1
        expected = _rk4_reference((0.1, 0.0), (-1.0, 0.5), 3.0, 0.2, 0.01, 5)
        assert plant.outputs() == pytest.approx((expected[1], expected[0]), abs=1e-14)
        with pytest.raises(PlantError, match=r"step needs 2 inputs torque, force"):
            plant.step((1.0,), 0.01)


def test_commands_are_put_in_the_plants_input_order_or_refused_naming_the_inputs():
    inputs = ("torque", "force")
    assert commands_in_order({"force": -3.0, "torque": 1.0}, inputs) == (1.0, -3.0)
    assert commands_in_order([5.0, 6.0], inputs) == (5.0, 6.0)
    with pytest.raises(ValueError, match=r"commands for \['force'\], the plant's inputs are \['torque', 'force'\]"):
        commands_in_order({"force": 1.0}, inputs)
    with pytest.raises(ValueError, match=r"returned 3 commands, the plant has 2 inputs"):
        commands_in_order((1.0, 2.0, 3.0), inputs)
    assert commands_in_order(2.0, ("u",)) == (2.0,)


def test_an_experiment_maps_several_inputs_in_order_and_refuses_input_with_inputs(tmp_path, toy_fmu):
    fmu = toy_fmu("StateSpace2", 2)
    path = _experiment(tmp_path, fmu, '[plant.map.inputs]\nforce = "u1"\ntorque = "u2"\n'
                                      '[plant.map.outputs]\ny = "y1"\nv = "y2"')
    exp = load_experiment(path)
    assert exp.plant_config.checked_fmu.tables["inputs"] == {"force": "u1", "torque": "u2"}
    both = _experiment(tmp_path, fmu, 'input = { u = "u1" }\ninputs = { w = "u2" }\noutputs = { y = "y1" }')
    with pytest.raises(ExperimentError, match=r"needs exactly one of 'input' .* or 'inputs'"):
        load_experiment(both)


@pytest.mark.parametrize("version", VERSIONS)
def test_fmus_inspect_lists_every_variable_with_its_type(toy_fmu, version, capsys):
    from toy_fmus import variables_of

    assert main(["fmus", "inspect", str(toy_fmu("Feedthrough", version))]) == 0
    out = capsys.readouterr().out
    lines = {line.split("│")[1].strip(): [c.strip() for c in line.split("│")[2:-1]]
             for line in out.splitlines() if line.startswith("│")}
    for v in variables_of("Feedthrough", version):
        kind = f"{v.type}[{v.size}]" if v.size > 1 else v.type  # FMI 2's Real/Integer shown as Float64/Int32
        causality, variability, type_name, unit, start = lines[v.name]
        assert (causality, variability, type_name, unit) == (v.causality, v.variability, kind, v.unit)
    assert lines["gain"][4] == "1.0" and lines["Int32_parameter"][4] == "3"
    assert f"FMI {version}.0" in out


def test_fmus_inspect_of_a_missing_or_broken_file_is_one_line_exit_2(tmp_path, capsys):
    broken = tmp_path / "broken.fmu"
    broken.write_bytes(b"not a zip")
    for path, message in ((tmp_path / "missing.fmu", "no such FMU file"), (broken, "not a readable FMU")):
        assert main(["fmus", "inspect", str(path)]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_fmus_build_out_on_a_file_or_an_unwritable_place_is_one_line_exit_2(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for out, message in ((a_file, "exists and is not a folder"), (a_file / "sub", "cannot create the folder"),
                         (Path("/proc/afc-hil-fmus"), "cannot create the folder")):
        assert main(["fmus", "build", "--out", str(out), "--plant", "TankProcess"]) == 2
        err = capsys.readouterr().err
        assert f"--out {out}: {message}" in err and err.count("\n") == 1 and "Traceback" not in err


_TWO_INPUTS = '''
name = "two inputs"
paper_figure = "none"
duration_s = 0.5
seed = 3

[plant]
name = "TwoInputToy"
fmu = "{fmu}"

[plant.map]
period_s = 0.01
reference_output = "pos"

[plant.map.inputs]
force = "u1"
torque = "u2"

[plant.map.outputs]
pos = "y1"
vel = "y2"

[plant.initial]
x1 = 0.8
x2 = -0.3

[controller]
class = "two_input_controller:TwoInputFeedback"
python_path = "{here}"

[controller.params]
as_tuple = {as_tuple}

[reference]
kind = "constant"
value = 0.2

[conditions.implementation.actuators]
force = [ {{ kind = "saturation", lo = -0.5, hi = 0.5 }} ]
torque = [ {{ kind = "dac", bits = 6, lo = -1.0, hi = 1.0 }}, {{ kind = "saturation", lo = -0.4, hi = 0.4 }} ]
'''


def _two_input_reference(n: int, dt: float, r: float, x0, k: float = 2.0, c: float = 0.5):
    """The closed loop by numpy alone: the law, the force saturated to ±0.5, the torque through
    a 6-bit DAC on [−1, 1] (code = clip(floor((u + 1)/q + 1/2), 0, 63), q = 2/63) then ±0.4,
    the plant by RK4 as state_space.c (substeps of at most 1 ms)."""
    q = 2.0 / 63
    x = np.array(x0, dtype=float)
    rows = []
    for i in range(n):
        t = i * dt
        u = np.array([1.5 * (r - x[0]), -0.8 * x[1] + 0.1 * t])
        code = min(max(np.floor((u[1] + 1.0) / q + 0.5), 0), 63)
        applied = np.array([np.clip(u[0], -0.5, 0.5), np.clip(-1.0 + code * q, -0.4, 0.4)])
        rows.append((*x, *u, *applied))
        x = _rk4_reference(x, applied, k, c, dt, 1)
    return np.array(rows)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("as_tuple", [False, True])
def test_a_controller_returning_two_commands_drives_a_two_input_fmu_through_two_chains(tmp_path, toy_fmu, version,
                                                                                        as_tuple):
    path = tmp_path / "two.toml"
    path.write_text(_TWO_INPUTS.format(fmu=toy_fmu("StateSpace2", version), here=Path(__file__).resolve().parent,
                                       as_tuple=str(as_tuple).lower()))
    data = run_experiment(load_experiment(path), "implementation")
    control, state = data.channel("/control"), data.channel("/plant/state")
    assert [f for f in control if f != "t"] == ["u.force", "u.torque", "u_applied.force", "u_applied.torque", "mode"]
    expected = _two_input_reference(50, 0.01, 0.2, (0.8, -0.3))
    got = np.column_stack([state["pos"], state["vel"], control["u.force"], control["u.torque"],
                           control["u_applied.force"], control["u_applied.torque"]])
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    assert np.any(np.abs(control["u.force"]) > 0.5)  # the force chain saturated
    assert len(set(np.round(control["u_applied.torque"] * 63 / 2 + 31.5, 9))) > 1  # DAC levels


def test_per_input_chains_must_name_the_plants_inputs(tmp_path, toy_fmu):
    text = _TWO_INPUTS.format(fmu=toy_fmu("StateSpace2", 2), here=Path(__file__).resolve().parent, as_tuple="false")
    path = tmp_path / "two.toml"
    path.write_text(text.replace("torque = [ {", "twist = [ {"))
    with pytest.raises(ExperimentError, match=r"actuators\] 'twist': not an input of the plant \(inputs: force, torque\)"):
        run_experiment(load_experiment(path), "implementation")


def test_a_controller_returning_the_wrong_commands_is_a_bug_naming_the_inputs(tmp_path, toy_fmu):
    text = _TWO_INPUTS.format(fmu=toy_fmu("StateSpace2", 2), here=Path(__file__).resolve().parent, as_tuple="false")
    path = tmp_path / "two.toml"
    path.write_text(text.replace('"two_input_controller:TwoInputFeedback"', '"user_controller_example:UserPd"')
                    .replace(f'python_path = "{Path(__file__).resolve().parent}"',
                             f'python_path = "{Path(__file__).resolve().parent.parent / "bench"}"')
                    .replace("as_tuple = false", 'sensor = "pos"'))
    with pytest.raises(ValueError, match=r"returned one command .* the plant has inputs \['force', 'torque'\]"):
        run_experiment(load_experiment(path), "ideal")


def test_two_commands_cross_as_plain_tuples_between_the_sides_and_give_the_direct_calls_rows(tmp_path, toy_fmu):
    from afc_hil.experiment.runner import prepared_run
    from afc_hil.loop.controller_side import ControllerSide
    from afc_hil.loop.rig import RigSide
    from afc_hil.loop.rows import row_merger

    path = tmp_path / "two.toml"
    path.write_text(_TWO_INPUTS.format(fmu=toy_fmu("StateSpace2", 2), here=Path(__file__).resolve().parent,
                                       as_tuple="false"))
    exp = load_experiment(path)
    direct = run_experiment(exp, "implementation").channel("/control")
    with prepared_run(exp, "implementation") as (loop, _meta):
        rig, ctrl = RigSide.of(loop), ControllerSide.of(loop)
        rig.reset()
        ctrl.reset()
        assert ctrl.inputs == ("force", "torque")
        safe = ctrl.safe_command
        assert type(safe[0]) is float and type(safe[1]) is int  # 0 N as is; the torque's DAC code of 0
        merge = row_merger(loop.reference_output_index, loop.to_reference_units, several_inputs=True)
        rows = []
        for k in range(loop.n_ticks):
            command, record = ctrl.receive(rig.measurement(k))
            assert command.k == k and len(command.value) == 2 and type(command.value[1]) is int
            rows.append(merge(rig.outputs, rig.apply(k, command.value), record)[3])
            rig.step()
    for i, name in enumerate(("u.force", "u.torque", "u_applied.force", "u_applied.torque")):
        assert [r[i] for r in rows] == list(direct[name])

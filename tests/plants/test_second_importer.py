"""Our FMUs in a second, independent FMI importer: libcosim (DNV's OSP co-simulation
library, which loads FMUs through Modelon's FMI Library), so conformance is not checked
against fmpy alone (design.md: "run in any conforming FMI importer").

libcosim steps each FMU with its own master at a fixed 10 ms step; the input is set by its
override manipulator before every step. The outputs must be those of our Python emulator.
"""

from __future__ import annotations


import numpy as np
import pytest
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from plant_emulators.fmu.testing import assert_close, chirp, run_inputs
from plant_emulators.plant import make_plant
from plant_emulators.variables import plant_spec

STEP_NS = 10_000_000  # 10 ms, libcosim counts time in ns
#: plant -> (parameters over the defaults, input amplitude of the chirp)
CASES = {
    "RotaryPendulum": ({"model": 2, "disturbance": 1}, 1.5),  # the rig with the seeded bolts
    "TankProcess": ({"pump_degraded": 1}, 9.0),
    "BallBeam": ({"level_offset": 0.01}, 0.05),
    "CartPole": ({}, 50.0),
}


def libcosim_run(fmu_path, name: str, params: dict, inputs: np.ndarray) -> np.ndarray:
    """Outputs at t = 0, 10 ms, 20 ms, ... of the FMU stepped by libcosim through ``inputs``."""
    log_output_level(CosimLogLevel.ERROR)
    spec = plant_spec(name)
    execution = CosimExecution.from_step_size(step_size=STEP_NS)
    slave = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu_path), instance_name="plant"))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(slave_index=slave)}
    for key, value in params.items():
        if spec.variable(key).type == "Integer":
            execution.integer_initial_value(slave_index=slave, variable_reference=refs[key], value=int(value))
        else:
            execution.real_initial_value(slave_index=slave, variable_reference=refs[key], value=float(value))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    override = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=override)
    outputs = [refs[n] for n in spec.output_names]
    input_ref = refs[spec.input_names[0]]
    rows = []
    for k, u in enumerate(inputs):
        override.slave_real_values(slave_index=slave, variable_references=[input_ref], values=[float(u)])
        assert execution.step(step_count=1), f"libcosim step {k} of {name} failed"
        rows.append(observer.last_real_values(slave_index=slave, variable_references=outputs))
    return np.array(rows)


@pytest.mark.parametrize("name", sorted(CASES))
def test_libcosim_steps_our_fmu_as_our_emulator_does(fmu_file, name):
    params, amplitude = CASES[name]
    inputs = chirp(5.0, 0.01, amplitude)
    theirs = libcosim_run(fmu_file(name, 2), name, params, inputs)
    ours = run_inputs(make_plant(name, backend="python"), inputs, 0.01, params)[1:]
    assert theirs.shape == ours.shape
    moved = np.ptp(ours, axis=0)
    assert moved.max() > 0  # the run did something
    assert_close(theirs, ours, what=f"{name} in libcosim vs the Python emulator")

"""fmpy's co-simulation classes with their C signatures read once per class
(plant_emulators/fmu/fmpy_slaves.py): every FMI function of a later instance gets what fmpy's
own loading gives it, without fmpy inspecting the class again."""

from __future__ import annotations

import inspect

import fmpy.fmi2
import fmpy.fmi3
import pytest

from plant_emulators.fmu.backend import FmuPlant
from plant_emulators.fmu.fmpy_slaves import FMU2Slave, FMU3Slave

FMPY_CLASSES = {2: fmpy.fmi2.FMU2Slave, 3: fmpy.fmi3.FMU3Slave}
OURS = {2: FMU2Slave, 3: FMU3Slave}


def _set(instance) -> dict[str, tuple]:
    """What the instance's loading set on each FMI function."""
    return {key: (f.__name__, list(f.argnames), tuple(f.argtypes or ()), f.restype)
            for key, f in instance._functions.items()}


def _open(cls, plant: FmuPlant):
    return cls(guid=plant._md.guid, unzipDirectory=plant._unzip_dir,
               modelIdentifier=plant._md.coSimulation.modelIdentifier, instanceName="probe")


@pytest.mark.parametrize("version", (2, 3))
def test_a_later_instance_gets_what_fmpy_sets_without_inspecting_again(version, monkeypatch):
    with FmuPlant("RotaryPendulum", version) as first:  # the class's signatures kept by now
        assert isinstance(first._fmu, OURS[version])
        reference = _set(_open(FMPY_CLASSES[version], first))
        assert len(reference) > 20 and any(restype is not None for _, _, _, restype in reference.values())

        def no_inspection(*args, **kwargs):
            raise AssertionError("fmpy inspected the class again")

        monkeypatch.setattr(inspect, "signature", no_inspection)
        later = _open(OURS[version], first)
        assert _set(later) == reference
        assert all(later._functions[key] is getattr(later.dll, name) for key, (name, *_) in reference.items())


@pytest.mark.parametrize("version", (2, 3))
def test_plants_made_after_the_first_run_as_the_first(version):
    def run(plant):
        plant.reset({"model": 2})
        out = []
        for k in range(200):
            plant.step(0.5 if k < 100 else -0.5, 0.01)
            out.append(plant.outputs())
        return out

    with FmuPlant("RotaryPendulum", version) as a, FmuPlant("RotaryPendulum", version) as b:
        assert run(a) == run(b) and run(a)[-1] != run(a)[0]

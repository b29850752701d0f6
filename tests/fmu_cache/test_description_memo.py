"""check_model_description keeps what it read by the file's SHA-256 (model_check.py): the same
bytes at a path are parsed and checked once per process, other bytes there are read again."""

from __future__ import annotations

import shutil

import pytest

from plant_emulators.fmu.errors import FmuFileError
from plant_emulators.fmu.locate import fmu_path
from plant_emulators.fmu.model_check import check_model_description
from plant_emulators.variables import plant_spec


def test_the_same_bytes_are_read_once_and_other_bytes_at_the_same_path_again(tmp_path):
    pendulum, cart = fmu_path("RotaryPendulum", 2), fmu_path("CartPole", 2)
    spec = plant_spec("RotaryPendulum")
    copy = tmp_path / "x.fmu"
    shutil.copyfile(pendulum, copy)
    first = check_model_description(copy, spec, 2)
    assert check_model_description(copy, spec, 2) is first  # same bytes: not parsed again
    shutil.copyfile(cart, copy)  # other bytes under the same name
    with pytest.raises(FmuFileError, match="its model identifier is 'CartPole'"):
        check_model_description(copy, spec, 2)
    assert check_model_description(copy, plant_spec("CartPole"), 2).coSimulation.modelIdentifier == "CartPole"

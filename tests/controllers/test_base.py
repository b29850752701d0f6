import math

import pytest

from afc_hil.controllers.base import ConfigError, Controller, Reference, params_from_mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class _Inner:
    a4: float = 41.3


@dataclass(frozen=True)
class _Params:
    gain: float = 2.0
    steps: int = 3
    prior: _Inner = _Inner()


class _Proportional(Controller):
    Params = _Params

    def reset(self):
        self.mode = "balance"

    def compute(self, k, t, sensors, reference):
        return self.params.gain * (reference.value - sensors["y"])


def test_invalid_measurement_gives_safe_output_and_the_mode_comes_back():
    c = _Proportional(period=0.01)
    assert c.update(0, 0.0, {"y": 1.0}, Reference()) == -2.0
    assert c.update(1, 0.01, {"y": math.nan}, Reference()) == 0.0
    assert c.mode == "safe" and c.invalid_measurement == 1
    assert c.update(2, 0.02, {"y": math.inf}, Reference()) == 0.0
    assert c.update(3, 0.03, {"y": 0.5}, Reference()) == -1.0
    assert c.mode == "balance" and c.invalid_measurement == 0


def test_params_from_mapping_names_the_bad_key_and_type():
    p = params_from_mapping(_Params, {"gain": 3, "prior": {"a4": 40}})
    assert p.gain == 3.0 and p.prior.a4 == 40.0
    with pytest.raises(ConfigError, match="unknown parameter 'prior.a5'"):
        params_from_mapping(_Params, {"prior": {"a5": 1.0}})
    with pytest.raises(ConfigError, match="'steps' must be int"):
        params_from_mapping(_Params, {"steps": 2.5})
    with pytest.raises(ConfigError, match="'gain' must be a number"):
        params_from_mapping(_Params, {"gain": "fast"})


def test_a_command_per_input_is_checked_value_by_value() -> None:
    from afc_hil.controllers.base import _finite_command

    assert _finite_command(1.5) and _finite_command((1.0, 2.0)) and _finite_command({"force": 1.0, "torque": 0.0})
    assert not _finite_command((1.0, float("nan")))
    assert not _finite_command({"force": float("inf")})
    assert not _finite_command(float("nan"))

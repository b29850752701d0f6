"""The optional compiled path (numba, ``AFC_HIL_COMPILED=1``) gives the Python laws' numbers bit
for bit: every experiment, in every condition and disturbance, run both ways, every recorded
value compared as its 64 bits (afc_hil.controllers.compiled, docs/performance.md)."""

from pathlib import Path

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS
from afc_hil.controllers.base import ConfigError
from afc_hil.controllers.compiled import ENVIRONMENT_VARIABLE, compiled_requested
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from tests.same_bits import assert_same_bits

ROOT = Path(__file__).resolve().parents[2]
CASES = [(path.name, cond, dist) for path in sorted((ROOT / "experiments").glob("*.toml"))
         for exp in [load_experiment(path)] for cond in exp.conditions_available for dist in exp.disturbances_for(cond)]
#: The laws with a compiled kernel (a test below checks that they use it).
COMPILED = ("rip_iafc", "rip_iafc_known")


def _run(monkeypatch, flag: str, name: str, cond: str, dist: str):
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, flag)
    return run_experiment(load_experiment(ROOT / "experiments" / name), cond, dist, backend="fmu2")


@pytest.mark.parametrize("name, cond, dist", CASES)
def test_the_compiled_path_records_the_python_paths_numbers_bit_for_bit(monkeypatch, name, cond, dist):
    pytest.importorskip("numba")
    python, compiled = (_run(monkeypatch, flag, name, cond, dist) for flag in ("0", "1"))
    assert_same_bits(python, compiled)


@pytest.mark.parametrize("cid", COMPILED)
def test_a_law_with_a_kernel_uses_it_when_asked_and_only_then(monkeypatch, cid):
    pytest.importorskip("numba")
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "1")
    assert CONTROLLERS.get(cid)()._kernel is not None
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "0")
    assert CONTROLLERS.get(cid)()._kernel is None
    monkeypatch.delenv(ENVIRONMENT_VARIABLE)
    assert CONTROLLERS.get(cid)()._kernel is None


def test_the_compiled_adapted_matrices_and_lyapunov_are_the_pythons(monkeypatch):
    pytest.importorskip("numba")
    laws = {}
    for flag in ("0", "1"):
        monkeypatch.setenv(ENVIRONMENT_VARIABLE, flag)
        law = laws[flag] = CONTROLLERS.get("rip_iafc")()
        for k in range(200):  # near upright, every rule's neighbourhood, so A adapts
            law.balance((0.3 * np.sin(0.05 * k), 0.5 * np.cos(0.07 * k), 0.0, 0.2 * np.sin(0.03 * k)))
    python, compiled = laws["0"], laws["1"]
    assert python.A_alpha != [[0.0, python.prior.a2, -python.prior.a1, python.prior.a3]] * 5  # it adapted
    assert compiled.A_alpha == python.A_alpha and compiled.A_beta == python.A_beta
    assert compiled.law_diagnostics() == python.law_diagnostics()
    rows = ([0.0, 60.0, -1.0, 5.0], [-40.0, 0.0, 0.0, 0.0])
    assert compiled.lyapunov(0.1, *rows) == python.lyapunov(0.1, *rows)


def test_a_bad_switch_value_is_one_clear_error(monkeypatch):
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "yes")
    with pytest.raises(ConfigError, match=f"{ENVIRONMENT_VARIABLE} must be 0 or 1, got 'yes'"):
        compiled_requested()
    with pytest.raises(ConfigError, match="must be 0 or 1"):
        CONTROLLERS.get("rip_iafc")()


def test_asked_for_without_numba_says_how_to_install_it(monkeypatch):
    import sys

    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "1")
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba -> ModuleNotFoundError
    monkeypatch.delitem(sys.modules, "afc_hil.controllers.rotary_pendulum.iafc_compiled", raising=False)
    with pytest.raises(ConfigError, match=r"needs numba: pip install 'afc-hil\[compiled\]'"):
        CONTROLLERS.get("rip_iafc")()

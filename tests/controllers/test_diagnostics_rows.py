"""A controller's ``diagnostics_row()`` (the master's per-tick row without the dicts,
afc_hil/controllers/base.py) holds ``diagnostics()``' values in its keys' order at every tick of
every experiment whose controller has one, on the Python path and on the compiled one."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from afc_hil.controllers.compiled import ENVIRONMENT_VARIABLE
from afc_hil.experiment import runner
from afc_hil.experiment.loading import load_experiment, make_controller
from afc_hil.experiment.runner import run_experiment
from afc_hil.loop.errors import RunError

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted(p.name for p in (ROOT / "experiments").glob("*.toml")
               if hasattr(make_controller(load_experiment(p), "implementation"), "diagnostics_row"))


def _same(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))


class _Checked:
    """Wraps a controller's ``diagnostics_row`` and compares it with its dict at every tick."""

    def __init__(self, controller) -> None:
        self.controller, self.row_of, self.ticks, self.wrong = controller, controller.diagnostics_row, 0, []
        self.names = tuple(controller.diagnostics())

    def __call__(self) -> tuple[float, ...]:
        row = self.row_of()
        as_dict = self.controller.diagnostics()
        if tuple(as_dict) != self.names or not _same(row, tuple(as_dict.values())):
            self.wrong.append((self.ticks, row, as_dict))
        self.ticks += 1
        return row


@pytest.mark.parametrize("compiled", ["0", "1"])
@pytest.mark.parametrize("name", FILES)
def test_the_row_is_the_dicts_values_in_order_at_every_tick(monkeypatch, name, compiled):
    if compiled == "1":
        pytest.importorskip("numba")
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, compiled)
    made = []
    monkeypatch.setattr(runner, "make_controller", lambda *a: _with(made, lambda c: _Checked(c), *a))
    data = run_experiment(load_experiment(ROOT / "experiments" / name), "implementation", "nominal", backend="fmu2")
    (checked,) = made
    assert checked.ticks == len(data.channel("/control")["t"]) > 100
    assert checked.wrong == []
    assert tuple(data.channel("/controller/diagnostics")) == ("t", *checked.names)


def test_a_row_of_the_wrong_length_stops_the_run_naming_the_keys(monkeypatch):
    monkeypatch.setattr(runner, "make_controller", lambda *a: _with([], lambda c: lambda: (1.0,), *a))
    with pytest.raises(RunError, match=r"gave 1 diagnostics values for its 7 keys \['balancing'"):
        run_experiment(load_experiment(ROOT / "experiments" / "p97_rip_lqr.toml"), "implementation", "nominal",
                       backend="fmu2")


def _with(made: list, row_of, *args):
    """The experiment's controller, its ``diagnostics_row`` replaced by ``row_of(controller)``."""
    controller = make_controller(*args)
    controller.diagnostics_row = row_of(controller)
    made.append(controller.diagnostics_row)
    return controller

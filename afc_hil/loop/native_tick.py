"""The co-simulation tick's glue in C: ticks 1 … n−1 of :func:`~afc_hil.loop.master.run_loop`
in one native call, for a loop whose instruments it knows.

Why it exists: with the plant and the controller replayed, a tick of the bench's own work was
~20 small Python calls (the two sides, the instruments, the rows: docs/performance.md, round
9), 1.8–1.9 µs on a calm host and 3.7–5.0 in its slow spells, against the issue's ≤ 3 µs.
``c/native_tick.c`` does the same steps in the same order with the same arithmetic (its
header says which), and calls back into Python for what is not the bench's glue: the plant's
``outputs`` and ``step``, the scenario's events, the reference, the controller's ``update``,
``diagnostics_row`` (or its dict, :meth:`~afc_hil.loop.controller_side.ControllerSide.diagnostics_of_dicts`)
and ``mode``, the reference units, every observer, the progress.

It takes a loop (:func:`native_ticks` says why not, else gives the runner):

* one plant input (a float command, or a DAC's code);
* each sensor chain empty (the plant's value as it is) or one
  :class:`~plant_emulators.instruments.encoder.OpticalEncoder`;
* the actuator chain a :class:`~plant_emulators.instruments.converters.Dac`, a
  :class:`~plant_emulators.instruments.nonlinear.Saturation`, both in that order, or nothing;
which covers the pendulum's and the cart-pole's experiments in both conditions and the tank's
ideal conditions; any other loop (the tank's float and ADC in implementation, the ball and
beam's photodiodes, several inputs) runs the Python tick,
and so does every loop with ``AFC_HIL_NATIVE_TICK=0`` or where the helper cannot be built.
Tick 0 (the calibration) always runs in Python. A value the C path does not take (a NaN or an
infinity into an instrument, a command that is not a float) goes to the instrument's own
method, so the same error is raised, naming the same tick and side.

The helper is built once into the FMU folder like the fused step
(:mod:`plant_emulators.fmu.native_library`), against this interpreter's headers, and loaded with
:class:`ctypes.PyDLL`. The same numbers as the Python tick, bit for bit:
``tests/loop/test_native_tick.py`` compares every experiment's rows both ways.
"""

from __future__ import annotations

import ctypes
import os
import sysconfig
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

from afc_hil.controllers.base import ConfigError, Reference
from afc_hil.loop.controller_side import ControllerSide
from afc_hil.loop.errors import CONTROLLER, OBSERVER, RIG, RunError
from afc_hil.loop.rig import RigSide
from plant_emulators.fmu.native_library import build_and_load, native_path
from plant_emulators.fmu.stamped import FmuBuildError
from plant_emulators.instruments.converters import Dac
from plant_emulators.instruments.encoder import OpticalEncoder
from plant_emulators.instruments.nonlinear import Saturation

__all__ = ["SWITCH", "NativeTicks", "native_ticks", "unavailable_reason"]

SOURCE = Path(__file__).resolve().parent / "c" / "native_tick.c"
#: Set to "0" to run every tick in Python (an A/B, or to rule the helper out).
SWITCH = "AFC_HIL_NATIVE_TICK"
#: The side of a status's index (c/native_tick.c's SIDE_*).
SIDES = (RIG, CONTROLLER, OBSERVER)
_PYTHON_INCLUDE = Path(sysconfig.get_paths()["include"])


@lru_cache(maxsize=None)
def _load(target: Path) -> tuple[ctypes.PyDLL | None, str]:
    """(the library at ``target``, "") or (None, why not), built if missing or stale, loaded once."""
    try:
        headers = tuple(_PYTHON_INCLUDE / name for name in ("Python.h", "patchlevel.h", "pyconfig.h"))
        lib = build_and_load(target, (SOURCE,), (_PYTHON_INCLUDE,), (Path(__file__), *headers), "native tick",
                             loader=ctypes.PyDLL)
    except (OSError, FmuBuildError) as exc:
        return None, f"{target}: {exc}"
    fn = lib.afc_native_ticks
    fn.argtypes, fn.restype = (ctypes.py_object, ctypes.c_long), ctypes.py_object
    return lib, ""


def _library() -> tuple[ctypes.PyDLL | None, str]:
    """The helper (built and loaded once), or None and why; ConfigError for a bad switch value."""
    flag = os.environ.get(SWITCH, "1")
    if flag not in ("0", "1"):
        raise ConfigError(f"{SWITCH} must be 0 or 1, got {flag!r}")
    if flag == "0":
        return None, f"{SWITCH}=0"
    return _load(native_path(None, "native_tick"))


def unavailable_reason() -> str:
    """Why the helper is not used ("" when it is)."""
    return _library()[1]


class NativeTicks:
    """Ticks k0 … n−1 of one armed loop in one native call (made by :func:`native_ticks`)."""

    def __init__(self, fn, rig: RigSide, ctrl: ControllerSide, ref_index: int, to_units: Callable[[float], float],
                 record: tuple[Callable[[float, tuple], None], ...], n: int, dt: float,
                 progress: Callable[[float], None] | None) -> None:
        self._fn, self._rig, self._ctrl = fn, rig, ctrl
        self._ref_index, self._to_units, self._record = ref_index, to_units, record
        self._n, self._dt, self._progress = n, dt, progress
        self._status: list = [0, 0, None]

    def run(self, k0: int) -> None:
        """Ticks ``k0`` … n−1 (after tick 0 ran in Python: the encoders have their start).

        Raises what the tick raised; :meth:`where` then says at which tick and on which side.
        """
        try:
            self._fn(self._plan(), k0)
        finally:
            if self._status[2] is not None:
                self._rig.outputs = self._status[2]

    def where(self) -> tuple[int, str]:
        """(tick, side) of the last :meth:`run`'s end or failure."""
        return self._status[0], SIDES[self._status[1]]

    def _plan(self) -> tuple:
        rig, ctrl, plant = self._rig, self._ctrl, self._rig.plant
        controller = ctrl.controller
        sensors = tuple(_sensor(path.name, path.output_index, rig_split, ctrl_split)
                        for (path, rig_split), (_, ctrl_split) in zip(rig._sensors, ctrl._sensors, strict=True))
        return (plant.outputs, plant.step, rig.scenario, plant, sensors, _actuator(rig, ctrl), ctrl.reference,
                Reference, controller.update, getattr(controller, "diagnostics_row", None) or ctrl.diagnostics_of_dicts(),
                controller, len(ctrl.diagnostics_names), self._to_units, self._ref_index, self._record,
                self._progress, self._n, float(self._dt), self._status, ctrl.refuse_diagnostics_row)


def native_ticks(rig: RigSide, ctrl: ControllerSide, ref_index: int, to_units: Callable[[float], float],
                 record: tuple[Callable[[float, tuple], None], ...], n: int, dt: float,
                 progress: Callable[[float], None] | None) -> tuple[NativeTicks | None, str]:
    """(the native runner of this loop's ticks, "") or (None, why the Python tick runs them)."""
    lib, why = _library()
    if lib is None:
        return None, why
    why = _refusal(rig, ctrl)
    if why:
        return None, why
    return NativeTicks(lib.afc_native_ticks, rig, ctrl, ref_index, to_units, record, n, dt, progress), ""


def _refusal(rig: RigSide, ctrl: ControllerSide) -> str:
    """Why the C tick does not take this loop ("" when it does)."""
    if ctrl.inputs is not None or rig._several:
        return "several plant inputs"
    for (path, split), (_, mine) in zip(rig._sensors, ctrl._sensors, strict=True):
        if split.front or split.tail or not (split.reader is None or type(split.reader) is OpticalEncoder):
            return f"sensor {path.name!r}: its chain is not empty nor one encoder"
    (_, chain, split), = rig._actuators
    kinds = tuple(type(i) for i in chain.instruments)
    if kinds not in ((), (Dac,), (Saturation,), (Dac, Saturation)):
        return f"the actuator chain {[k.__name__ for k in kinds]} is not a DAC and a saturation"
    floats = [i.lo for i in chain.instruments] + [i.hi for i in chain.instruments]
    if any(type(v) is not float for v in floats):
        return "the actuator's limits are not floats"
    return ""


def _sensor(name: str, index: int, rig_split, ctrl_split) -> tuple:
    """c/native_tick.c's sensor: (name, output index, encoder?, origin, step, phase, zero, step_c, read)."""
    enc = rig_split.reader
    if enc is None:
        return (name, index, False, 0.0, 1.0, 0.0, 0.0, 1.0, None)
    conv = ctrl_split.converter
    origin, step, phase = enc._origin, enc._step, enc._phase
    values = (origin, step, phase, conv._zero, conv._step)
    if any(type(v) is not float for v in values) or enc._cycled_from is not None:
        raise RunError(f"sensor {name!r}: the encoder has no start to count from (tick 0 did not run)")
    return (name, index, True, *values, enc.read)


def _actuator(rig: RigSide, ctrl: ControllerSide) -> tuple:
    """c/native_tick.c's actuator: (dac?, saturation?, the code's lo, q, top, the volts' lo, q,
    the saturation's lo, hi, the controller's Dac.read, the rig's whole chain or None)."""
    (_, chain, split), = rig._actuators
    coder, decoder = ctrl._code.__self__ if ctrl._code is not None else None, split.decoder
    sat = split.rest[0] if split.rest else None  # after the DAC, or the whole chain without one
    dac = (coder._q, float(coder._top), coder.lo) if coder is not None else (1.0, 1.0, 0.0)
    volts = (decoder.lo, decoder._q) if decoder is not None else (0.0, 1.0)
    application = split.application() if chain.instruments else None
    return (coder is not None, sat is not None, dac[2], dac[0], dac[1], *volts,
            sat.lo if sat is not None else 0.0, sat.hi if sat is not None else 0.0,
            ctrl._code, application)

"""The controller's side of the tick: raw readings converted by each instrument's own
conversion, the reference at t, ``controller.update``, the raw command.

One tick k (t = k·dt) on the controller::

    (tick 0: side.calibrate(calibration) first)
    command, record = side.control(k, readings)

``command`` crosses back to the rig (the float u, or the DAC code when the actuator chain
opens with a DAC; for a plant with several inputs a tuple of them in input order, from a
controller that returns a tuple in that order or a mapping by input name); ``record`` is the controller's part of the tick's rows
(:data:`~afc_hil.loop.rows.ControllerRecord`). Everything in and out is a plain value, so the
controller can run in its own process; its instruments are its own copies, built from the
same configuration (nothing is shared with the rig by reference).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from numbers import Real
from types import FunctionType
from typing import NoReturn

from afc_hil.controllers.base import Controller, Reference
from plant_emulators.instruments import Chain, instrument_rng
from plant_emulators.instruments.split import ActuatorSplit, SensorSplit

from afc_hil.loop import fanout
from afc_hil.loop.commands import commands_in_order
from afc_hil.loop.errors import RunError
from afc_hil.loop.messages import Calibration, Command, Measurement
from afc_hil.loop.references import ReferenceFn
from afc_hil.loop.rows import ControllerRecord
from afc_hil.loop.wiring import ActuatorPath, Loop, SensorPath, actuator_paths, chain_paths, input_names, sensor_prefix
from afc_hil.sessions.data import values_at


class ControllerSide:
    """The controller and the conversions on the controller's end of the bus.

    Parameters
    ----------
    controller : Controller
    sensors : sequence of SensorPath
        In the order of the measurement's readings (``output_index`` is not used here).
    actuator : Chain or sequence of ActuatorPath
        The actuator chain, or each input's (``Loop.actuator``; only a DAC in first place is
        the controller's).
    reference : ReferenceFn
        t -> (value, rate, accel).
    period_s : float
    seed : int
        The experiment seed (the streams of float stages after a sensor's converter).
    """

    def __init__(self, controller: Controller, sensors: Sequence[SensorPath], actuator: Chain | Sequence[ActuatorPath],
                 reference: ReferenceFn, period_s: float, seed: int) -> None:
        self.controller = controller
        self.reference = reference
        self.period_s = period_s
        self.seed = seed
        #: The sensor names, in reading order (the keys the controller reads).
        self.names = tuple(s.name for s in sensors)
        self._sensors = tuple((s, SensorSplit.of(s.chain)) for s in sensors)
        #: The plant's input names when it has several (None: one input, one number).
        self.inputs = input_names(actuator)
        self._dacs = tuple((prefix, ActuatorSplit.of(chain).coder) for prefix, chain in actuator_paths(actuator))
        self._observe = _observation(self.names, tuple(split for _, split in self._sensors))
        dacs = tuple(dac for _, dac in self._dacs)
        #: One input: the DAC's ``(u, t) -> code`` (None: u crosses); several: None.
        self._code = dacs[0].read if self.inputs is None and dacs[0] is not None else None
        #: Several inputs: ``(u, t) -> (raw commands, u in input order)``; one: None.
        self._commands = _commands_of(self.inputs, dacs) if self.inputs is not None else None
        self._calibrated = False
        self._diag_names: tuple[str, ...] = ()
        self._diag_values = values_at(())

    @classmethod
    def of(cls, loop: Loop) -> "ControllerSide":
        """The controller's side of ``loop``."""
        return cls(loop.controller, loop.sensors, loop.actuator, loop.reference, loop.period_s, loop.seed)

    @property
    def diagnostics_names(self) -> tuple[str, ...]:
        """The diagnostics keys, fixed at :meth:`reset`."""
        return self._diag_names

    @property
    def safe_command(self) -> int | float | tuple:
        """The raw command of the controller's ``safe_output`` (0 V, pumps off, zero force): what
        the rig's watchdog applies when commands stop (several inputs: a number is every input's)."""
        u = self.controller.safe_output
        if self.inputs is not None and isinstance(u, Real):
            u = (u,) * len(self.inputs)
        if self._commands is not None:
            return self._commands(u, 0.0)[0]
        return self._code(u, 0.0) if self._code is not None else u

    def reset(self) -> None:
        """Start afresh: controller reset, its instruments on their own streams, calibration to come."""
        self.controller.reset()
        for sensor, split in self._sensors:
            mine = split.controller_instruments()
            paths = chain_paths(sensor_prefix(sensor.name), sensor.chain)
            for instrument, path in zip(mine, paths[len(paths) - len(mine):], strict=True):
                instrument.reset(instrument_rng(self.seed, path))
        for prefix, dac in self._dacs:
            if dac is not None:
                dac.reset(instrument_rng(self.seed, f"{prefix}/{dac.kind}#0"))
        self._diag_names = tuple(self.controller.diagnostics())
        self._diag_values = values_at(self._diag_names)
        self._calibrated = False
        self.control = self._armed()

    def calibrate(self, calibration: Calibration) -> None:
        """Take the rig's power-on constants (tick 0's measurement) into the conversions."""
        calibration = tuple(calibration)
        if len(calibration) != len(self._sensors):
            raise RunError(f"calibration has {len(calibration)} entries for {len(self._sensors)} sensors")
        for (sensor, split), values in zip(self._sensors, calibration):
            if split.converter is not None:
                split.converter.calibrate(values)
            elif tuple(values):
                raise RunError(f"sensor {sensor.name!r} has no converter to calibrate, got {tuple(values)!r}")
        self._calibrated = True

    # reset() replaces control on the instance by a closure over locals (the hot path: no
    # attribute look-ups per tick); this one says what it does, and that reset comes first.
    def control(self, k: int, readings: Sequence[int | float]) -> tuple[int | float | tuple, ControllerRecord]:
        """Tick ``k``: readings -> values -> u (-> DAC code); returns (command, record) (several
        inputs: the commands and u as tuples in input order)."""
        raise RuntimeError("ControllerSide.reset() must come before the first tick")

    def _armed(self):
        side, ctrl, reference, dt = self, self.controller, _bound_call(self.reference), self.period_s
        update, observe = ctrl.update, self._observe
        row_of = getattr(ctrl, "diagnostics_row", None)  # optional: Controller.diagnostics says
        dict_row = self.diagnostics_of_dicts()
        code, commands_of = self._code, self._commands
        n_diag = len(self._diag_names)
        # The Reference handed over is made anew only when a value is not the very same float
        # object as the last tick's (a constant reference hands the same ones every tick): a
        # frozen dataclass costs about 1 us to make, and an identical object is the same value.
        last = Reference(math.nan, math.nan, math.nan)
        last_value = last_rate = last_accel = None

        def control(k: int, readings: Sequence[int | float]):
            nonlocal last, last_value, last_rate, last_accel
            if not k and not side._calibrated:
                raise RuntimeError("ControllerSide.control(0, ...) before calibrate(): tick 0's calibration is missing")
            t = k * dt
            values, sensors = observe(readings, t)
            ref = reference(t)
            r_value, r_rate, r_accel = ref
            if r_value is not last_value or r_rate is not last_rate or r_accel is not last_accel:
                last, last_value, last_rate, last_accel = Reference(r_value, r_rate, r_accel), r_value, r_rate, r_accel
            u = update(k, t, sensors, last)
            if row_of is not None:  # the values in the keys' order, without a dict
                diag_row = row_of()
                if len(diag_row) != n_diag:
                    side.refuse_diagnostics_row(diag_row)
            else:
                diag_row = dict_row()
            if commands_of is not None:
                command, u = commands_of(u, t)
                return command, (values, ref, u, ctrl.mode, diag_row)
            return (u if code is None else code(u, t)), (values, ref, u, ctrl.mode, diag_row)

        return control

    def refuse_diagnostics_row(self, row: Sequence) -> NoReturn:
        """Raise the RunError for a ``diagnostics_row`` whose length is not the keys' count."""
        raise RunError(f"controller {self.controller.id!r} gave {len(row)} diagnostics values for its "
                       f"{len(self._diag_names)} keys {list(self._diag_names)}")

    def diagnostics_of_dicts(self) -> Callable[[], tuple]:
        """``() -> row``: the controller's ``diagnostics()`` dict as its values in the keys' order
        fixed at :meth:`reset` (for a controller without ``diagnostics_row``); RunError if the
        keys changed."""
        ctrl, diagnostics, n_diag, diag_values = self.controller, self.controller.diagnostics, len(self._diag_names), \
            self._diag_values

        def row() -> tuple:
            diag = diagnostics()
            try:
                if len(diag) != n_diag:
                    raise KeyError
                return diag_values(diag)
            except KeyError:
                raise RunError(f"controller {ctrl.id!r} changed its diagnostics keys to {sorted(diag)}") from None

        return row

    def receive(self, measurement: Measurement) -> tuple[Command, ControllerRecord]:
        """:meth:`control` for a bus message (calibrating first when it carries the calibration)."""
        if measurement.calibration is not None:
            self.calibrate(measurement.calibration)
        command, record = self.control(measurement.k, measurement.readings)
        return Command(measurement.k, command), record


def _bound_call(fn: Callable) -> Callable:
    """``fn`` itself, or for an instance of a class with a Python ``__call__`` (a
    :class:`~afc_hil.loop.references.Constant`) its bound ``__call__``: the same call, ~35 ns
    quicker than calling the instance."""
    call = getattr(type(fn), "__call__", None)
    return fn.__call__ if isinstance(call, FunctionType) else fn


def _observation(names: tuple[str, ...], splits: Sequence[SensorSplit]) -> fanout.Observation:
    """``(raw, t) -> (values, {name: value})``: each converter's own ``convert(raw)`` when no
    float stage follows any converter, else each sensor's ``(raw, t) -> value``."""
    conversions = [split.conversion() for split in splits]
    if all(c is None for c in conversions):
        return fanout.observation(names, None, timed=False)
    if all(not split.tail for split in splits):
        return fanout.observation(names, [s.converter.convert if s.converter is not None else None for s in splits],
                                  timed=False)
    return fanout.observation(names, conversions, timed=True)


def _commands_of(inputs: tuple[str, ...], dacs: Sequence):
    """Several inputs: ``(u, t) -> (raw commands, u in input order)``: u put in input order
    (:func:`commands_in_order`), each command through its DAC when its chain opens with one."""
    codes = tuple(dac.read if dac is not None else None for dac in dacs)

    def commands(u, t):
        us = commands_in_order(u, inputs)
        return tuple(v if code is None else code(v, t) for code, v in zip(codes, us)), us

    return commands

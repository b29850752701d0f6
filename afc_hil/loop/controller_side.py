"""The controller's side of the tick: raw readings converted by each instrument's own
conversion, the reference at t, ``controller.update``, the raw command.

One tick k (t = k·dt) on the controller::

    (tick 0: side.calibrate(calibration) first)
    command, record = side.control(k, readings)

``command`` crosses back to the rig (the float u, or the DAC code when the actuator chain
opens with a DAC); ``record`` is the controller's part of the tick's rows
(:data:`~afc_hil.loop.rows.ControllerRecord`). Everything in and out is a plain value, so the
controller can run in its own process; its instruments are its own copies, built from the
same configuration (nothing is shared with the rig by reference).
"""

from __future__ import annotations

import operator
from collections.abc import Sequence

from afc_hil.controllers.base import Controller, Reference
from plant_emulators.instruments import Chain, instrument_rng
from plant_emulators.instruments.split import ActuatorSplit, SensorSplit

from afc_hil.loop.errors import RunError
from afc_hil.loop.messages import Calibration, Command, Measurement
from afc_hil.loop.references import ReferenceFn
from afc_hil.loop.rows import ControllerRecord
from afc_hil.loop.wiring import ACTUATOR_PREFIX, Loop, SensorPath, chain_paths, sensor_prefix
from afc_hil.sessions.data import values_at


class ControllerSide:
    """The controller and the conversions on the controller's end of the bus.

    Parameters
    ----------
    controller : Controller
    sensors : sequence of SensorPath
        In the order of the measurement's readings (``output_index`` is not used here).
    actuator : Chain
        The actuator chain (only a DAC in first place is the controller's).
    reference : ReferenceFn
        t -> (value, rate, accel).
    period_s : float
    seed : int
        The experiment seed (the streams of float stages after a sensor's converter).
    """

    def __init__(self, controller: Controller, sensors: Sequence[SensorPath], actuator: Chain,
                 reference: ReferenceFn, period_s: float, seed: int) -> None:
        self.controller = controller
        self.reference = reference
        self.period_s = period_s
        self.seed = seed
        #: The sensor names, in reading order (the keys the controller reads).
        self.names = tuple(s.name for s in sensors)
        self._sensors = tuple((s, SensorSplit.of(s.chain)) for s in sensors)
        self._dac = ActuatorSplit.of(actuator).coder
        self._converts, self._converts_at = _conversions(tuple(split for _, split in self._sensors))
        self._command = self._dac.read if self._dac is not None else None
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
    def safe_command(self) -> int | float:
        """The raw command of the controller's ``safe_output`` (0 V, pumps off, zero force): what
        the rig's watchdog applies when commands stop."""
        u = self.controller.safe_output
        return self._command(u, 0.0) if self._command is not None else u

    def reset(self) -> None:
        """Start afresh: controller reset, its instruments on their own streams, calibration to come."""
        self.controller.reset()
        for sensor, split in self._sensors:
            mine = split.controller_instruments()
            paths = chain_paths(sensor_prefix(sensor.name), sensor.chain)
            for instrument, path in zip(mine, paths[len(paths) - len(mine):], strict=True):
                instrument.reset(instrument_rng(self.seed, path))
        if self._dac is not None:
            self._dac.reset(instrument_rng(self.seed, f"{ACTUATOR_PREFIX}/{self._dac.kind}#0"))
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
    def control(self, k: int, readings: Sequence[int | float]) -> tuple[int | float, ControllerRecord]:
        """Tick ``k``: readings -> values -> u (-> DAC code); returns (command, record)."""
        raise RuntimeError("ControllerSide.reset() must come before the first tick")

    def _armed(self):
        side, ctrl, reference, dt, names = self, self.controller, self.reference, self.period_s, self.names
        update, diagnostics = ctrl.update, ctrl.diagnostics
        converts, converts_at = self._converts, self._converts_at
        n_diag, diag_values, command_of, call = len(self._diag_names), self._diag_values, self._command, operator.call

        def control(k: int, readings: Sequence[int | float]) -> tuple[int | float, ControllerRecord]:
            if not k and not side._calibrated:
                raise RuntimeError("ControllerSide.control(0, ...) before calibrate(): tick 0's calibration is missing")
            t = k * dt
            if converts_at is not None:
                values = tuple(map(call, converts_at, readings, (t,) * len(names)))
            elif converts is not None:
                values = tuple(map(call, converts, readings))
            else:
                values = tuple(readings)
            ref = reference(t)
            r_value, r_rate, r_accel = ref
            u = update(k, t, dict(zip(names, values)), Reference(r_value, r_rate, r_accel))
            diag = diagnostics()
            try:
                if len(diag) != n_diag:
                    raise KeyError
                diag_row = diag_values(diag)
            except KeyError:
                raise RunError(f"controller {ctrl.id!r} changed its diagnostics keys to {sorted(diag)}") from None
            return (u if command_of is None else command_of(u, t)), (values, ref, u, ctrl.mode, diag_row)

        return control

    def receive(self, measurement: Measurement) -> tuple[Command, ControllerRecord]:
        """:meth:`control` for a bus message (calibrating first when it carries the calibration)."""
        if measurement.calibration is not None:
            self.calibrate(measurement.calibration)
        command, record = self.control(measurement.k, measurement.readings)
        return Command(measurement.k, command), record


def _conversions(splits: Sequence[SensorSplit]) -> tuple[tuple | None, tuple | None]:
    """``(converts, converts_at)``: both None when every reading is its value; else ``converts``,
    each sensor's ``raw -> value`` (its converter's own ``convert``) when no float stage follows a
    converter; else ``converts_at``, each sensor's ``(raw, t) -> value``."""
    conversions = [split.conversion() for split in splits]
    if all(c is None for c in conversions):
        return None, None
    if all(not split.tail for split in splits):
        return tuple(split.converter.convert if split.converter is not None else _as_is for split in splits), None
    return None, tuple(c if c is not None else _as_is_at for c in conversions)


def _as_is(raw):
    return raw


def _as_is_at(raw, t):
    return raw

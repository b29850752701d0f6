"""The fixed-step co-simulation master (libcosim's "algorithm"): the controller at its period,
the plant stepped by exactly that period between ticks, instruments in the sensor and
actuator paths, observers that only watch, scenario events the only thing that changes values.

The tick is cut where a lab's bus would be, into two objects that exchange plain values only
(:mod:`afc_hil.loop.messages`), so either can run in another process:

* :class:`~afc_hil.loop.rig.RigSide`: scenario events, the plant, the sensors' instruments up
  to their raw readings (the output of each chain's last digital stage: encoder counts,
  photodiode index, ADC code; a float for a chain with none), the actuator's instruments;
* :class:`~afc_hil.loop.controller_side.ControllerSide`: each reading converted by its
  instrument's own conversion, the reference, the controller, the raw command (u, or the DAC
  code when the actuator chain opens with a DAC).

One tick k (t = k·dt, the tick index is the clock, never a running float sum)::

    rig         1. apply the scenario events due at k
                2. y = plant.outputs()
                3. readings = each sensor's chain up to its raw reading     -> Measurement(k, readings)
                   (tick 0: with the calibration, e.g. the encoder's y0)
    controller  4. values = each reading converted (then any float stage after the converter)
                5. the reference (value, rate, accel) at t
                6. u = controller.update(k, t, values, reference); diagnostics
                7. command = u, or the DAC's code of u                       -> Command(k, command)
    rig         8. u_applied = the actuator chain applied to the command
    (observers) 9. one row per channel to every observer (:mod:`afc_hil.loop.rows`)
    rig        10. plant.step(u_applied, dt)

Co-simulation (:func:`run_loop`) joins the two sides by a direct call, in this order; the
rig issue's lockstep joins them by a bus with the same values, real time by a bus and a clock.

Errors (:mod:`afc_hil.loop.errors`): an expected type (PlantError, InstrumentError, ...)
stops the run with a one-line :class:`RunError` naming the tick, the time and the side; any
other exception is a bug and propagates as itself, with the tick, the time and the side in a
note. Every observer's ``finish()`` is called in every case.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

from afc_hil.loop.controller_side import ControllerSide
from afc_hil.loop.errors import CONTROLLER, OBSERVER, RIG, RunError, stopped
from afc_hil.loop.native_tick import NativeTicks, native_ticks
from afc_hil.loop.rig import RigSide
from afc_hil.loop.rows import row_merger
from afc_hil.loop.wiring import ActuatorPath, Loop, SensorPath, chain_paths, channel_fields
from afc_hil.sessions.data import Observer, begin_finish


def run_loop(loop: Loop, observers: Sequence[Observer], metadata: Mapping[str, str],
             progress: Callable[[float], None] | None = None) -> None:
    """Run ``loop.n_ticks`` ticks, the two sides joined by a direct call, recording to ``observers``.

    An observer with a ``record_rows`` method (:class:`~afc_hil.sessions.data.RowObserver`)
    gets each tick as one tuple of value tuples, in the order of :func:`channel_fields`; any
    other gets ``record(t, messages)`` with a dict per channel.

    Raises
    ------
    RunError
        If the plant, an instrument, the controller's settings or an observer's file refuse
        (an expected error type); the message names the tick, the time and the side.
    Exception
        Any other exception (a bug), as itself, with the tick, the time and the side in a note.
        Every observer's ``finish()`` is called in any case.
    """
    rig, ctrl = RigSide.of(loop), ControllerSide.of(loop)
    _reset(rig, ctrl)
    fields = channel_fields(loop)
    record = tuple(_row_recorder(obs, fields) for obs in observers)
    # The C tick's helper is built (once per folder, seconds; a minute in an emulated VM) before
    # any observer starts: a run's tick deadline is armed by its observers' start.
    native, _ = native_ticks(rig, ctrl, loop.reference_output_index, loop.to_reference_units, record,
                             loop.n_ticks, loop.period_s, progress)
    started: list[Observer] = []
    try:
        for obs in observers:
            obs.start(metadata, fields)
            started.append(obs)
        _ticks(rig, ctrl, row_merger(loop.reference_output_index, loop.to_reference_units, ctrl.inputs is not None),
               record, loop.n_ticks, loop.period_s, progress, native)
    finally:
        _finish(started)


def _reset(rig: RigSide, ctrl: ControllerSide) -> None:
    side = RIG
    try:
        rig.reset()
        side = CONTROLLER
        ctrl.reset()
    except Exception as exc:
        _raise(exc, None, 0.0, side)


def _raise(exc: Exception, k: int | None, t: float, side: str):
    """Raise ``exc`` as :func:`~afc_hil.loop.errors.stopped` says (called in its except block)."""
    error = stopped(exc, k, t, side)
    if error is exc:
        raise exc
    raise error from exc


def _row_recorder(obs: Observer, fields: Mapping[str, tuple[str, ...]]) -> Callable[[float, tuple], None]:
    """``obs.record_rows``, or an adapter that turns the rows into the dicts ``obs.record`` takes."""
    record_rows = getattr(obs, "record_rows", None)
    if record_rows is not None:
        return record_rows
    layout = tuple(fields.items())
    record = obs.record

    def as_messages(t: float, rows: tuple) -> None:
        record(t, {name: dict(zip(names, row)) for (name, names), row in zip(layout, rows)})

    return as_messages


def _finish(observers: Sequence[Observer]) -> None:
    """Every observer's ``begin_finish`` (where it has one), then every ``finish`` in order;
    then the first failure is raised."""
    errors = []
    for finishing in (begin_finish, lambda obs: obs.finish()):
        for obs in observers:
            try:
                finishing(obs)
            except Exception as exc:  # every observer gets its finish(), then the first failure is raised
                errors.append(exc)
    if errors:
        raise RunError(f"an observer failed to finish: {errors[0]}") from errors[0]


def _ticks(rig: RigSide, ctrl: ControllerSide, merge, record: tuple[Callable[[float, tuple], None], ...],
           n: int, dt: float, progress: Callable[[float], None] | None, native: NativeTicks | None = None) -> None:
    """Ticks 0 … n−1: in Python, or tick 0 in Python and the rest by ``native``
    (:mod:`~afc_hil.loop.native_tick`: the same steps in C, the same numbers)."""
    first = 1 if native is not None else n
    _python_ticks(rig, ctrl, merge, record, min(first, n), n, dt, progress)
    if first < n:
        try:
            native.run(first)
        except Exception as exc:
            k, side = native.where()
            _raise(exc, k, k * dt, side)
    if progress is not None:
        progress(1.0)


def _python_ticks(rig: RigSide, ctrl: ControllerSide, merge, record: tuple[Callable[[float, tuple], None], ...],
                  end: int, n: int, dt: float, progress: Callable[[float], None] | None) -> None:
    # The hot path: the sides' bound methods as locals, no numpy; ``side`` says whose code runs
    # (a store per stage, for the error's note).
    measure, calibration, apply, step = rig.measure, rig.calibration, rig.apply, rig.step
    calibrate, control = ctrl.calibrate, ctrl.control
    every = max(n // 100, 1)
    k, side = 0, RIG
    try:
        for k in range(end):
            side = RIG
            readings = measure(k)
            side = CONTROLLER
            if not k:
                calibrate(calibration())
            command, part = control(k, readings)
            side = RIG
            u_applied = apply(k, command)
            side = OBSERVER
            rows = merge(rig.outputs, u_applied, part)
            t = k * dt
            for rec in record:
                rec(t, rows)
            side = RIG
            step()
            if progress is not None and k % every == 0:
                progress(k / n)
    except Exception as exc:
        _raise(exc, k, k * dt, side)


__all__ = ["ActuatorPath", "Loop", "RunError", "SensorPath", "chain_paths", "channel_fields", "run_loop"]

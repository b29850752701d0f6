"""The fixed-step co-simulation master (libcosim's "algorithm"): the controller at its period,
the plant stepped by exactly that period between ticks, instruments in the sensor and
actuator paths, observers that only watch, scenario events the only thing that changes values.

One tick k (t = k·dt, the tick index is the clock, never a running float sum):

1. apply the scenario events due at k;
2. read the plant's true outputs y;
3. each sensor: its output through its instrument chain;
4. the reference (value, rate, accel) at t;
5. u = controller.update(k, t, sensors, reference);
6. u_applied = the actuator chain applied to u;
7. record one message per channel to every observer;
8. plant.step(u_applied, dt).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from afc_hil.controllers.base import Controller, Reference
from plant_emulators.instruments import Chain, instrument_rng
from plant_emulators.plant import Plant

from afc_hil.loop.references import ReferenceFn
from afc_hil.loop.scenario import Scenario
from afc_hil.sessions.data import Observer, values_at


class RunError(RuntimeError):
    """A run stopped: the message names the tick, the time and the cause."""


@dataclass(frozen=True)
class SensorPath:
    """Sensor ``name``: plant output number ``output_index`` through ``chain``."""

    name: str
    output_index: int
    chain: Chain


@dataclass
class Loop:
    """Everything one run wires together (built by :mod:`afc_hil.experiment.runner` or a test).

    Attributes
    ----------
    plant, controller : Plant, Controller
    sensors : sequence of SensorPath
    actuator : Chain
    reference : ReferenceFn
        t -> (value, rate, accel).
    reference_output_index : int
        Which plant output the reference tracks.
    to_reference_units : callable
        True output -> the reference's units (wrap, diode units).
    period_s : float
    n_ticks : int
    seed : int
        Seeds every instrument (by its path, see ``instrument_rng``).
    plant_params, x0 : Mapping
        What ``plant.reset`` gets at the start of the run.
    scenario : Scenario
    """

    plant: Plant
    controller: Controller
    sensors: Sequence[SensorPath]
    actuator: Chain
    reference: ReferenceFn
    reference_output_index: int
    period_s: float
    n_ticks: int
    seed: int
    to_reference_units: Callable[[float], float] = float
    plant_params: Mapping[str, float | int] = field(default_factory=dict)
    x0: Mapping[str, float] = field(default_factory=dict)
    scenario: Scenario = field(default_factory=lambda: Scenario((), 1.0))


def reset_loop(loop: Loop) -> None:
    """Start plant, controller, instruments and scenario afresh, every stream from ``loop.seed``."""
    loop.plant.reset(loop.plant_params, loop.x0)
    loop.controller.reset()
    for s in loop.sensors:
        s.chain.reset([instrument_rng(loop.seed, p) for p in chain_paths(f"sensor/{s.name}", s.chain)])
    loop.actuator.reset([instrument_rng(loop.seed, p) for p in chain_paths("actuator", loop.actuator)])
    loop.scenario.reset()


def chain_paths(prefix: str, chain: Chain) -> list[str]:
    """Each instrument's stream path: ``<prefix>/<kind>#<how many of that kind came before>``.

    So a sensor's ADC keeps its noise stream when a float or another sensor is added.
    """
    seen: dict[str, int] = {}
    paths = []
    for instrument in chain.instruments:
        n = seen.get(instrument.kind, 0)
        seen[instrument.kind] = n + 1
        paths.append(f"{prefix}/{instrument.kind}#{n}")
    return paths


def channel_fields(loop: Loop) -> dict[str, tuple[str, ...]]:
    """The constant field names of each channel (``t`` not included), for the JSON schemas."""
    return {
        "/plant/state": tuple(loop.plant.spec.output_names),
        "/sensors": tuple(s.name for s in loop.sensors),
        "/reference": ("value", "rate", "accel", "y", "error"),
        "/control": ("u", "u_applied", "mode"),
        "/controller/diagnostics": tuple(loop.controller.diagnostics()),
    }


def run_loop(loop: Loop, observers: Sequence[Observer], metadata: Mapping[str, str],
             progress: Callable[[float], None] | None = None) -> None:
    """Run ``loop.n_ticks`` ticks, recording to ``observers``.

    An observer with a ``record_rows`` method (:class:`~afc_hil.sessions.data.RowObserver`)
    gets each tick as one tuple of value tuples, in the order of :func:`channel_fields`; any
    other gets ``record(t, messages)`` with a dict per channel.

    Raises
    ------
    RunError
        If the plant, the controller, an instrument or an observer fails; the message names
        the tick and the time. Every observer's ``finish()`` is called in any case.
    """
    try:
        reset_loop(loop)
    except Exception as exc:
        raise RunError(f"run could not start (reset before tick 0): {type(exc).__name__}: {exc}") from exc
    fields = channel_fields(loop)
    started: list[Observer] = []
    try:
        for obs in observers:
            obs.start(metadata, fields)
            started.append(obs)
        _ticks(loop, tuple(_row_recorder(obs, fields) for obs in observers), fields, progress)
    finally:
        _finish(started)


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
    errors = []
    for obs in observers:
        try:
            obs.finish()
        except Exception as exc:  # every observer gets its finish(), then the first failure is raised
            errors.append(exc)
    if errors:
        raise RunError(f"an observer failed to finish: {errors[0]}") from errors[0]


def _ticks(loop: Loop, record: tuple[Callable[[float, tuple], None], ...],
           fields: Mapping[str, tuple[str, ...]], progress: Callable[[float], None] | None) -> None:
    # The hot path: locals only, no numpy, one small dict per tick (the sensors the controller
    # reads); every channel is recorded as a tuple of values in channel_fields order.
    plant, ctrl, scenario = loop.plant, loop.controller, loop.scenario
    dt, n = loop.period_s, loop.n_ticks
    sensors = tuple((s.name, s.output_index, _callable(s.chain)) for s in loop.sensors)
    sensor_values = values_at(fields["/sensors"])
    diag_names = fields["/controller/diagnostics"]
    diag_values, n_diag = values_at(diag_names), len(diag_names)
    ref_fn, ref_idx, to_units = loop.reference, loop.reference_output_index, loop.to_reference_units
    actuator = _callable(loop.actuator)
    next_event = scenario.next_tick
    every = max(n // 100, 1)
    k, t = 0, 0.0
    try:
        for k in range(n):
            t = k * dt
            if k == next_event:
                scenario.apply(k, plant)
                next_event = scenario.next_tick
            y = plant.outputs()
            measured = {name: chain(y[i], t) for name, i, chain in sensors}
            r_value, r_rate, r_accel = ref_fn(t)
            u = ctrl.update(k, t, measured, Reference(r_value, r_rate, r_accel))
            u_applied = actuator(u, t)
            diag = ctrl.diagnostics()
            try:
                if len(diag) != n_diag:
                    raise KeyError
                diag_row = diag_values(diag)
            except KeyError:
                raise RunError(f"controller {ctrl.id!r} changed its diagnostics keys to {sorted(diag)}") from None
            y_ref = to_units(y[ref_idx])
            rows = (y if type(y) is tuple else tuple(y), sensor_values(measured),
                    (r_value, r_rate, r_accel, y_ref, r_value - y_ref), (u, u_applied, ctrl.mode), diag_row)
            for rec in record:
                rec(t, rows)
            plant.step(u_applied, dt)
            if progress is not None and k % every == 0:
                progress(k / n)
    except Exception as exc:
        raise RunError(f"run stopped at tick {k} (t = {t:.6g} s): {type(exc).__name__}: {exc}") from exc
    if progress is not None:
        progress(1.0)


def _callable(chain: Chain) -> Callable[[float, float], float]:
    """The chain itself, or its one instrument (the same numbers, one call fewer per tick)."""
    return chain.instruments[0] if len(chain) == 1 else chain


__all__ = ["Loop", "RunError", "SensorPath", "chain_paths", "channel_fields", "reset_loop", "run_loop"]

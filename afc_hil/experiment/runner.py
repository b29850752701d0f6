"""Run one experiment in one condition and disturbance: wire plant, controller, instruments,
reference and scenario into the master, and return the recorded :class:`SessionData`.

    data = run_experiment(exp, conditions="implementation", disturbance="nominal")
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import tomllib
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

import afc_hil
from afc_hil.controllers.base import ConfigError
from plant_emulators.instruments import Chain, InstrumentError, build_instrument
from plant_emulators.instruments.converters import Adc, Dac
from plant_emulators.instruments.nonlinear import Saturation
from plant_emulators.plant import Plant, make_plant

from afc_hil.experiment.conditions import Condition, released_initial
from afc_hil.experiment.loading import Experiment, ExperimentError, check_duration, make_controller
from afc_hil.experiment.schema import SchemaError
from afc_hil.experiment.user_models import StopSignalExit
from afc_hil.loop.deadline import DEFAULT_TICK_DEADLINE_S, TickDeadline, TickWatchdog
from afc_hil.loop.errors import RunError
from afc_hil.loop.master import ActuatorPath, Loop, SensorPath, run_loop
from afc_hil.loop.references import build_reference
from afc_hil.loop.scenario import Scenario, ScenarioEvent
from afc_hil.loop.seeds import check_seed, derived_seed
from afc_hil.sessions.data import Observer, Recorder, SessionData, begin_finish


def run_experiment(exp: Experiment, conditions: str = "implementation", disturbance: str = "nominal",
                   observers: Sequence[Observer] = (), duration: float | None = None, seed: int | None = None,
                   backend: str | None = None, progress: Callable[[float], None] | None = None,
                   plant: tuple[Plant, Path | None] | None = None,
                   tick_deadline_s: float | None = None) -> SessionData:
    """Run ``exp`` and return what a :class:`Recorder` saw (the observers see the same ticks).

    Parameters
    ----------
    exp : Experiment
        From :func:`~afc_hil.experiment.loading.load_experiment`.
    conditions : str
        ``"ideal"`` or ``"implementation"`` (design.md's conditions table).
    disturbance : str
        A name allowed in ``conditions`` (``nominal``, ``bolts``, ``water``, ``pump``).
    observers : sequence of Observer
        Extra observers (the MCAP writer, live metrics); ``finish()`` is always called.
    duration, seed, backend : optional
        Override the file's ``duration_s``, ``seed`` and ``[plant] backend``.
    progress : callable, optional
        Called with the fraction done (0 … 1), about a hundred times per run.
    plant : (Plant, Path or None), optional
        A plant to run on instead of a new one, with its ``.fmu``, as :func:`make_run_plant`
        gives them (a sweep worker's cached instance): the loop resets it, the caller closes it.
    tick_deadline_s : float, optional
        Wall-time seconds a tick may take (default: the file's ``[run] tick_deadline_s``, else
        :data:`~afc_hil.loop.deadline.DEFAULT_TICK_DEADLINE_S`; ``inf``: none). A tick running
        longer stops the run with a :class:`~afc_hil.loop.deadline.DeadlineExceeded` (as a
        RunError naming the tick, the time, the side and the controller).

    Raises
    ------
    ExperimentError
        For a condition, disturbance or override that does not fit the experiment.
    RunError
        If the run stops on an expected error (a plant refusing a value, an instrument's input,
        a session file), naming the tick, the time and the side (rig or controller).
    Exception
        A bug (in the bench or in a user's controller) propagates as itself, with the tick, the
        time and the side in a note (``afc_hil.loop.errors``).
    """
    deadline = tick_deadline(exp, tick_deadline_s)
    with prepared_run(exp, conditions, disturbance, duration, seed, backend, plant) as (loop, meta):
        recorder = Recorder()
        culprit = f"run of controller {exp.controller_id!r} on plant {exp.plant!r}"
        with TickWatchdog(loop.plant, loop.period_s, loop.n_ticks, deadline, culprit) as watchdog:
            try:
                run_loop(loop, armed_after_start((recorder, *observers), watchdog.arm), meta, progress)
            except StopSignalExit:  # the bench's own stop (a terminated worker): not the user's exit
                raise
            except SystemExit as exc:  # a user's module ended the process: say why, never exit silently
                raise RunError(exit_message(exc, exp, loop)) from None
        return recorder.data()


def tick_deadline(exp: Experiment, override: float | None = None) -> TickDeadline:
    """``override``, else the file's ``[run] tick_deadline_s``, else the default (1 s).

    Raises
    ------
    ExperimentError
        For a value that is not a number of seconds > 0 (``inf``: no deadline).
    """
    value, where = override, "tick_deadline_s"
    if value is None:
        table = getattr(exp, "run", None)
        if table is None:
            table = _run_table(exp.text) if "run" in exp.text else {}
        if not isinstance(table, dict) or set(table) - {"tick_deadline_s"}:
            raise ExperimentError(f"{exp.path}: [run] must be a table with only tick_deadline_s, got {table!r}")
        value, where = table.get("tick_deadline_s", DEFAULT_TICK_DEADLINE_S), f"{exp.path}: [run] tick_deadline_s"
    try:
        return TickDeadline(value)
    except ValueError as exc:
        raise ExperimentError(f"{where}: {exc}") from None


@functools.lru_cache(maxsize=64)
def _parsed(text: str) -> dict:
    return tomllib.loads(text)


def _run_table(text: str) -> object:
    """The ``[run]`` table of an experiment file's text (a copy: parsed once per text, ~0.5 ms
    of every run of a sweep or a reproduction otherwise)."""
    table = _parsed(text).get("run", {})
    return dict(table) if isinstance(table, dict) else table


def armed_after_start(observers: Sequence[Observer], arm: Callable[[], None]) -> tuple[Observer, ...]:
    """``observers`` with the last one's ``start`` followed by ``arm()`` (the ticks begin
    then); its ``record_rows``/``record`` are its own bound methods (nothing added per tick)."""
    *head, last = observers
    return (*head, _ArmAfterStart(last, arm))


class _ArmAfterStart:
    """An observer as itself, plus a call once it has started (see :func:`armed_after_start`)."""

    def __init__(self, observer: Observer, arm: Callable[[], None]) -> None:
        self._observer, self._arm = observer, arm
        for name in ("record_rows", "record"):
            if hasattr(observer, name):
                setattr(self, name, getattr(observer, name))

    def start(self, metadata, fields) -> None:
        self._observer.start(metadata, fields)
        self._arm()

    def begin_finish(self) -> None:
        begin_finish(self._observer)

    def finish(self) -> None:
        self._observer.finish()


def exit_message(exc: SystemExit, exp: Experiment, loop: Loop) -> str:
    """One line for a ``sys.exit`` raised in a run: who called it (the module, the function and
    line of the innermost frame), the tick and the time."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    code = tb.tb_frame.f_code if tb is not None else None
    where = (f"{tb.tb_frame.f_globals.get('__name__', '?')}.{code.co_name}() ({Path(code.co_filename).name}, "
             f"line {tb.tb_lineno})" if code is not None else "an unknown place")
    k = int(round(loop.plant.time / loop.period_s))
    return (f"run stopped at tick {k} (t = {k * loop.period_s:.6g} s): sys.exit({exc.code!r}) called in {where} "
            f"(controller {exp.controller_id!r}); a controller must return a command or raise, not end the process")


@contextmanager
def prepared_run(exp: Experiment, conditions: str = "implementation", disturbance: str = "nominal",
                 duration: float | None = None, seed: int | None = None,
                 backend: str | None = None,
                 plant: tuple[Plant, Path | None] | None = None) -> Iterator[tuple[Loop, dict[str, str]]]:
    """The run's :class:`Loop` and its session metadata, wired but not started; the plant is
    closed when the block ends (unless it is ``plant``, the caller's, which stays open).
    ``afc-hil run`` runs it in one process; the rig and controller nodes each build the same
    loop from the same file and keep their side of it.

    Raises
    ------
    ExperimentError
        For a condition, disturbance or override that does not fit the experiment.
    """
    cond = exp.condition(conditions)
    dist = exp.disturbance(disturbance, conditions)
    duration = exp.duration if duration is None else duration
    seed = exp.seed if seed is None else seed
    check_duration(exp, duration, "duration", conditions)  # > 0, finite, at most MAX_TICKS ticks: as afc-hil run's
    check_seed(seed, ExperimentError, f"{exp.path}: ")
    backend = backend or exp.plant_config.backend
    try:
        controller = make_controller(exp, conditions)
    except (SchemaError, ConfigError) as exc:
        raise ExperimentError(f"{exp.path}: {exc}") from None
    except StopSignalExit:
        raise
    except SystemExit as exc:
        raise ExperimentError(f"{exp.path}: [controller] {exp.controller_id!r} called sys.exit({exc.code!r}) "
                              "while it was made") from None
    owned = plant is None
    plant, fmu = make_run_plant(exp, backend) if owned else plant
    try:
        loop = _loop(exp, cond, dist, plant, controller, duration, seed)
        yield loop, metadata(exp, cond, disturbance, seed, duration, backend, fmu, loop)
    finally:
        if owned:
            plant.close()


def make_run_plant(exp: Experiment, backend: str) -> tuple[Plant, Path | None]:
    """The run's plant (the bench's back end ``backend``, or the user's FMU with its name map,
    on its own FMI version) and its ``.fmu`` (None for the Python emulator)."""
    if exp.plant_config.fmu is not None:
        from afc_hil.experiment.user_models import make_mapped_plant
        from plant_emulators.fmu.errors import FmuFileError

        try:
            plant = make_mapped_plant(exp.plant_config, backend)
        except (SchemaError, FmuFileError) as exc:
            raise ExperimentError(f"{exp.path}: {exc}") from None
        return plant, exp.plant_config.fmu
    if backend == "python":
        return make_plant(exp.plant, backend="python"), None
    from plant_emulators.fmu.locate import fmu_path

    path = fmu_path(exp.plant, int(backend[-1]))
    return make_plant(exp.plant, backend=backend, path=path), path


_make_plant = make_run_plant  # the name tests/loop/tick_wiring.py and benchmarks/master_overhead.py import


def _loop(exp: Experiment, cond: Condition, dist, plant: Plant, controller, duration: float, seed: int) -> Loop:
    names = tuple(plant.spec.output_names)
    pc = exp.plant_conditions
    try:
        sensors = [SensorPath(s.name, names.index(s.output), _chain(s.instruments, f"sensor {s.name}"))
                   for s in cond.sensors]
        actuator = _actuator(exp, cond, tuple(plant.spec.input_names))
    except InstrumentError as exc:
        raise ExperimentError(f"{exp.path}: {exc}") from None
    params = _plant_params(exp, cond, plant, seed)
    events = [ScenarioEvent(dist.at_s, dist.params, dist.name)] if dist.params else []
    return Loop(
        plant=plant, controller=controller, sensors=sensors, actuator=actuator,
        reference=build_reference(exp.reference), reference_output_index=names.index(pc.output),
        period_s=cond.period_s, n_ticks=max(round(duration / cond.period_s), 1), seed=seed,
        to_reference_units=pc.to_reference_units, plant_params=params,
        x0=released_initial(pc, exp.plant_config.initial, seed),  # the seeded hand that lets go (issue 10)
        scenario=Scenario(events, cond.period_s),
    )


def _actuator(exp: Experiment, cond: Condition, inputs: tuple[str, ...]) -> Chain | list[ActuatorPath]:
    """The one input's chain (``actuator``), or for several inputs each one's: its own from
    ``actuators`` if named there, else a chain built from ``actuator``."""
    unknown = sorted(set(cond.actuators) - set(inputs)) if len(inputs) > 1 else sorted(cond.actuators)
    if unknown:
        raise ExperimentError(f"{exp.path}: [conditions.{cond.name}.actuators] {', '.join(map(repr, unknown))}: "
                              + (f"not an input of the plant (inputs: {', '.join(inputs)})" if len(inputs) > 1
                                 else "the plant has one input: give its chain as 'actuator'"))
    if len(inputs) <= 1:
        return _chain(cond.actuator, "actuator")
    return [ActuatorPath(name, _chain(cond.actuators.get(name, cond.actuator), f"actuator {name}")) for name in inputs]


def _chain(configs, where: str) -> Chain:
    return Chain([build_instrument(c, where) for c in configs])


def _plant_params(exp: Experiment, cond: Condition, plant: Plant, seed: int) -> dict[str, float | int]:
    """The condition's parameters, then the file's true parameters, then the plant's own seed.

    A user FMU may lack a parameter a bench condition sets (``model``): it is left out and
    named in the metadata (``condition_params_not_in_fmu``).
    """
    known = plant.spec.parameter_defaults
    params = {k: v for k, v in cond.plant_params.items() if k in known or exp.plant_config.fmu is None}
    params.update(exp.plant_config.params)
    if "seed" in known and "seed" not in params:
        params["seed"] = plant_seed(seed)
    return params


def plant_seed(seed: int) -> int:
    """The plant's own Int32 ``seed`` parameter (the bolts' PRNG), derived from the experiment seed."""
    return derived_seed(seed, b"plant")


def metadata(exp: Experiment, cond: Condition, disturbance: str, seed: int, duration: float,
             backend: str, fmu: Path | None, loop: Loop) -> dict[str, str]:
    """The session's metadata (all strings), as design.md and the MCAP contract list them.

    The settling band is a rule (docs/metrics.md): ``settling_band_fraction`` (of each step's
    size) or an absolute ``settling_band`` (the file's ``[reference] settling_band``, else the
    plant's, e.g. one photodiode); the metrics apply it per step segment. ``plant_params``
    (JSON) are the parameters the plant is reset with (the condition's, then the file's, then
    the plant's own seed): the metrics read the run's true parameters there. ``input_name``,
    ``input_units`` and ``variable_units`` (JSON) come from the plant's variables table, so a
    review prints the metrics in real units.
    """
    import fmpy

    u_min, u_max = actuator_limits(loop.actuator if isinstance(loop.actuator, Chain) else loop.actuator[0].chain)
    pc = exp.plant_conditions
    meta = {
        "experiment_file": str(exp.path), "experiment_toml": exp.text, "experiment_name": exp.name,
        "plant": exp.plant, "plant_backend": "fmu" + ("3" if getattr(loop.plant, "fmi3", False) else "2")
        if exp.plant_config.fmu is not None else backend,
        "fmu_path": str(fmu) if fmu else "", "fmu_sha256": _sha256(fmu) if fmu else "",
        "controller": exp.controller_id, "conditions": cond.name, "disturbance": disturbance,
        "seed": str(seed), "period_s": repr(cond.period_s), "duration_s": repr(duration),
        "u_min": _num(u_min), "u_max": _num(u_max),
        "plant_params": json.dumps(dict(loop.plant_params), sort_keys=True),
        "output_name": pc.output, "output_units": pc.output_units,
        **pc.settling_band_metadata(exp.settling_band),
        "input_name": loop.plant.spec.input_names[0] if loop.plant.spec.input_names else "u",
        "input_units": _input_units(loop.plant.spec), "variable_units": _variable_units(loop.plant.spec),
        "afc_hil_version": afc_hil.__version__, "fmpy_version": fmpy.__version__, "numpy_version": np.__version__,
        "paper_figure": exp.paper_figure,
    }
    skipped = sorted(set(cond.plant_params) - set(loop.plant_params))
    if skipped:
        meta["condition_params_not_in_fmu"] = ", ".join(skipped)
    return meta


#: The instruments whose output is confined to their ``[lo, hi]`` (a dead zone's lo/hi is a
#: band of zero output, not a range, so it does not limit the applied input).
_OUTPUT_RANGED = (Saturation, Dac, Adc)


def actuator_limits(actuator: Chain) -> tuple[float, float]:
    """The tightest ``[lo, hi]`` of the built actuator chain's range-limiting instruments
    (saturation, converters), (−inf, inf) if there is none."""
    lo, hi = -math.inf, math.inf
    for instrument in actuator.instruments:
        if isinstance(instrument, _OUTPUT_RANGED):
            lo, hi = max(lo, float(instrument.lo)), min(hi, float(instrument.hi))
    return lo, hi


def _input_units(spec) -> str:
    inputs = spec.of("input")
    return (inputs[0].unit or "") if inputs else ""


def _variable_units(spec) -> str:
    """JSON {variable: unit} of the plant's variables table (for the metrics' units in a review)."""
    return json.dumps({v.name: v.unit for v in spec.variables if v.unit}, sort_keys=True)


def _num(x: float) -> str:
    return "inf" if x == math.inf else "-inf" if x == -math.inf else repr(x)


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


__all__ = ["make_run_plant", "metadata", "plant_seed", "run_experiment"]

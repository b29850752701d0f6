"""Experiment files (TOML): load, validate, and resolve them into what a run needs.

``load_experiment(path)`` returns a frozen :class:`Experiment` or raises
:class:`ExperimentError` with one line naming the file, the table, the key and what is wrong::

    ExperimentError: experiments/x.toml: [controller] unknown key 'gian' (did you mean 'gain'?)

docs/experiments.md describes every key.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from afc_hil.controllers.base import ConfigError, Controller
from plant_emulators.instruments import InstrumentError, build_instrument
from plant_emulators.models.base import STATE_BOUND

from afc_hil.experiment.conditions import CONDITIONS, Condition, ConditionsError, Disturbance, PlantConditions, Sensor, frozen
from afc_hil.experiment.schema import (
    MAX_DEPTH,
    SchemaError,
    check_document,
    check_keys,
    get_int,
    get_number,
    get_path_str,
    get_str,
    get_table,
    known_names,
    number_table,
    shown,
)
from afc_hil.loop.references import ReferenceError, build_reference

BACKENDS = ("python", "fmu2", "fmu3")
_TOP = ("name", "description", "paper_figure", "duration_s", "seed", "plant", "controller", "reference",
        "conditions", "disturbances", "logging", "panels", "faults", "run")


#: The largest experiment file read (bytes): the bench's own are under 5 kB.
MAX_FILE_BYTES = 1_000_000
#: The most ticks one run may have in any of its conditions: a run keeps every tick in memory
#: (the recorder's rows, then the session's columns), so 10⁷ ticks (10⁴ s at 1 ms) is the most
#: a run holds on a workstation's memory; a longer duration is refused at load.
MAX_TICKS = 10_000_000
#: The most plant substeps per controller tick (period / substep), on both back ends: the
#: bench's plants take 10 (1 ms in 10 ms) to 250 (the tank); 10⁴ keeps a tick's work bounded
#: (the FMUs refuse more than 10⁹ in doStep, which the Python back end also does).
MAX_SUBSTEPS_PER_TICK = 10_000
#: An FMI Integer parameter (``seed``, ``model``, ...) is an Int32 in both FMI versions.
INT32 = (-(2**31), 2**31 - 1)


class ExperimentError(ValueError):
    """An experiment file is missing or wrong; ``str()`` is one line naming file, key and problem."""


@dataclass(frozen=True)
class PlantConfig:
    """``[plant]``: which plant, which back end, its true parameters over the condition's."""

    name: str
    backend: str = "fmu2"
    fmu: Path | None = None
    params: Mapping[str, float | int] = field(default_factory=frozen)
    initial: Mapping[str, float] = field(default_factory=frozen)
    mapping: Mapping[str, Any] | None = None
    #: A user FMU's model description and checked mapping (user_models.CheckedFmu), read once at load.
    checked_fmu: Any = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class ControllerConfig:
    """``[controller]``: a registered ``id`` or a ``class`` import path, its params and prior."""

    id: str | None
    class_path: str | None
    python_path: Path | None
    params: Mapping[str, Any]
    prior: Mapping[str, Any] | None
    by_conditions: Mapping[str, Mapping[str, Any]] = field(default_factory=frozen)

    def values(self, conditions: str | None = None) -> dict[str, Any]:
        """What ``Controller.from_config`` gets: params (with ``[controller.conditions.<name>]``
        over them in that condition), plus ``prior`` when the file has one."""
        values = {**self.params, **self.by_conditions.get(conditions, {})}
        if self.prior is not None:
            values["prior"] = dict(self.prior)
        return values


@dataclass(frozen=True)
class Panel:
    """One panel of a paper figure: which conditions and disturbance reproduce it."""

    figure: str
    conditions: str
    disturbance: str


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file. Use :func:`load_experiment` to make one.

    Attributes
    ----------
    path, text : Path, str
        The file and its text (logged into the session's metadata).
    name, description, paper_figure : str
    duration : float
        Run length (s).
    seed : int
        Seeds every instrument and the plant's own random inputs.
    plant : str
        Plant name (``RotaryPendulum`` ... or a user plant's name).
    controller_id : str
        The registry id, or the ``class`` import path for a user controller.
    """

    path: Path
    text: str
    name: str
    description: str
    paper_figure: str
    duration: float
    seed: int
    plant_config: PlantConfig
    controller: ControllerConfig
    reference: Mapping[str, Any]
    settling_band: float | None
    plant_conditions: PlantConditions
    logging: Mapping[str, Any]
    panels: tuple[Panel, ...]
    #: The run's faults (afc_hil.faults.FaultSpec): [[faults]], spliced into the chains above.
    faults: tuple = ()

    @property
    def plant(self) -> str:
        return self.plant_config.name

    @property
    def controller_id(self) -> str:
        return self.controller.id or self.controller.class_path or ""

    @property
    def conditions_available(self) -> tuple[str, ...]:
        """Condition names this experiment can run in (``ideal``, ``implementation``)."""
        return tuple(self.plant_conditions.conditions)

    def disturbances_for(self, conditions: str) -> tuple[str, ...]:
        """The disturbances allowed in ``conditions``."""
        return self.condition(conditions).disturbances

    def condition(self, name: str) -> Condition:
        """The effective condition ``name`` (the bench's, with the file's overrides)."""
        try:
            return self.plant_conditions.condition(name)
        except ConditionsError as exc:
            raise ExperimentError(f"{self.path}: {exc}") from None

    def disturbance(self, name: str, conditions: str) -> Disturbance:
        """The effective disturbance ``name``, checked to be allowed in ``conditions``."""
        try:
            return self.plant_conditions.disturbance(name, conditions)
        except ConditionsError as exc:
            raise ExperimentError(f"{self.path}: {exc}") from None


def load_experiment(path: str | Path, *, check_controller: bool = True) -> Experiment:
    """Read and validate an experiment file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    check_controller : bool
        Also resolve the controller and build it from its parameters (so a typo in them
        fails here). False skips only that, e.g. to check a file whose controller is not
        registered yet.

    Raises
    ------
    ExperimentError
        One line: ``<path>: [<table>] <what is wrong>``.
    """
    path = Path(path)
    text = _read_text(path)
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ExperimentError(f"{path}: not valid TOML here: arrays or tables nest deeper than the reader "
                              f"can follow (an experiment file nests at most {MAX_DEPTH} deep)") from None
    except ValueError as exc:  # TOMLDecodeError, and an integer of more than 4300 digits
        raise ExperimentError(f"{path}: not valid TOML: {exc}") from None
    try:
        check_document(data)
        exp = _parse(path, text, data)
        if check_controller:
            for conditions in exp.conditions_available:
                make_controller(exp, conditions)
        return exp
    except (SchemaError, ConfigError, InstrumentError, ReferenceError, ConditionsError) as exc:
        raise ExperimentError(f"{path}: {exc}") from None


def _read_text(path: Path) -> str:
    """The file's text: UTF-8, at most :data:`MAX_FILE_BYTES`."""
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise ExperimentError(f"{path}: {path.stat().st_size} bytes is too large for an experiment file "
                                  f"(at most {MAX_FILE_BYTES})")
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ExperimentError(f"{path}: no such experiment file") from None
    except OSError as exc:
        raise ExperimentError(f"{path}: cannot read it ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ExperimentError(f"{path}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start}); "
                              "an experiment file is TOML in UTF-8") from None


def make_controller(exp: Experiment, conditions: str) -> Controller:
    """The experiment's controller for ``conditions`` (its period), built by ``from_config``.

    Raises SchemaError / ConfigError (the loader and the runner turn them into ExperimentError).
    """
    from afc_hil.experiment.user_models import controller_class

    cls = controller_class(exp.controller)
    if cls.plant and exp.plant_config.mapping is None and cls.plant != exp.plant:
        raise SchemaError(f"[controller] {exp.controller_id!r} controls {cls.plant}, not {exp.plant}")
    try:
        return cls.from_config(exp.controller.values(conditions), exp.condition(conditions).period_s)
    except ConfigError as exc:
        raise SchemaError(f"[controller.params] {exc}") from None
    except (ValueError, ArithmeticError) as exc:  # the design refusing its parameters (a Riccati solve, ...)
        raise SchemaError(f"[controller.params] {exp.controller_id} cannot be made from these parameters in "
                          f"{conditions!r}: {type(exc).__name__}: {exc}") from None


# --- parsing --------------------------------------------------------------------------------------
def _parse(path: Path, text: str, data: Mapping[str, Any]) -> Experiment:
    check_keys(data, "[top level]", _TOP, required=("name", "paper_figure", "duration_s", "plant", "controller", "reference"))
    plant = _plant(data, path)
    reference = dict(get_table(data, "reference", "[top level]"))
    settling = get_number(reference, "settling_band", "[reference]", positive=True)
    reference.pop("settling_band", None)
    _check_reference_numbers(reference)
    build_reference(reference)  # validates
    plant, base = _base_conditions(plant, path)
    pc = _with_overrides(base, data, plant)
    exp = Experiment(
        path=path, text=text,
        name=_name(data),
        description=get_str(data, "description", "[top level]", ""),
        paper_figure=get_str(data, "paper_figure", "[top level]"),
        duration=get_number(data, "duration_s", "[top level]", positive=True),
        seed=get_int(data, "seed", "[top level]", 0),
        plant_config=plant,
        controller=_controller(get_table(data, "controller", "[top level]"), path),
        reference=MappingProxyType(reference),
        settling_band=settling,
        plant_conditions=pc,
        logging=MappingProxyType(_logging(get_table(data, "logging", "[top level]"))),
        panels=_panels(data, pc),
    )
    _check_duration(exp.duration, pc, "[top level] 'duration_s'")
    _check_substeps(exp)
    if "faults" in data:  # docs/faults.md
        from afc_hil.faults.experiment import with_file_faults

        exp = with_file_faults(exp, data)
    return exp


def _name(data: Mapping[str, Any]) -> str:
    """``name``: a name, not a path (``afc-hil run`` makes it a folder ``runs/<name>-...``,
    ``reproduce`` a figure's file name), so no path separator, no ``.``/``..``, no control
    character, no leading or trailing space."""
    name = get_str(data, "name", "[top level]")
    if (not name.strip() or name != name.strip() or any(c in name for c in "/\\") or name in (".", "..")
            or not name.isprintable()):
        raise SchemaError(f"[top level] 'name' = {shown(name)} is not a plain name: it names the run's folders and "
                          "files, so it may not be empty, hold '/' or '\\', be '.' or '..', or hold control characters")
    return name


def _check_duration(duration: float, pc: PlantConditions, what: str, conditions: str | None = None) -> None:
    """``duration`` (s) fits :data:`MAX_TICKS` ticks in condition ``conditions`` of ``pc``
    (every condition if None: the file's ``duration_s`` serves them all)."""
    for cond in (pc.conditions.values() if conditions is None else (pc.condition(conditions),)):
        ticks = duration / cond.period_s
        if ticks > MAX_TICKS:
            raise SchemaError(f"{what} = {duration:.6g} s is {ticks:.3g} ticks of {cond.period_s:g} s in {cond.name!r}: "
                              f"a run keeps every tick in memory and holds at most {MAX_TICKS:.0e} ticks "
                              f"({MAX_TICKS * cond.period_s:.6g} s at this period)")


def check_duration(exp: Experiment, duration: float, what: str = "--duration", conditions: str | None = None) -> None:
    """Raise :class:`ExperimentError` if ``duration`` (s, e.g. ``--duration``) is not > 0 and
    finite or is more ticks than a run holds (:data:`MAX_TICKS`) in the run's condition
    ``conditions`` of ``exp`` (in every condition if None)."""
    if not (isinstance(duration, (int, float)) and 0 < duration < float("inf")):
        raise ExperimentError(f"{exp.path}: {what} must be > 0 s and finite, got {duration!r}")
    try:
        _check_duration(duration, exp.plant_conditions, what, conditions)
    except SchemaError as exc:
        raise ExperimentError(f"{exp.path}: {exc}") from None


def _check_substeps(exp: Experiment) -> None:
    """In every condition, period / substep is at most :data:`MAX_SUBSTEPS_PER_TICK`."""
    spec = _spec_or_none(exp.plant) if exp.plant_config.fmu is None else None
    default = spec.parameter_defaults.get("substep") if spec is not None else None
    for cond in exp.plant_conditions.conditions.values():
        where = "[plant.params]" if "substep" in exp.plant_config.params else f"[conditions.{cond.name}.params]"
        substep = exp.plant_config.params.get("substep", cond.plant_params.get("substep", default))
        if substep is None or not substep > 0:
            continue  # a user FMU without one; <= 0 the plant refuses itself, naming it
        if cond.period_s / substep > MAX_SUBSTEPS_PER_TICK:
            raise SchemaError(f"{where} 'substep' = {substep:g} s is {cond.period_s / substep:.3g} substeps per "
                              f"{cond.period_s:g} s tick in {cond.name!r}: at most {MAX_SUBSTEPS_PER_TICK} "
                              f"(a substep >= {cond.period_s / MAX_SUBSTEPS_PER_TICK:g} s)")


def _check_reference_numbers(reference: Mapping[str, Any]) -> None:
    """Every number in ``[reference]`` (values and times) within :data:`STATE_BOUND` (the
    reference is compared with a plant output, and no plant state may go beyond it), and every
    ``kind`` (its own, its segments') a string."""
    stack: list[tuple[str, Any]] = [(k, v) for k, v in reference.items()]
    while stack:
        key, value = stack.pop()
        if key.rsplit(".", 1)[-1] == "kind" and not isinstance(value, str):  # a name in the registry
            raise SchemaError(f"[reference] {key!r} must be a string, got {shown(value)}")
        if isinstance(value, Mapping):
            stack += [(f"{key}.{k}", v) for k, v in value.items()]
        elif isinstance(value, list):
            stack += [(f"{key}[{i}]", v) for i, v in enumerate(value)]
        elif isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) > STATE_BOUND:
            raise SchemaError(f"[reference] {key!r} = {shown(value)} is beyond the bound of {STATE_BOUND:.0e} on any "
                              "plant output and time (docs/experiments.md)")


def _plant(data: Mapping[str, Any], path: Path) -> PlantConfig:
    table = get_table(data, "plant", "[top level]")
    check_keys(table, "[plant]", ("name", "backend", "fmu", "params", "initial", "map"), required=("name",))
    backend = get_str(table, "backend", "[plant]")
    if backend is not None and backend not in BACKENDS:
        raise SchemaError(f"[plant] backend {backend!r} is not one of {', '.join(BACKENDS)}")
    fmu = get_path_str(table, "fmu", "[plant]")
    mapping = table.get("map")
    if (fmu is None) != (mapping is None):
        raise SchemaError("[plant] 'fmu' and [plant.map] go together: a user FMU needs its mapping")
    if fmu is not None and backend == "python":
        raise SchemaError(f"[plant] backend 'python' cannot run fmu {fmu!r}: a user FMU runs on fmu2 or fmu3 "
                          "(its own FMI version; leave backend out)")
    cfg = PlantConfig(
        name=get_str(table, "name", "[plant]"),
        backend=backend if fmu is not None else backend or "fmu2",  # a user FMU's: set from the FMU at load
        fmu=(path.parent / fmu) if fmu is not None else None,
        params=MappingProxyType(number_table(get_table(table, "params", "[plant]"), "[plant.params]")),
        initial=MappingProxyType(number_table(get_table(table, "initial", "[plant]"), "[plant.initial]")),
        mapping=MappingProxyType(dict(mapping)) if mapping is not None else None,
    )
    if cfg.fmu is None:
        _check_plant_names(cfg)
    return cfg


def _check_plant_names(cfg: PlantConfig) -> None:
    if cfg.name not in CONDITIONS:
        raise SchemaError(f"[plant] unknown plant {cfg.name!r} (known: {', '.join(CONDITIONS.names())}; "
                          "a plant of your own needs 'fmu' and [plant.map])")
    spec = _spec_or_none(cfg.name)
    if spec is None:
        return
    params = tuple(spec.parameter_defaults)
    known_names(list(cfg.params), params, "[plant.params]", "parameter")
    known_names([f"{n}_0" for n in cfg.initial], params, "[plant.initial]", "initial-value parameter")
    check_plant_values(spec, cfg.params, "[plant.params]")
    for name, value in cfg.initial.items():
        if abs(value) > STATE_BOUND:
            raise SchemaError(f"[plant.initial] {name!r} = {shown(value)} is beyond the bound of {STATE_BOUND:.0e} "
                              "on any plant state (in its SI unit; docs/experiments.md)")


def check_plant_values(spec, params: Mapping[str, float | int], where: str) -> None:
    """An Integer parameter (``seed``, ``model``, ...) must be a whole number an Int32 holds:
    the FMUs hold it in an Int32, and the Python twin must not run a value they would wrap."""
    integers = {v.name for v in spec.variables if v.type == "Integer"}
    for name, value in params.items():
        if name not in integers:
            continue
        if not float(value).is_integer() or not INT32[0] <= value <= INT32[1]:
            raise SchemaError(f"{where} {name!r} = {shown(value)} must be a whole number in [{INT32[0]}, {INT32[1]}] "
                              "(an FMI Integer is an Int32)")


def _spec_or_none(name: str):
    from plant_emulators.variables import plant_spec

    try:
        return plant_spec(name)
    except KeyError:  # the plant's variables table has not landed
        return None


def _base_conditions(plant: PlantConfig, path: Path) -> tuple[PlantConfig, PlantConditions]:
    """The plant's conditions; for a user FMU also the config with its model description,
    parsed here once (the run's plant reuses it), and its back end: the FMU's FMI version
    (a ``backend`` the file names must be that one)."""
    if plant.mapping is None:
        return plant, CONDITIONS.get(plant.name)
    from afc_hil.experiment.user_models import checked_fmu, mapped_conditions

    checked = checked_fmu(plant, plant.backend)
    plant = dataclasses.replace(plant, checked_fmu=checked, backend=checked.backend)
    return plant, mapped_conditions(plant, path, checked)


def _controller(table: Mapping[str, Any], path: Path) -> ControllerConfig:
    check_keys(table, "[controller]", ("id", "class", "python_path", "params", "prior", "conditions"))
    cid, cls = get_str(table, "id", "[controller]"), get_str(table, "class", "[controller]")
    if (cid is None) == (cls is None):
        raise SchemaError("[controller] needs exactly one of 'id' (a registered controller) or 'class' ('package.module:Class')")
    pp = get_path_str(table, "python_path", "[controller]")
    prior = table.get("prior")
    if prior is not None and not isinstance(prior, Mapping):
        raise SchemaError(f"[controller] 'prior' must be a table, got {prior!r}")
    return ControllerConfig(
        id=cid, class_path=cls, python_path=(path.parent / pp) if pp is not None else None,
        params=MappingProxyType(dict(get_table(table, "params", "[controller]"))),
        prior=MappingProxyType(dict(prior)) if prior is not None else None,
        by_conditions=_by_conditions(get_table(table, "conditions", "[controller]")),
    )


def _by_conditions(table: Mapping[str, Any]) -> Mapping[str, Mapping[str, Any]]:
    check_keys(table, "[controller.conditions]", ("ideal", "implementation"))
    return MappingProxyType({name: MappingProxyType(dict(get_table(table, name, "[controller.conditions]")))
                             for name in table})


def _with_overrides(base: PlantConditions, data: Mapping[str, Any], plant: PlantConfig) -> PlantConditions:
    conds = dict(base.conditions)
    table = get_table(data, "conditions", "[top level]")
    check_keys(table, "[conditions]", tuple(conds))
    for name, over in table.items():
        conds[name] = _condition_override(conds[name], over, f"[conditions.{name}]", plant)
    dists = dict(base.disturbances)
    for name, over in get_table(data, "disturbances", "[top level]").items():
        dists[name], conds = _disturbance_override(name, dists.get(name), over, conds, plant)
    return dataclasses.replace(base, conditions=MappingProxyType(conds), disturbances=MappingProxyType(dists))


def _instrument_list(value: Any, where: str) -> tuple[Mapping[str, Any], ...]:
    if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
        raise SchemaError(f"{where} must be a list of instrument tables ({{kind = ..., ...}}), got {value!r}")
    for i, cfg in enumerate(value):
        build_instrument(cfg, f"{where}[{i}]")
    return tuple(MappingProxyType(dict(v)) for v in value)


def _condition_override(cond: Condition, over: Any, where: str, plant: PlantConfig) -> Condition:
    check_keys(over, where, ("period_s", "params", "sensors", "actuator", "actuators"))
    period = get_number(over, "period_s", where, cond.period_s, positive=True)
    params = {**cond.plant_params, **number_table(get_table(over, "params", where), f"{where[:-1]}.params]")}
    sensors = {s.name: s for s in cond.sensors}
    for name, chain in get_table(over, "sensors", where).items():
        if name not in sensors:
            raise SchemaError(f"{where[:-1]}.sensors] unknown sensor {name!r} (known: {', '.join(sensors)})")
        sensors[name] = Sensor(name, sensors[name].output, _instrument_list(chain, f"{where[:-1]}.sensors.{name}]"))
    actuator = cond.actuator
    if "actuator" in over:
        actuator = _instrument_list(over["actuator"], f"{where[:-1]}.actuator]")
    actuators = dict(cond.actuators)
    for name, chain in get_table(over, "actuators", where).items():
        actuators[name] = _instrument_list(chain, f"{where[:-1]}.actuators.{name}]")
    if plant.fmu is None:
        spec = _spec_or_none(plant.name)
        if spec is not None:
            known_names(list(params), tuple(spec.parameter_defaults), f"{where[:-1]}.params]", "parameter")
            check_plant_values(spec, params, f"{where[:-1]}.params]")
    return dataclasses.replace(cond, period_s=period, plant_params=MappingProxyType(params),
                               sensors=tuple(sensors.values()), actuator=actuator,
                               actuators=MappingProxyType(actuators))


def _disturbance_override(name: str, base: Disturbance | None, over: Any, conds: dict[str, Condition],
                          plant: PlantConfig) -> tuple[Disturbance, dict[str, Condition]]:
    where = f"[disturbances.{name}]"
    check_keys(over, where, ("at_s", "params", "conditions"))
    params = dict(base.params) if base else {}
    params.update(number_table(get_table(over, "params", where), f"[disturbances.{name}.params]"))
    spec = _spec_or_none(plant.name) if plant.fmu is None else None
    if spec is not None:
        check_plant_values(spec, params, f"[disturbances.{name}.params]")
    longest_s = max(MAX_TICKS * c.period_s for c in conds.values())  # no run holds more
    at = get_number(over, "at_s", where, base.at_s if base else 0.0, minimum=0.0, maximum=longest_s)
    where_allowed = over.get("conditions")
    if base is None and where_allowed is None:
        raise SchemaError(f"{where} is a new disturbance: say in which 'conditions' it may act")
    if where_allowed is not None:
        if not isinstance(where_allowed, list) or not all(c in conds for c in where_allowed):
            raise SchemaError(f"{where} 'conditions' must be a list of {', '.join(conds)}, got {where_allowed!r}")
        conds = {c: dataclasses.replace(cond, disturbances=_toggle(cond.disturbances, name, c in where_allowed))
                 for c, cond in conds.items()}
    return Disturbance(name, MappingProxyType(params), at, base.notes if base else "from the experiment file"), conds


def _toggle(names: tuple[str, ...], name: str, on: bool) -> tuple[str, ...]:
    rest = tuple(n for n in names if n != name)
    return rest + (name,) if on else rest


def _logging(table: Mapping[str, Any]) -> dict[str, Any]:
    """``[logging]``: ``out_dir``, the folder ``afc-hil run`` writes its run folders into when
    no ``--out`` is given (``<out_dir>/<conditions>-<disturbance>``; None: ``runs/<name>-...``)."""
    check_keys(table, "[logging]", ("out_dir",))
    out_dir = get_path_str(table, "out_dir", "[logging]")
    if out_dir is not None and not out_dir.strip():
        raise SchemaError("[logging] out_dir must not be empty")
    return {"out_dir": out_dir}


def _panels(data: Mapping[str, Any], pc: PlantConditions) -> tuple[Panel, ...]:
    rows = data.get("panels", [])
    if not isinstance(rows, list):
        raise SchemaError(f"[[panels]] must be an array of tables, got {rows!r}")
    panels = []
    for i, row in enumerate(rows):
        where = f"[[panels]] #{i + 1}"
        check_keys(row, where, ("figure", "conditions", "disturbance"), required=("figure", "conditions"))
        panel = Panel(get_str(row, "figure", where), get_str(row, "conditions", where),
                      get_str(row, "disturbance", where, "nominal"))
        try:
            pc.disturbance(panel.disturbance, panel.conditions)
        except ConditionsError as exc:
            raise SchemaError(f"{where}: {exc}") from None
        panels.append(panel)
    return tuple(panels)


__all__ = ["BACKENDS", "MAX_SUBSTEPS_PER_TICK", "MAX_TICKS", "check_duration", "ControllerConfig", "Experiment", "ExperimentError", "Panel", "PlantConfig",
           "load_experiment", "make_controller"]

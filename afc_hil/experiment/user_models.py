"""A user's own FMU and controller, run exactly as the bench's own.

* **FMU**: ``[plant] fmu = "path.fmu"`` with ``[plant.map]`` naming, for each bench signal,
  the FMU variable behind it. The run's plant is the bench's one FMU back end
  (:class:`plant_emulators.fmu.backend.FmuPlant`) given that name map; everything the map
  names is checked (existence, causality, type) when the experiment loads.
* **Several inputs**: ``[plant.map.inputs]`` maps several commands; the loop puts each
  through its own actuator chain (:class:`afc_hil.loop.wiring.ActuatorPath`), the controller's
  return value put in input order by :func:`commands_in_order`.
* **Controller**: ``[controller] class = "package.module:Class"`` (optionally
  ``python_path``, a folder to find the package in), any subclass of ``Controller``.

docs/user_models.md shows both.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import importlib.util
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from afc_hil.controllers.base import Controller
from afc_hil.loop.commands import commands_in_order
from afc_hil.registry import UnknownNameError

from afc_hil.experiment.conditions import CONDITIONS, Condition, Disturbance, PlantConditions, exact, frozen
from afc_hil.experiment.schema import SchemaError, check_keys, get_number, get_str, get_table

__all__ = ["StopSignalExit", "check_not_only_in_working_folder", "checked_fmu", "commands_in_order", "controller_class", "import_class", "make_mapped_plant",
           "mapped_conditions"]


class StopSignalExit(SystemExit):
    """The bench's own exit on a stop signal (a pool worker's SIGTERM: :mod:`afc_hil.sweeps.pool`).

    Every guard that turns a user module's ``sys.exit`` into a one-line error lets this one
    through (``except StopSignalExit: raise`` before ``except SystemExit``): taken for a user's
    exit, a terminated worker would record the point as failed and wait for the next one, and
    the pool that terminated it would wait for it for ever.
    """

_MAP_KEYS = ("input", "inputs", "outputs", "parameters", "reference_output", "reference_units", "period_s")


# --- controllers -----------------------------------------------------------------------------------
def controller_class(cfg) -> type[Controller]:
    """The class a ``[controller]`` table names: a registered ``id`` or a ``class`` import path."""
    if cfg.id is not None:
        from afc_hil.controllers import CONTROLLERS  # importing the package registers them all

        try:
            return CONTROLLERS.get(cfg.id)
        except UnknownNameError as exc:
            raise SchemaError(f"[controller] {exc}") from None
    return import_class(cfg.class_path, cfg.python_path)


def import_class(class_path: str, search_dir: Path | None = None) -> type[Controller]:
    """Import ``"package.module:Class"``; from ``search_dir`` when given, else from ``sys.path``."""
    module_name, sep, attr = class_path.partition(":")
    if not sep or not module_name or not attr:
        raise SchemaError(f"[controller] class {class_path!r} must look like 'package.module:Class'")
    module = _import_module(module_name, search_dir)
    cls = getattr(module, attr, None)
    if cls is None:
        raise SchemaError(f"[controller] module {module_name!r} has no {attr!r}")
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise SchemaError(f"[controller] {class_path!r} is not a subclass of afc_hil.controllers.Controller")
    return cls


def check_not_only_in_working_folder(name: str) -> None:
    """Refuse a module (named without ``python_path``) that only the working folder holds.

    Without ``python_path`` a module is imported from the Python path: installed packages and
    ``PYTHONPATH``, folders the user named. The working folder is on ``sys.path`` only
    implicitly (``python -m afc_hil.cli`` puts it first, the ``afc-hil`` script does not), and a
    user's module is loaded only from a path the user names; so a top-level package found only
    through that entry (``""``, ``"."`` or the current folder) is refused, naming the fix.

    Raises
    ------
    SchemaError
        Naming the module, the folder and ``python_path``.
    """
    top = name.partition(".")[0]
    if top in sys.modules or _spec_outside_working_folder(top) is not None:
        return
    try:
        anywhere = importlib.util.find_spec(top)
    except (ImportError, ValueError):
        return  # import_module gives its own error
    if anywhere is not None:
        raise SchemaError(f"[controller] module {top!r} is found only in the working folder ({Path.cwd()}), "
                          "which is not searched for a user's module: name its folder with [controller] "
                          "python_path (relative to the experiment file)")


def _spec_outside_working_folder(top: str):
    """The spec of top-level module ``top`` as the import system finds it with the working
    folder's entries left out of ``sys.path``, or None."""
    path = [entry for entry in sys.path if not _is_working_folder(entry)]
    for finder in sys.meta_path:
        find = getattr(finder, "find_spec", None)
        if find is None:
            continue
        spec = find(top, path) if finder is importlib.machinery.PathFinder else find(top, None)
        if spec is not None:
            return spec
    return None


def _is_working_folder(entry: str) -> bool:
    if entry in ("", "."):
        return True
    try:
        return Path(entry).resolve() == Path.cwd().resolve()
    except OSError:
        return False


def _import_module(name: str, search_dir: Path | None):
    if search_dir is None:
        check_not_only_in_working_folder(name)
        try:
            return importlib.import_module(name)
        except ImportError as exc:
            raise SchemaError(f"[controller] cannot import {name!r}: {exc}") from None
        except StopSignalExit:
            raise
        except SystemExit as exc:
            raise SchemaError(f"[controller] importing {name!r} called sys.exit({exc.code!r}): "
                              "a controller's module must not end the process") from None
    base = Path(search_dir, *name.split("."))
    file = base.with_suffix(".py") if base.with_suffix(".py").is_file() else base / "__init__.py"
    if not file.is_file():
        raise SchemaError(f"[controller] no module {name!r} under python_path {str(search_dir)!r}")
    if name in sys.modules and getattr(sys.modules[name], "__file__", None) == str(file):
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses resolve their module's globals through sys.modules
    try:
        spec.loader.exec_module(module)
    except StopSignalExit:
        del sys.modules[name]
        raise
    except SystemExit as exc:  # never a silent exit of the bench
        del sys.modules[name]
        raise SchemaError(f"[controller] importing {str(file)!r} called sys.exit({exc.code!r}): "
                          "a controller's module must not end the process") from None
    except Exception as exc:
        del sys.modules[name]
        raise SchemaError(f"[controller] importing {str(file)!r} failed: {type(exc).__name__}: {exc}") from None
    return module


# --- FMU mapping ------------------------------------------------------------------------------------
def read_fmu(path: Path):
    """``path``'s model description (read once per experiment), or a one-line SchemaError."""
    from plant_emulators.fmu.description import read_description
    from plant_emulators.fmu.errors import FmuFileError

    try:
        return read_description(path)
    except FmuFileError as exc:
        raise SchemaError(f"[plant] fmu {exc}") from None


def _name_table(mapping: Mapping[str, Any], key: str) -> dict[str, str]:
    table = get_table(mapping, key, "[plant.map]")
    for bench, var in table.items():
        if not isinstance(var, str):
            raise SchemaError(f"[plant.map.{key}] {bench!r} must name an FMU variable (a string), got {var!r}")
    return dict(table)


def _inputs_table(mapping: Mapping[str, Any]) -> tuple[str, dict[str, str]]:
    """``input`` (today's form: exactly one) or ``inputs`` (one or more), never both."""
    if ("input" in mapping) == ("inputs" in mapping):
        raise SchemaError("[plant.map] needs exactly one of 'input' (one actuator input) or 'inputs' (several)")
    key = "input" if "input" in mapping else "inputs"
    table = _name_table(mapping, key)
    if key == "input" and len(table) != 1:
        raise SchemaError(f"[plant.map.input] must map exactly one bench input, got {sorted(table)} "
                          "(several go in [plant.map.inputs])")
    return key, table


@dataclass(frozen=True)
class CheckedFmu:
    """A user FMU's model description, parsed once, its checked ``[plant.map]`` tables and the
    name map the back end gets.

    Attributes
    ----------
    md : fmpy ModelDescription
    names : NameMap
        For ``make_plant(..., names=names, description=md)``.
    tables : Mapping[str, Mapping[str, str]]
        ``inputs``, ``outputs``, ``parameters``: bench name -> FMU variable.
    backend : str
        ``fmu2`` or ``fmu3``: the FMU's own FMI version.
    """

    md: Any
    names: Any
    tables: Mapping[str, Mapping[str, str]]
    backend: str


def checked_fmu(plant, backend: str | None = None) -> CheckedFmu:
    """``plant.fmu``'s model description (read once) and ``[plant.map]``, checked before anything
    runs: every named FMU variable exists with the right causality and type (inputs and
    outputs scalar Float64, parameters Float64 or Int32), every ``[plant.initial]`` key has a
    variable to set, and ``backend`` (the file's, if it names one) is the FMU's FMI version."""
    from plant_emulators.fmu.name_map import FmuMapError, NameMap, bind_names

    mapping = plant.mapping
    check_keys(mapping, "[plant.map]", _MAP_KEYS, required=("outputs",))
    input_key, inputs = _inputs_table(mapping)
    tables = {"inputs": inputs, "outputs": _name_table(mapping, "outputs"),
              "parameters": _name_table(mapping, "parameters")}
    md = read_fmu(plant.fmu)
    names = NameMap(**tables)
    try:
        bound = bind_names(md, plant.fmu, plant.name, names)
    except FmuMapError as exc:
        table = input_key if exc.table == "inputs" else exc.table
        raise SchemaError(f"[plant.map.{table}] {exc}") from None
    for key in plant.initial:
        if key not in bound.initial:
            raise SchemaError(f"[plant.initial] {key!r}: {plant.fmu.name} has neither a parameter {key}_0 "
                              f"nor a variable {key!r} with a start value (known: {', '.join(bound.initial)})")
    return CheckedFmu(md, names, MappingProxyType(tables), _user_backend(md, plant.fmu, backend))


def _user_backend(md, fmu: Path, asked: str | None) -> str:
    own = f"fmu{md.fmiVersion.split('.')[0]}"
    if own not in ("fmu2", "fmu3"):
        raise SchemaError(f"[plant] fmu {str(fmu)!r} is an FMI {md.fmiVersion} FMU; the bench runs FMI 2.0 and 3.0")
    if asked is not None and asked != own:
        raise SchemaError(f"[plant] backend {asked!r} does not fit fmu {fmu.name!r}, an FMI {md.fmiVersion} FMU "
                          f"(say backend = {own!r} or leave it out)")
    return own


def mapped_conditions(plant, experiment_path: Path, checked: CheckedFmu | None = None) -> PlantConditions:
    """The conditions a user FMU runs under.

    A bench plant's name (``RotaryPendulum`` ...) keeps that plant's conditions: the mapping
    must then cover its input and every output its sensors and reference use. Any other name
    is a plant of the user's own: both conditions hand the controller every mapped output
    exactly, at ``[plant.map] period_s``; ``[conditions.<name>]`` adds instruments and limits.
    ``checked``: the FMU's :func:`checked_fmu`, if already read.
    """
    tables = (checked or checked_fmu(plant)).tables
    if plant.name in CONDITIONS:
        pc = CONDITIONS.get(plant.name)
        needed = {s.output for c in pc.conditions.values() for s in c.sensors} | {pc.output}
        missing = sorted(needed - set(tables["outputs"]))
        if missing:
            raise SchemaError(f"[plant.map.outputs] must map {plant.name}'s outputs {missing} to FMU variables")
        return pc
    mapping = plant.mapping
    period = get_number(mapping, "period_s", "[plant.map]", positive=True)
    if period is None:
        raise SchemaError("[plant.map] a plant of your own needs 'period_s' (the controller period)")
    outputs = tuple(tables["outputs"])
    output = get_str(mapping, "reference_output", "[plant.map]", outputs[0])
    if output not in outputs:
        raise SchemaError(f"[plant.map] reference_output {output!r} is not among the mapped outputs {list(outputs)}")
    cond = {n: Condition(n, period, sensors=exact(*outputs), notes="user plant") for n in ("ideal", "implementation")}
    return PlantConditions(plant.name, MappingProxyType(cond), frozen(nominal=Disturbance("nominal")),
                           output=output, output_units=get_str(mapping, "reference_units", "[plant.map]", ""))


def make_mapped_plant(plant, backend: str | None = None):
    """The :class:`~plant_emulators.fmu.backend.FmuPlant` for a validated ``[plant]`` with ``fmu``
    and ``[plant.map]`` (its model description as read when the experiment was loaded).

    ``backend``: ``fmu2``/``fmu3`` (default: the FMU's own version); another raises SchemaError.
    The FMU runs in a supervised child process (:mod:`afc_hil.experiment.supervised`): a crash
    in its native code is a one-line :class:`~afc_hil.experiment.supervised.FmuCrashed`.
    """
    from afc_hil.experiment.supervised import SupervisedFmuPlant

    checked = getattr(plant, "checked_fmu", None) or checked_fmu(plant)
    backend = backend or checked.backend
    if backend not in ("fmu2", "fmu3"):
        raise SchemaError(f"[plant] backend {backend!r} cannot run a user FMU ({plant.fmu.name}): "
                          f"it runs on {checked.backend}")
    _user_backend(checked.md, plant.fmu, backend)
    return SupervisedFmuPlant(plant.name, plant.fmu, checked.names, checked.md, int(backend[-1]))

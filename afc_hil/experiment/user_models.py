"""A user's own FMU and controller, run exactly as the bench's own.

* **FMU**: ``[plant] fmu = "path.fmu"`` with ``[plant.map]`` naming, for each bench signal,
  the FMU variable behind it. :class:`MappedFmuPlant` is the Plant protocol on fmpy's middle
  layer (``FMU2Slave`` / ``FMU3Slave``) that speaks the bench's names outside and the FMU's
  names inside. A mapped name the FMU lacks is an error before the run starts.
* **Controller**: ``[controller] class = "package.module:Class"`` (optionally
  ``python_path``, a folder to find the package in), any subclass of ``Controller``.

docs/user_models.md shows both.
"""

from __future__ import annotations

import importlib
import importlib.util
import shutil
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from afc_hil.controllers.base import Controller
from afc_hil.registry import UnknownNameError
from plant_emulators.plant import PlantError, integer_value
from plant_emulators.variables import PlantSpec, Variable

from afc_hil.experiment.conditions import CONDITIONS, Condition, Disturbance, PlantConditions, exact, frozen
from afc_hil.experiment.schema import SchemaError, check_keys, get_number, get_str, get_table

_MAP_KEYS = ("input", "outputs", "parameters", "reference_output", "reference_units", "period_s")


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


def _import_module(name: str, search_dir: Path | None):
    if search_dir is None:
        try:
            return importlib.import_module(name)
        except ImportError as exc:
            raise SchemaError(f"[controller] cannot import {name!r}: {exc}") from None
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
    except Exception as exc:
        del sys.modules[name]
        raise SchemaError(f"[controller] importing {str(file)!r} failed: {type(exc).__name__}: {exc}") from None
    return module


# --- FMU mapping ------------------------------------------------------------------------------------
def _fmu_variables(path: Path) -> tuple[Any, dict[str, Any]]:
    from fmpy import read_model_description

    if not path.is_file():
        raise SchemaError(f"[plant] fmu {str(path)!r}: no such file")
    try:
        md = read_model_description(str(path))
    except Exception as exc:
        raise SchemaError(f"[plant] fmu {str(path)!r} is not a readable FMU: {exc}") from None
    if md.coSimulation is None:
        raise SchemaError(f"[plant] fmu {str(path)!r} has no co-simulation interface")
    return md, {v.name: v for v in md.modelVariables}


def _name_table(mapping: Mapping[str, Any], key: str) -> dict[str, str]:
    table = get_table(mapping, key, "[plant.map]")
    for bench, var in table.items():
        if not isinstance(var, str):
            raise SchemaError(f"[plant.map.{key}] {bench!r} must name an FMU variable (a string), got {var!r}")
    return dict(table)


@dataclass(frozen=True)
class CheckedFmu:
    """A user FMU's model description, parsed once, and its checked ``[plant.map]`` tables."""

    md: Any
    variables: Mapping[str, Any]
    tables: Mapping[str, Mapping[str, str]]


def checked_fmu(plant) -> CheckedFmu:
    """``plant.fmu``'s model description (read once) and the ``[plant.map]`` tables, every
    named FMU variable checked to exist with the right causality."""
    mapping = plant.mapping
    fmu_path = plant.fmu
    check_keys(mapping, "[plant.map]", _MAP_KEYS, required=("input", "outputs"))
    md, variables = _fmu_variables(fmu_path)
    tables = {k: _name_table(mapping, k) for k in ("input", "outputs", "parameters")}
    if len(tables["input"]) != 1:
        raise SchemaError(f"[plant.map.input] must map exactly one bench input, got {sorted(tables['input'])}")
    wanted = {"input": ("input",), "outputs": ("output",), "parameters": ("parameter",)}
    for key, table in tables.items():
        for bench, var in table.items():
            if var not in variables:
                raise SchemaError(f"[plant.map.{key}] {bench!r} -> {var!r}: the FMU {fmu_path.name} has no variable "
                                  f"{var!r} (it has: {', '.join(sorted(variables))})")
            if variables[var].causality not in wanted[key]:
                raise SchemaError(f"[plant.map.{key}] {bench!r} -> {var!r}: {var!r} is a {variables[var].causality} "
                                  f"of {fmu_path.name}, not a {wanted[key][0]}")
    return CheckedFmu(md, variables, tables)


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


class MappedFmuPlant:
    """The Plant protocol on a user's FMU, with the bench's names mapped to the FMU's.

    Parameters
    ----------
    path : Path
        The ``.fmu`` (FMI 2.0 or 3.0 co-simulation).
    name : str
        The plant name the bench uses.
    input_map, output_map, param_map : Mapping[str, str]
        Bench name -> FMU variable name. Parameters not in ``param_map`` keep the FMU's names.
    description : tuple, optional
        ``(model description, {name: variable})`` of ``path`` if already read (else read here).
    """

    def __init__(self, path: Path, name: str, input_map: Mapping[str, str], output_map: Mapping[str, str],
                 param_map: Mapping[str, str] | None = None, description: tuple[Any, Mapping[str, Any]] | None = None,
                 ) -> None:
        from fmpy import extract

        md, variables = description if description is not None else _fmu_variables(Path(path))
        self.path = Path(path)
        self.fmi3 = md.fmiVersion.startswith("3")
        self._vars = variables
        self._param_map = dict(param_map or {})
        self._output_map = dict(output_map)
        inverse = {v: b for b, v in self._param_map.items()}
        (self._input_bench, self._input_var), = input_map.items()
        rows = [(self._input_bench, variables[self._input_var])]
        rows += [(b, variables[v]) for b, v in output_map.items()]
        rows += [(inverse.get(v.name, v.name), v) for v in md.modelVariables if v.causality == "parameter"]
        self.spec = PlantSpec(name, md.description or "", tuple(_variable(b, v) for b, v in rows), self.path)
        self._out_vrs = [variables[v].valueReference for v in output_map.values()]
        self._in_vr = variables[self._input_var].valueReference
        self._tunable = {b for b, v in rows if v.causality == "parameter" and v.variability == "tunable"}
        self._unzip = extract(str(self.path))
        self._md = md
        self._fmu = None
        self._time = 0.0

    @property
    def time(self) -> float:
        return self._time

    def _fmu_name(self, bench: str) -> str:
        var = self._param_map.get(bench, bench)
        if var not in self._vars or self._vars[var].causality != "parameter":
            raise PlantError(f"{self.spec.name} ({self.path.name}) has no parameter {bench!r}")
        return var

    def _initial_name(self, output: str) -> str:
        """The FMU parameter holding output ``output``'s initial value: ``<fmu output>_0``."""
        if output in self._output_map and f"{self._output_map[output]}_0" in self._vars:
            return f"{self._output_map[output]}_0"
        return self._fmu_name(f"{output}_0")

    def reset(self, params=None, x0=None) -> None:
        fmu_values = {self._fmu_name(k): v for k, v in (params or {}).items()}
        fmu_values.update({self._initial_name(k): v for k, v in (x0 or {}).items()})
        self._instantiate()
        if not self.fmi3:
            self._fmu.setupExperiment(startTime=0.0)
        self._set(fmu_values)
        if self.fmi3:
            self._fmu.enterInitializationMode(startTime=0.0)
        else:
            self._fmu.enterInitializationMode()
        self._fmu.exitInitializationMode()
        self._time = 0.0

    def _instantiate(self) -> None:
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        if self._fmu is not None:
            self._fmu.reset()
            return
        cls, token = (FMU3Slave, self._md.instantiationToken) if self.fmi3 else (FMU2Slave, self._md.guid)
        self._fmu = cls(guid=token, unzipDirectory=self._unzip,
                        modelIdentifier=self._md.coSimulation.modelIdentifier, instanceName=self.spec.name)
        self._fmu.instantiate()

    def _set(self, fmu_values: Mapping[str, float | int]) -> None:
        for var, value in fmu_values.items():
            v = self._vars[var]
            # an Integer takes whole numbers only (1.5 is refused, as the bench's own back ends do)
            whole = integer_value(f"{self.spec.name} ({self.path.name})", var, value) \
                if v.type in ("Integer", "Int32") else None
            try:
                if whole is not None:
                    (self._fmu.setInt32 if self.fmi3 else self._fmu.setInteger)([v.valueReference], [whole])
                else:
                    (self._fmu.setFloat64 if self.fmi3 else self._fmu.setReal)([v.valueReference], [float(value)])
            except Exception as exc:
                raise PlantError(f"{self.spec.name} ({self.path.name}): setting {var} = {value!r} failed: {exc}") from None

    def set_parameters(self, params) -> None:
        fixed = sorted(set(params) - self._tunable)
        if fixed:
            raise PlantError(f"{self.spec.name}: parameters {fixed} are not tunable in {self.path.name}")
        self._set({self._fmu_name(k): v for k, v in params.items()})

    def step(self, u: float, dt: float) -> None:
        set_input = self._fmu.setFloat64 if self.fmi3 else self._fmu.setReal
        try:
            set_input([self._in_vr], [float(u)])
            self._fmu.doStep(currentCommunicationPoint=self._time, communicationStepSize=dt)
        except Exception as exc:
            raise PlantError(f"{self.spec.name} ({self.path.name}): step at t = {self._time} s failed: {exc}") from None
        self._time += dt

    def outputs(self) -> tuple[float, ...]:
        get = self._fmu.getFloat64 if self.fmi3 else self._fmu.getReal
        return tuple(get(self._out_vrs))

    def close(self) -> None:
        if self._fmu is not None:
            self._fmu.terminate()
            self._fmu.freeInstance()
            self._fmu = None
        shutil.rmtree(self._unzip, ignore_errors=True)


def _variable(bench: str, v) -> Variable:
    kind = "Integer" if v.type in ("Integer", "Int32") else "Real"
    start = v.start if v.start is not None else 0
    try:
        start = int(start) if kind == "Integer" else float(start)
    except (TypeError, ValueError):
        start = 0
    return Variable(name=bench, causality=v.causality, type=kind, start=start, value_reference=v.valueReference,
                    variability=v.variability or "continuous", unit=getattr(v, "unit", None) or "",
                    description=v.description or "")


def make_mapped_plant(plant) -> MappedFmuPlant:
    """The MappedFmuPlant for a validated ``[plant]`` with ``fmu`` and ``[plant.map]`` (its
    model description as read when the experiment was loaded, if it was)."""
    checked = getattr(plant, "checked_fmu", None) or checked_fmu(plant)
    tables = checked.tables
    return MappedFmuPlant(plant.fmu, plant.name, tables["input"], tables["outputs"], tables["parameters"],
                          description=(checked.md, checked.variables))

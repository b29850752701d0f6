"""The bench's names for an FMU's variables: the bench's own FMUs use their table's names, a
user's FMU a name map (bench name -> FMU variable) checked against its model description.

    names = NameMap(inputs={"push": "force"}, outputs={"theta": "pole_angle"})
    bound = bind_names(read_description(path), path, "MyPole", names)
    bound.spec        # a PlantSpec in the bench's names, with the FMU's value references
    bound.initial     # x0 key -> the FMU variable that holds that initial value

Every check happens here, before an instance exists: a mapped name the FMU lacks, a wrong
causality, and a wrong type (a bench input or output is a scalar Float64; a parameter a
scalar Float64 or Int32) are each one :class:`FmuMapError` naming the variable and its type.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from fmpy.model_description import ModelDescription, ModelVariable

from ..variables import PlantSpec, Variable
from .description import is_scalar_float64, type_name
from .errors import FmuFileError

#: The FMU types a bench parameter can hold, by the bench table's type name.
_PARAMETER_TYPES = {"Float64": "Real", "Int32": "Integer"}
#: The map's tables and the causality their FMU variables must have.
_CAUSALITY = {"inputs": "input", "outputs": "output", "parameters": "parameter"}


class FmuMapError(FmuFileError):
    """A name map does not fit the FMU; ``table`` is ``inputs``, ``outputs``, ``parameters`` or
    ``initial`` and ``str()`` one line naming the bench name, the FMU variable and what is wrong."""

    def __init__(self, table: str, message: str) -> None:
        super().__init__(message)
        self.table = table


@dataclass(frozen=True)
class NameMap:
    """Bench name -> FMU variable name, per kind. Parameters left out keep the FMU's names.

    Attributes
    ----------
    inputs : Mapping[str, str]
        One or more actuator inputs, in the order the plant takes them in ``step``.
    outputs : Mapping[str, str]
        The outputs, in the order ``outputs()`` returns them.
    parameters : Mapping[str, str]
        Renamed parameters (optional).
    """

    inputs: Mapping[str, str]
    outputs: Mapping[str, str]
    parameters: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class BoundNames:
    """An FMU's variables in the bench's names.

    Attributes
    ----------
    spec : PlantSpec
        Inputs, outputs and settable parameters: bench names, the FMU's value references and
        types (``Real`` / ``Integer``).
    initial : Mapping[str, Variable]
        ``x0`` key -> the variable its value is set on before initialization.
    unsettable : Mapping[str, str]
        Parameters of a type the bench cannot set -> that type (for the error message).
    fixed : frozenset of str
        Parameters to refuse in ``set_parameters`` before the FMU is asked (a user FMU's
        fixed ones; empty for the bench's own FMUs, which refuse them themselves).
    """

    spec: PlantSpec
    initial: Mapping[str, Variable]
    unsettable: Mapping[str, str] = field(default_factory=dict)
    fixed: frozenset = frozenset()


def own_names(spec: PlantSpec) -> BoundNames:
    """The bench's own FMU: its table's names; ``x0[out]`` sets the ``<out>_0`` parameter."""
    initial = {p.name[:-2]: p for p in spec.of("parameter") if p.name.endswith("_0")}
    return BoundNames(spec, MappingProxyType(initial))


def bind_names(md: ModelDescription, path: Path, name: str, names: NameMap) -> BoundNames:
    """Check ``names`` against ``md`` and express the FMU in the bench's names.

    Raises
    ------
    FmuMapError
        The first mapped name the FMU lacks, or of the wrong causality or type.
    """
    by_name = {v.name: v for v in md.modelVariables}
    if not names.inputs:
        raise FmuMapError("inputs", "maps no input: name at least one bench input and its FMU variable")
    for table in ("inputs", "outputs", "parameters"):
        for bench, var in getattr(names, table).items():
            _check(table, bench, var, by_name, Path(path).name)
    renamed = {v: b for b, v in names.parameters.items()}
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    settable = [v for v in params if type_name(v) in _PARAMETER_TYPES]
    rows = [_bench_variable(b, by_name[v]) for b, v in names.inputs.items()]
    rows += [_bench_variable(b, by_name[v]) for b, v in names.outputs.items()]
    rows += [_bench_variable(renamed.get(v.name, v.name), v) for v in settable]
    spec = PlantSpec(name, md.description or "", tuple(rows), Path(path))
    unsettable = {renamed.get(v.name, v.name): type_name(v) for v in params if v not in settable}
    fixed = frozenset(r.name for r in rows if r.causality == "parameter" and r.variability != "tunable")
    return BoundNames(spec, MappingProxyType(_initial_targets(md, names, spec)), MappingProxyType(unsettable), fixed)


def _check(table: str, bench: str, var: str, by_name: Mapping[str, ModelVariable], fmu: str) -> None:
    where = f"{bench!r} -> {var!r}"
    v = by_name.get(var)
    if v is None:
        raise FmuMapError(table, f"{where}: the FMU {fmu} has no variable {var!r} "
                                 f"(it has: {', '.join(sorted(by_name))})")
    if v.causality != _CAUSALITY[table]:
        raise FmuMapError(table, f"{where}: {var!r} is a {v.causality} of {fmu}, not a {_CAUSALITY[table]}")
    kind = type_name(v)
    if table == "parameters" and kind not in _PARAMETER_TYPES:
        raise FmuMapError(table, f"{where}: {var!r} is a {kind} parameter of {fmu}; "
                                 "the bench sets only scalar Float64 and Int32 parameters")
    if table != "parameters" and not is_scalar_float64(v):
        raise FmuMapError(table, f"{where}: {var!r} is a {kind} {v.causality} of {fmu}; "
                                 f"a bench {v.causality} must be a scalar Float64 (FMI 2: Real)")


def _bench_variable(bench: str, v: ModelVariable) -> Variable:
    kind = _PARAMETER_TYPES.get(type_name(v), "Real")
    return Variable(name=bench, causality=v.causality, type=kind, start=_start(v, kind),
                    value_reference=v.valueReference, variability=v.variability or "continuous",
                    unit=getattr(v, "unit", None) or "", description=v.description or "")


def _start(v: ModelVariable, kind: str) -> float | int:
    try:
        return (int if kind == "Integer" else float)(v.start) if v.start is not None else 0
    except (TypeError, ValueError):
        return 0


def _initial_targets(md: ModelDescription, names: NameMap, spec: PlantSpec) -> dict[str, Variable]:
    """Where each ``x0`` key's value goes, best first.

    1. a mapped output ``o`` whose FMU has a parameter ``<FMU output>_0`` (the bench's convention);
    2. a bench parameter ``<key>_0``;
    3. an FMU variable with a start value of its own, by its FMU name or a mapped output's
       bench name: a local or an output, scalar Float64, not constant, ``initial`` exact or
       approx (a state such as ``x1``, an output with a start). Parameters are set through
       ``params``, not here.
    """
    targets: dict[str, Variable] = {}
    with_start = {v.name: v for v in md.modelVariables
                  if v.causality in ("local", "output") and v.variability != "constant"
                  and v.initial in ("exact", "approx") and is_scalar_float64(v) and v.start is not None}
    for v in with_start.values():
        targets[v.name] = _bench_variable(v.name, v)
    params = {p.name: p for p in spec.of("parameter")}
    renamed = {v: b for b, v in names.parameters.items()}
    for bench, var in names.outputs.items():
        if var in with_start:
            targets[bench] = _bench_variable(var, with_start[var])
        if f"{bench}_0" in params:
            targets[bench] = params[f"{bench}_0"]
        own = renamed.get(f"{var}_0", f"{var}_0")
        if own in params:
            targets[bench] = params[own]
    for p in params.values():
        if p.name.endswith("_0"):
            targets.setdefault(p.name[:-2], p)
    return targets

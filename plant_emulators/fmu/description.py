"""Reading any FMU's model description (a user's, or one of the bench's), and naming its
variables' types the way FMI 3 does (``Float64``, ``Int32``, ``Float64[2]``).

    md = read_description(Path("Feedthrough.fmu"))
    rows = variable_rows(md)        # for `afc-hil fmus inspect`
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ModelVariable

from .errors import FmuFileError

#: FMI 2's type names as FMI 3 names them (FMI 3's own names map to themselves).
_FMI3_NAME = {"Real": "Float64", "Integer": "Int32"}


def read_description(path: Path) -> ModelDescription:
    """The model description of the co-simulation FMU ``path``.

    Raises
    ------
    FmuFileError
        One line naming the file: missing, not a readable FMU, or no co-simulation interface.
    """
    path = Path(path)
    if not path.is_file():
        raise FmuFileError(f"{path}: no such FMU file")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # not a zip, no or malformed modelDescription.xml
        raise FmuFileError(f"{path}: not a readable FMU: {_one_line(exc)}") from None
    if md.coSimulation is None:
        raise FmuFileError(f"{path}: has no co-simulation interface (the bench runs co-simulation FMUs)")
    return md


def fmi_major(md: ModelDescription) -> int:
    """2 or 3: the FMI version of ``md``."""
    return int(md.fmiVersion.split(".")[0])


def type_name(v: ModelVariable) -> str:
    """The variable's type in FMI 3's words, with its array shape: ``Float64``, ``Int32[2]``."""
    name = _FMI3_NAME.get(v.type, v.type)
    if not v.dimensions:
        return name
    shape = ",".join(str(d.start) if d.start is not None else "?" for d in v.dimensions)
    return f"{name}[{shape}]"


def is_scalar_float64(v: ModelVariable) -> bool:
    """A scalar Real (FMI 2) / Float64 (FMI 3): what a bench input or output must be."""
    return type_name(v) == "Float64"


@dataclass(frozen=True)
class VariableRow:
    """One line of ``afc-hil fmus inspect``: a model variable as a user maps it."""

    name: str
    causality: str
    variability: str
    type: str
    unit: str
    start: str
    description: str


def variable_rows(md: ModelDescription) -> list[VariableRow]:
    """Every model variable of ``md`` in the order of the model description."""
    return [VariableRow(v.name, v.causality or "local", v.variability or "", type_name(v),
                        _unit(v), "" if v.start is None else str(v.start), v.description or "")
            for v in md.modelVariables]


def _unit(v: ModelVariable) -> str:
    unit = getattr(v, "unit", None)
    if unit:
        return unit
    declared = getattr(v, "declaredType", None)
    return (getattr(declared, "unit", None) or "") if declared is not None else ""


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__

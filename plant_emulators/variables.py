"""The plants' variables tables (``fmus/<Name>/variables.toml``): the one place that names
every input, output and parameter of a plant, with its start value, unit and provenance.

The FMU model descriptions, the C value references and the Python emulators' defaults are
all generated or read from these tables, so the back ends cannot disagree on a name, a
default or a unit.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

#: Folder holding one sub-folder per plant (``fmus/RotaryPendulum/`` ...).
FMU_SOURCE_DIR = Path(__file__).resolve().parent.parent / "fmus"

CAUSALITIES = ("input", "output", "parameter", "local")
TYPES = ("Real", "Integer")


class VariablesTableError(ValueError):
    """A variables table is malformed; the message names the file and the entry."""


@dataclass(frozen=True)
class Variable:
    """One row of a variables table.

    Attributes
    ----------
    name : str
        SI-unit physical name, also the C struct field and the FMI variable name.
    causality : str
        ``input``, ``output``, ``parameter`` or ``local``.
    type : str
        ``Real`` (Float64 in FMI 3) or ``Integer`` (Int32 in FMI 3).
    start : float | int
        Start value (the default of a parameter).
    variability : str
        ``continuous`` for inputs/outputs/locals, ``fixed`` or ``tunable`` for parameters.
    unit : str
        Unit symbol, ``""`` for dimensionless.
    description : str
        One line for the model description and the docs.
    provenance : str
        Where the value comes from, as tagged in models.md: ``[seed]``, ``[inferred: ...]``,
        ``[proposed]``, ``[source: ...]``.
    min, max : float | None
        Optional bounds, checked by the FMU (fmiError) and by the Python emulator.
    value_reference : int
        Position in the table, starting at 1.
    """

    name: str
    causality: str
    type: str
    start: float | int
    value_reference: int
    variability: str = "continuous"
    unit: str = ""
    description: str = ""
    provenance: str = ""
    min: float | None = None
    max: float | None = None


@dataclass(frozen=True)
class PlantSpec:
    """A plant's variables table, read from ``fmus/<name>/variables.toml``."""

    name: str
    description: str
    variables: tuple[Variable, ...]
    source: Path
    extra: dict = field(default_factory=dict, compare=False)

    def of(self, causality: str) -> tuple[Variable, ...]:
        """The variables of one causality, in table order."""
        return tuple(v for v in self.variables if v.causality == causality)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.of("input"))

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.of("output"))

    @property
    def parameter_defaults(self) -> dict[str, float | int]:
        """Every parameter's start value, by name."""
        return {v.name: v.start for v in self.of("parameter")}

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(f"{self.name} has no variable {name!r} ({self.source})")


_REQUIRED = ("name", "causality", "type", "start")
_OPTIONAL = ("variability", "unit", "description", "provenance", "min", "max")


def _variable(row: dict, vr: int, source: Path) -> Variable:
    where = f"{source}: variable #{vr} ({row.get('name', '?')})"
    missing = [k for k in _REQUIRED if k not in row]
    unknown = sorted(set(row) - set(_REQUIRED) - set(_OPTIONAL))
    if missing or unknown:
        raise VariablesTableError(f"{where}: missing {missing} / unknown keys {unknown}")
    if row["causality"] not in CAUSALITIES or row["type"] not in TYPES:
        raise VariablesTableError(f"{where}: causality must be one of {CAUSALITIES}, type one of {TYPES}")
    variability = row.get("variability", "fixed" if row["causality"] == "parameter" else "continuous")
    return Variable(value_reference=vr, variability=variability, **{k: v for k, v in row.items() if k != "variability"})


def read_table(path: Path) -> PlantSpec:
    """Read and check one variables table.

    Raises
    ------
    VariablesTableError
        If a row misses a required key, has an unknown key or a name appears twice.
    """
    with open(path, "rb") as f:
        data = tomllib.load(f)
    model = data.get("model", {})
    rows = data.get("variables", [])
    variables = tuple(_variable(row, i + 1, path) for i, row in enumerate(rows))
    names = [v.name for v in variables]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise VariablesTableError(f"{path}: variable names repeated: {dup}")
    return PlantSpec(
        name=model.get("name", path.parent.name),
        description=model.get("description", ""),
        variables=variables,
        source=path,
        extra={k: v for k, v in model.items() if k not in ("name", "description")},
    )


@cache
def plant_spec(name: str) -> PlantSpec:
    """The variables table of plant ``name`` (``RotaryPendulum``, ``TankProcess`` ...)."""
    path = FMU_SOURCE_DIR / name / "variables.toml"
    if not path.is_file():
        known = sorted(p.parent.name for p in FMU_SOURCE_DIR.glob("*/variables.toml"))
        raise KeyError(f"no plant {name!r}: {path} does not exist (known plants: {known})")
    return read_table(path)

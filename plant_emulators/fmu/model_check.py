"""Check that a ``.fmu`` file is readable and matches its plant's variables table."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from fmpy import read_model_description
from fmpy.model_description import ModelDescription

from ..variables import PlantSpec
from .build import file_sha256
from .errors import FmuFileError

#: The table's types as FMI 2 / FMI 3 name them.
_FMI_TYPES = {2: {"Real": "Real", "Integer": "Integer"}, 3: {"Real": "Float64", "Integer": "Int32"}}


def check_model_description(path: Path, spec: PlantSpec, fmi_version: int) -> ModelDescription:
    """Read ``path``'s model description and compare it with ``spec``.

    Every table variable must be in the FMU with the same value reference, causality and
    type; the FMU may have nothing else (but FMI 3's ``time``), must be a co-simulation FMU
    of ``fmi_version`` and be named like the plant.

    Raises
    ------
    FmuFileError
        Naming the file and the first thing that does not match.
    """
    path = Path(path)
    if not path.is_file():
        raise FmuFileError(f"{path}: no such FMU file (build it with `afc-hil fmus build`)")
    return _checked(file_sha256(path), path, spec, fmi_version)


@lru_cache(maxsize=16)
def _checked(sha256: str, path: Path, spec: PlantSpec, fmi_version: int) -> ModelDescription:
    """:func:`check_model_description` of ``path`` whose bytes hash to ``sha256``: a fresh
    plant of the same FMU (each run of a sweep or a benchmark) neither parses its XML nor
    checks it again (1.2 ms); a changed file has another hash. A refusal is not kept. The
    description is shared: it is only read."""
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # not a zip, no or malformed modelDescription.xml
        raise FmuFileError(f"{path}: not a readable FMU: {exc}") from exc
    problems = _problems(md, spec, fmi_version)
    if problems:
        raise FmuFileError(f"{path}: does not match the {spec.name} variables table ({spec.source}): "
                           + "; ".join(problems))
    return md


def _problems(md: ModelDescription, spec: PlantSpec, fmi_version: int) -> list[str]:
    if not md.fmiVersion.startswith(f"{fmi_version}."):
        return [f"it is an FMI {md.fmiVersion} FMU, expected FMI {fmi_version}"]
    if md.coSimulation is None:
        return ["it has no co-simulation interface"]
    if md.coSimulation.modelIdentifier != spec.name:
        return [f"its model identifier is {md.coSimulation.modelIdentifier!r}, expected {spec.name!r}"]
    in_fmu = {v.name: v for v in md.modelVariables}
    problems = []
    for var in spec.variables:
        found = in_fmu.pop(var.name, None)
        expected = (var.value_reference, var.causality, _FMI_TYPES[fmi_version][var.type])
        if found is None:
            problems.append(f"variable {var.name!r} is missing")
        elif (found.valueReference, found.causality, found.type) != expected:
            problems.append(f"variable {var.name!r} is (valueReference, causality, type) = "
                            f"{(found.valueReference, found.causality, found.type)}, expected {expected}")
    extra = sorted(n for n, v in in_fmu.items() if v.causality != "independent")
    if extra:
        problems.append(f"variables not in the table: {extra}")
    return problems

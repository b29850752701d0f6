"""Build the test suite's own toy FMUs (FMI 2.0 and 3.0 co-simulation) from ``sources/``.

Two models, each a list of :class:`ToyVariable` rows from which the model description is
written, compiled with the system C compiler against fmpy's FMI headers and zipped::

    path = build_toy_fmu("StateSpace2", 3, out_dir)

``Feedthrough`` copies each input to its output, one pair per FMI type (Float64, Int32,
Boolean, String; Float32 and a Float64[2] array in FMI 3). ``StateSpace2`` has two inputs, two
outputs and two states ``x1``, ``x2`` with start values of their own (no ``<output>_0``
parameters); a step ending after its parameter ``fail_after`` fails.
"""

from __future__ import annotations

import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import fmpy

SOURCES = Path(__file__).resolve().parent / "sources"
HEADERS = Path(fmpy.__file__).resolve().parent / "c-code"
#: binaries/<platform>/ of each FMI version on 64-bit Linux.
PLATFORM = {2: "linux64", 3: "x86_64-linux"}


@dataclass(frozen=True)
class ToyVariable:
    """One model variable: FMI 3 type name (FMI 2 gets its own), causality, variability.

    ``start`` is written as given (``None``: no start); ``size`` > 1 makes an FMI 3 array.
    """

    name: str
    value_reference: int
    type: str
    causality: str
    variability: str = "continuous"
    start: object = None
    initial: str | None = None
    unit: str = ""
    size: int = 1


_FMI2_TYPE = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "String": "String"}

FEEDTHROUGH = (
    ToyVariable("Float64_continuous_input", 1, "Float64", "input", start=0.0, unit="V"),
    ToyVariable("Float64_continuous_output", 2, "Float64", "output", initial="calculated", unit="V"),
    ToyVariable("gain", 3, "Float64", "parameter", "tunable", start=1.0, initial="exact"),
    ToyVariable("Int32_input", 100, "Int32", "input", "discrete", start=0),
    ToyVariable("Int32_output", 101, "Int32", "output", "discrete", initial="calculated"),
    ToyVariable("Int32_parameter", 102, "Int32", "parameter", "fixed", start=3, initial="exact"),
    ToyVariable("Boolean_input", 200, "Boolean", "input", "discrete", start=False),
    ToyVariable("Boolean_output", 201, "Boolean", "output", "discrete", initial="calculated"),
    ToyVariable("Boolean_parameter", 202, "Boolean", "parameter", "fixed", start=False, initial="exact"),
    ToyVariable("String_input", 300, "String", "input", "discrete", start=""),
    ToyVariable("String_output", 301, "String", "output", "discrete", initial="calculated"),
)
FEEDTHROUGH_FMI3_ONLY = (
    ToyVariable("Float32_continuous_input", 400, "Float32", "input", start=0.0),
    ToyVariable("Float32_continuous_output", 401, "Float32", "output", initial="calculated"),
    ToyVariable("Float64_array_input", 500, "Float64", "input", start="0 0", size=2),
    ToyVariable("Float64_array_output", 501, "Float64", "output", initial="calculated", size=2),
)
STATE_SPACE = (
    ToyVariable("u1", 1, "Float64", "input", start=0.0, unit="N"),
    ToyVariable("u2", 2, "Float64", "input", start=0.0, unit="N"),
    ToyVariable("y1", 3, "Float64", "output", initial="calculated", unit="m"),
    ToyVariable("y2", 4, "Float64", "output", initial="calculated", unit="m/s"),
    ToyVariable("x1", 5, "Float64", "local", start=1.0, initial="exact", unit="m"),
    ToyVariable("x2", 6, "Float64", "local", start=-0.5, initial="exact", unit="m/s"),
    ToyVariable("k", 7, "Float64", "parameter", "fixed", start=2.0, initial="exact"),
    ToyVariable("c", 8, "Float64", "parameter", "tunable", start=0.5, initial="exact"),
    ToyVariable("fail_after", 9, "Float64", "parameter", "fixed", start=1e9, initial="exact", unit="s"),
)

MODELS = {"Feedthrough": ("feedthrough.c", FEEDTHROUGH), "StateSpace2": ("state_space.c", STATE_SPACE)}


def variables_of(model: str, fmi_version: int) -> tuple[ToyVariable, ...]:
    """The variables of ``model`` in FMI ``fmi_version`` (FMI 2 has no Float32 and no arrays)."""
    rows = MODELS[model][1]
    return rows + FEEDTHROUGH_FMI3_ONLY if model == "Feedthrough" and fmi_version == 3 else rows


def _text(value: object) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def _attrs(v: ToyVariable, fmi_version: int) -> str:
    attrs = [f'name="{v.name}"', f'valueReference="{v.value_reference}"', f'causality="{v.causality}"',
             f'variability="{v.variability}"']
    if v.initial:
        attrs.append(f'initial="{v.initial}"')
    return " ".join(attrs)


def _fmi2_variable(v: ToyVariable) -> str:
    kind = _FMI2_TYPE[v.type]
    extra = f' unit="{v.unit}"' if v.unit else ""
    if v.start is not None:
        extra += f" start={quoteattr(_text(v.start))}"
    return f"    <ScalarVariable {_attrs(v, 2)}><{kind}{extra}/></ScalarVariable>"


def _fmi3_variable(v: ToyVariable) -> str:
    extra = f' unit="{v.unit}"' if v.unit else ""
    inner = f'<Dimension start="{v.size}"/>' if v.size > 1 else ""
    if v.start is not None and v.type == "String":
        inner += f"<Start value={quoteattr(_text(v.start))}/>"
    elif v.start is not None:
        extra += f" start={quoteattr(_text(v.start))}"
    return f"    <{v.type} {_attrs(v, 3)}{extra}>{inner}</{v.type}>"


def model_description(model: str, fmi_version: int) -> str:
    """The ``modelDescription.xml`` of ``model`` for FMI ``fmi_version``."""
    rows = variables_of(model, fmi_version)
    units = sorted({v.unit for v in rows if v.unit})
    unit_xml = "".join(f'<Unit name="{u}"/>' for u in units)
    cs = f'<CoSimulation modelIdentifier="{model}" canHandleVariableCommunicationStepSize="true"/>'
    if fmi_version == 2:
        body = "\n".join(_fmi2_variable(v) for v in rows)
        index = {v.name: i + 1 for i, v in enumerate(rows)}
        outs = "".join(f'<Unknown index="{index[v.name]}"/>' for v in rows if v.causality == "output")
        return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="2.0" '
                f'modelName="{model}" guid="{{toy-{model}-2}}" numberOfEventIndicators="0">\n  {cs}\n'
                f"  <UnitDefinitions>{unit_xml}</UnitDefinitions>\n  <ModelVariables>\n{body}\n  </ModelVariables>\n"
                f"  <ModelStructure><Outputs>{outs}</Outputs><InitialUnknowns>{outs}</InitialUnknowns>"
                f"</ModelStructure>\n</fmiModelDescription>\n")
    time = '    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>'
    body = "\n".join([time] + [_fmi3_variable(v) for v in rows])
    outs = "".join(f'<Output valueReference="{v.value_reference}"/>' for v in rows if v.causality == "output")
    inits = "".join(f'<InitialUnknown valueReference="{v.value_reference}"/>' for v in rows if v.causality == "output")
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="3.0" '
            f'modelName="{model}" instantiationToken="{{toy-{model}-3}}">\n  {cs}\n'
            f"  <UnitDefinitions>{unit_xml}</UnitDefinitions>\n  <ModelVariables>\n{body}\n  </ModelVariables>\n"
            f"  <ModelStructure>{outs}{inits}</ModelStructure>\n</fmiModelDescription>\n")


def build_toy_fmu(model: str, fmi_version: int, out_dir: Path) -> Path:
    """Compile ``model`` for FMI ``fmi_version`` and zip it as ``out_dir/fmi<v>/<model>.fmu``.

    Raises
    ------
    subprocess.CalledProcessError
        If the compiler fails (its output in ``stderr``).
    """
    folder = Path(out_dir) / f"fmi{fmi_version}"
    folder.mkdir(parents=True, exist_ok=True)
    library = folder / f"{model}.so"
    sources = [SOURCES / MODELS[model][0], SOURCES / "toy.c", SOURCES / f"fmi{fmi_version}_toy.c",
               SOURCES / f"fmi{fmi_version}_unsupported.c"]
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-std=c99", "-Wall", "-Werror", f"-I{HEADERS}",
                    f"-I{SOURCES}", "-o", str(library), *map(str, sources), "-lm"],
                   check=True, capture_output=True, text=True)
    path = folder / f"{model}.fmu"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("modelDescription.xml", model_description(model, fmi_version))
        archive.write(library, f"binaries/{PLATFORM[fmi_version]}/{model}.so")
    library.unlink()
    return path

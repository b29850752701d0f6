"""Code generation from a plant's variables table (docs/fmus.md).

From one :class:`~plant_emulators.variables.PlantSpec` this writes

* ``modelDescription.xml`` for FMI 2.0 and for FMI 3.0 co-simulation,
* ``buildDescription.xml`` (FMI 3.0 ``sources/``),
* ``variables.h``: the value-reference enum, the ``Variables`` struct, the defaults, the
  get/set switches and the bounds table the C framework checks values against.

Nothing here knows a plant: every name, default, unit and bound comes from the table.
"""

from __future__ import annotations

import re
import uuid
from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

from ..variables import PlantSpec, Variable, VariablesTableError

GENERATION_TOOL = "afc-hil plant_emulators.fmu.codegen"

#: SI base-unit exponents (and factor) of the units the tables use; a unit not listed here
#: is still declared, without a BaseUnit.
BASE_UNITS: dict[str, dict[str, float]] = {
    "s": {"s": 1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "A": {"A": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "V.s/rad": {"kg": 1, "m": 2, "s": -2, "A": -1, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "1/s": {"s": -1},
    "Hz": {"s": -1},
    "gal": {"m": 3, "factor": 0.003785411784},
    "gal/s": {"m": 3, "s": -1, "factor": 0.003785411784},
}


def instantiation_token(digest: str) -> str:
    """The FMI 2 ``guid`` / FMI 3 ``instantiationToken``: ``{8-4-4-4-12}`` from a hex digest."""
    return "{" + str(uuid.UUID(hex=digest[:32])) + "}"


def _number(value: float | int, integer: bool) -> str:
    """A start/min/max literal valid in XML and C: shortest round-trip float, plain int."""
    return str(int(value)) if integer else repr(float(value))


def _variability(v: Variable) -> str:
    if v.causality == "parameter":
        return v.variability
    return "continuous" if v.type == "Real" else "discrete"


def _initial(v: Variable) -> str | None:
    """The ``initial`` attribute written: outputs and locals are calculated; inputs and
    parameters carry none (their default, ``exact``)."""
    return "calculated" if v.causality in ("output", "local") else None


def _has_start(v: Variable) -> bool:
    return v.causality in ("input", "parameter")


def _unit_definitions(spec: PlantSpec, extra_units: Sequence[str] = ()) -> str:
    """``UnitDefinitions`` declaring every unit the table uses (and ``extra_units``)."""
    units = sorted({v.unit for v in spec.variables if v.unit} | set(extra_units))
    lines = ["  <UnitDefinitions>"]
    for unit in units:
        base = BASE_UNITS.get(unit)
        if base is None:
            lines.append(f"    <Unit name={quoteattr(unit)}/>")
            continue
        attrs = " ".join(f'{k}="{_number(e, k != "factor")}"' for k, e in base.items())
        lines += [f"    <Unit name={quoteattr(unit)}>", f"      <BaseUnit {attrs}/>", "    </Unit>"]
    lines.append("  </UnitDefinitions>")
    return "\n".join(lines) if len(lines) > 2 else ""


def _type_attrs(v: Variable) -> str:
    integer = v.type == "Integer"
    attrs = []
    if _has_start(v):
        attrs.append(f'start="{_number(v.start, integer)}"')
    if v.unit and not integer:
        attrs.append(f"unit={quoteattr(v.unit)}")
    if v.min is not None:
        attrs.append(f'min="{_number(v.min, integer)}"')
    if v.max is not None:
        attrs.append(f'max="{_number(v.max, integer)}"')
    return " ".join(attrs)


def _description(v: Variable) -> str:
    text = v.description
    if v.provenance:
        text = f"{text} {v.provenance}".strip()
    return text


def _fmi2_variable(v: Variable) -> str:
    initial = _initial(v)
    head = (
        f'    <ScalarVariable name={quoteattr(v.name)} valueReference="{v.value_reference}" '
        f'causality="{v.causality}" variability="{_variability(v)}"'
        + (f' initial="{initial}"' if initial else "")
        + f" description={quoteattr(_description(v))}>"
    )
    return f"{head}\n      <{v.type} {_type_attrs(v)}/>\n    </ScalarVariable>"


def _fmi3_variable(v: Variable) -> str:
    element = "Float64" if v.type == "Real" else "Int32"
    initial = _initial(v)
    attrs = [
        f"name={quoteattr(v.name)}",
        f'valueReference="{v.value_reference}"',
        f'causality="{v.causality}"',
        f'variability="{_variability(v)}"',
    ]
    if initial:
        attrs.append(f'initial="{initial}"')
    attrs.append(f"description={quoteattr(_description(v))}")
    type_attrs = _type_attrs(v)
    return f"    <{element} {' '.join(attrs)}{' ' + type_attrs if type_attrs else ''}/>"


def fmi2_model_description(spec: PlantSpec, token: str, source_files: Sequence[str]) -> str:
    """The FMI 2.0 co-simulation ``modelDescription.xml`` of ``spec``.

    Outputs are ``initial="calculated"`` (from the ``<output>_0`` parameters) and listed in
    ``ModelStructure/Outputs`` and ``InitialUnknowns`` by their 1-based index in
    ``ModelVariables``, which is the value reference (the row number); ``source_files`` are the C files of
    ``sources/`` to compile.
    """
    outputs = spec.of("output")
    files = "\n".join(f"        <File name={quoteattr(f)}/>" for f in source_files)
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(spec.name)} guid="{token}"'
        f" description={quoteattr(spec.description)} generationTool={quoteattr(GENERATION_TOOL)}"
        ' variableNamingConvention="flat" numberOfEventIndicators="0">',
        f'  <CoSimulation modelIdentifier={quoteattr(spec.name)} canHandleVariableCommunicationStepSize="true"'
        ' canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"'
        ' canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"'
        ' canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false">',
        "    <SourceFiles>",
        files,
        "    </SourceFiles>",
        "  </CoSimulation>",
        _unit_definitions(spec),
        "  <ModelVariables>",
        *(_fmi2_variable(v) for v in spec.variables),
        "  </ModelVariables>",
        "  <ModelStructure>",
        "    <Outputs>",
        *(f'      <Unknown index="{v.value_reference}"/>' for v in outputs),
        "    </Outputs>",
        "    <InitialUnknowns>",
        *(f'      <Unknown index="{v.value_reference}"/>' for v in outputs),
        "    </InitialUnknowns>",
        "  </ModelStructure>",
        "</fmiModelDescription>",
    ]
    return "\n".join(p for p in parts if p) + "\n"


def fmi3_model_description(spec: PlantSpec, token: str) -> str:
    """The FMI 3.0 co-simulation ``modelDescription.xml`` of ``spec`` (``time`` is value reference 0)."""
    outputs = spec.of("output")
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="3.0" modelName={quoteattr(spec.name)} instantiationToken="{token}"'
        f" description={quoteattr(spec.description)} generationTool={quoteattr(GENERATION_TOOL)}"
        ' variableNamingConvention="flat">',
        f'  <CoSimulation modelIdentifier={quoteattr(spec.name)} canHandleVariableCommunicationStepSize="true"'
        ' canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false"'
        ' providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false"'
        ' canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>',
        _unit_definitions(spec, extra_units=("s",)),
        "  <ModelVariables>",
        '    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"'
        ' description="simulation time" unit="s"/>',
        *(_fmi3_variable(v) for v in spec.variables),
        "  </ModelVariables>",
        "  <ModelStructure>",
        *(f'    <Output valueReference="{v.value_reference}"/>' for v in outputs),
        *(f'    <InitialUnknown valueReference="{v.value_reference}"/>' for v in outputs),
        "  </ModelStructure>",
        "</fmiModelDescription>",
    ]
    return "\n".join(p for p in parts if p) + "\n"


def fmi3_build_description(spec: PlantSpec, source_files: Sequence[str]) -> str:
    """``sources/buildDescription.xml`` (FMI 3.0): one C99 file set, flags of docs/fmus.md."""
    files = "\n".join(f"      <SourceFile name={quoteattr(f)}/>" for f in source_files)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<fmiBuildDescription fmiVersion="3.0">\n'
        f"  <BuildConfiguration modelIdentifier={quoteattr(spec.name)}"
        ' description="compile with -O3 -ffp-contract=off (no fused multiply-add, no -ffast-math) and link libm">\n'
        '    <SourceFileSet language="C99" compilerOptions="-O3 -ffp-contract=off">\n'
        f"{files}\n"
        "    </SourceFileSet>\n"
        "  </BuildConfiguration>\n"
        "</fmiBuildDescription>\n"
    )


_C_TYPES = {"Real": "double", "Integer": "int32_t"}
_C_CAUSALITY = {"input": "CAUSALITY_INPUT", "output": "CAUSALITY_OUTPUT",
                "parameter": "CAUSALITY_PARAMETER", "local": "CAUSALITY_LOCAL"}
_C_VARIABILITY = {"continuous": "VARIABILITY_CONTINUOUS", "discrete": "VARIABILITY_DISCRETE",
                  "fixed": "VARIABILITY_FIXED", "tunable": "VARIABILITY_TUNABLE"}


def _c_comment(text: str) -> str:
    return text.replace("*/", "* /")


def _c_info(v: Variable) -> str:
    lo = "1, " + _number(v.min, False) if v.min is not None else "0, 0.0"
    hi = "1, " + _number(v.max, False) if v.max is not None else "0, 0.0"
    kind = "TYPE_REAL" if v.type == "Real" else "TYPE_INTEGER"
    return (f'    {{"{v.name}", {_C_CAUSALITY[v.causality]}, {_C_VARIABILITY[_variability(v)]}, '
            f"{kind}, {lo}, {hi}}},")


def _c_switch(spec: PlantSpec, kind: str, getter: bool) -> list[str]:
    ctype = _C_TYPES[kind]
    fn = f"variables_{'get' if getter else 'set'}_{'real' if kind == 'Real' else 'integer'}"
    sig = (f"static inline int {fn}(const Variables *v, unsigned vr, {ctype} *value)" if getter
           else f"static inline int {fn}(Variables *v, unsigned vr, {ctype} value)")
    body = [sig + " {", "    switch (vr) {"]
    for var in spec.variables:
        if var.type == kind:
            stmt = f"*value = v->{var.name};" if getter else f"v->{var.name} = value;"
            body.append(f"    case vr_{var.name}: {stmt} return 0;")
    unused = [] if any(var.type == kind for var in spec.variables) else ["    (void)v; (void)value;"]
    return body + ["    default: break;", "    }", *unused, "    return -1;", "}", ""]


_C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if inline int "
    "long register restrict return short signed sizeof static struct switch typedef union unsigned void "
    "volatile while time".split()
)


def check_c_names(spec: PlantSpec) -> None:
    """Every variable name must be a C identifier (it becomes a struct field and ``vr_<name>``).

    Raises
    ------
    VariablesTableError
        Naming the table and the offending variable.
    """
    for v in spec.variables:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", v.name) or v.name in _C_KEYWORDS:
            raise VariablesTableError(f"{spec.source}: variable name {v.name!r} is not usable as a C "
                                      "identifier (letters, digits, '_'; not a C keyword or 'time')")


def variables_header(spec: PlantSpec, token: str) -> str:
    """The generated ``variables.h`` of ``spec`` (never edited by hand).

    It holds ``MODEL_IDENTIFIER``, ``INSTANTIATION_TOKEN``, the ``ValueReference`` enum
    (``vr_<name>`` = row number), the ``Variables`` struct, ``variables_set_defaults()``, the
    ``variables_get/set_real/integer()`` switches and ``VARIABLE_INFO[]`` (causality,
    variability, type and bounds by value reference) that the framework checks against.
    """
    check_c_names(spec)
    n = len(spec.variables)
    lines = [
        f"/* variables.h of {spec.name}: GENERATED by {GENERATION_TOOL} from",
        f" * fmus/{spec.name}/variables.toml. Do not edit. */",
        "#ifndef AFC_HIL_VARIABLES_H",
        "#define AFC_HIL_VARIABLES_H",
        "",
        "#include <stdint.h>",
        "",
        f"#define MODEL_IDENTIFIER {spec.name}",
        f'#define MODEL_IDENTIFIER_STRING "{spec.name}"',
        f'#define INSTANTIATION_TOKEN "{token}"',
        f"#define N_VARIABLES {n}",
        "",
        "typedef enum {",
        *(f"    vr_{v.name} = {v.value_reference}," for v in spec.variables),
        "} ValueReference;",
        "",
        "typedef struct {",
        *(f"    {_C_TYPES[v.type]} {v.name}; /* {_c_comment(v.unit or '-')}: {_c_comment(v.description)} */"
          for v in spec.variables),
        "} Variables;",
        "",
        "typedef enum { CAUSALITY_INPUT, CAUSALITY_OUTPUT, CAUSALITY_PARAMETER, CAUSALITY_LOCAL } Causality;",
        "typedef enum { VARIABILITY_CONTINUOUS, VARIABILITY_DISCRETE, VARIABILITY_FIXED, VARIABILITY_TUNABLE } Variability;",
        "typedef enum { TYPE_REAL = 0, TYPE_INTEGER = 1 } VariableType;",
        "typedef struct {",
        "    const char *name;",
        "    Causality causality;",
        "    Variability variability;",
        "    VariableType type;",
        "    int has_min;",
        "    double min;",
        "    int has_max;",
        "    double max;",
        "} VariableInfo;",
        "",
        "/* Indexed by value reference; entry 0 is unused (FMI 3: time). */",
        f"static const VariableInfo VARIABLE_INFO[N_VARIABLES + 1] = {{",
        '    {"time", CAUSALITY_LOCAL, VARIABILITY_CONTINUOUS, TYPE_REAL, 0, 0.0, 0, 0.0},',
        *(_c_info(v) for v in spec.variables),
        "};",
        "",
        "static inline void variables_set_defaults(Variables *v) {",
        *(f"    v->{v.name} = {_number(v.start, v.type == 'Integer')};" for v in spec.variables),
        "}",
        "",
        *_c_switch(spec, "Real", True),
        *_c_switch(spec, "Real", False),
        *_c_switch(spec, "Integer", True),
        *_c_switch(spec, "Integer", False),
        "#endif",
    ]
    return "\n".join(lines) + "\n"

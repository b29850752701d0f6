"""A fault as a scenario event: what (``kind``), where (``target``), when (``start_s`` for
``duration_s``, or for ever) and how strong (the kind's parameters).

Two ways in, one result (:class:`FaultSpec`):

* an experiment file's ``[[faults]]`` tables (:func:`parse_fault_tables`)::

      [[faults]]
      kind = "sensor_offset"
      target = "pend_angle"
      start_s = 2.0
      duration_s = 1.0          # leave it out: for ever
      offset = 0.05

* the CLI's ``--fault KIND:TARGET:key=value,...`` (:func:`parse_fault_option`)::

      --fault sensor_offset:pend_angle:start_s=2,duration_s=1,offset=0.05

Every error is a :class:`FaultError` of one line naming the fault and what is wrong.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from afc_hil.faults.kinds import FAULTS, FaultError, check_params

#: The keys of a ``[[faults]]`` table that are not the kind's parameters.
WINDOW_KEYS = ("kind", "target", "start_s", "duration_s")


@dataclass(frozen=True)
class FaultSpec:
    """One fault of a run.

    Attributes
    ----------
    kind : str
        A registered fault kind (:data:`~afc_hil.faults.kinds.FAULTS`).
    target : str
        A sensor name, ``actuator`` (or a plant input's name), a bus frame (``Command``,
        ``Sensors``, ``any``), or a node (``controller``, ``rig``).
    start_s : float
        When it starts (s, experiment time, >= 0).
    duration_s : float
        How long it lasts (s, > 0); ``inf``: for ever.
    params : Mapping
        The kind's parameters, every one filled in (defaults included).
    """

    kind: str
    target: str
    start_s: float = 0.0
    duration_s: float = math.inf
    params: Mapping[str, float | int | str] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def end_s(self) -> float:
        """When it ends (s; inf for ever)."""
        return self.start_s + self.duration_s

    @property
    def family(self) -> str:
        """``sensor``, ``actuator``, ``bus`` or ``process``."""
        return FAULTS.get(self.kind).family

    def active(self, t: float) -> bool:
        """True while ``start_s <= t < end_s``."""
        return self.start_s <= t < self.end_s

    def label(self) -> str:
        """``kind:target`` (a figure's and a table's name for it)."""
        return f"{self.kind}:{self.target}"

    def as_dict(self) -> dict[str, Any]:
        """A plain dict (for JSON and the ``/faults`` channel); ``duration_s`` inf as ``"inf"``."""
        return {"kind": self.kind, "target": self.target, "start_s": self.start_s,
                "duration_s": self.duration_s if math.isfinite(self.duration_s) else "inf",
                "params": dict(self.params)}


def make_fault(kind: str, target: str, start_s: object = 0.0, duration_s: object = math.inf,
               params: Mapping[str, object] | None = None, where: str = "fault") -> FaultSpec:
    """A checked :class:`FaultSpec` (the kind's parameters filled in with their defaults).

    Raises
    ------
    FaultError
        An unknown kind (with the known ones), a bad window, an unknown or wrong parameter.
    """
    if not isinstance(kind, str) or kind not in FAULTS:
        raise FaultError(f"{where}: unknown fault kind {kind!r} (known: {', '.join(FAULTS.names())})")
    where = f"{where} {kind!r}"
    if not isinstance(target, str) or not target:
        raise FaultError(f"{where}: 'target' must be a non-empty string, got {target!r}")
    start = _number(start_s, f"{where}: 'start_s'")
    duration = _number(duration_s, f"{where}: 'duration_s'")
    if not (0.0 <= start < math.inf):
        raise FaultError(f"{where}: 'start_s' must be >= 0 s and finite, got {start_s!r}")
    if not duration > 0.0:
        raise FaultError(f"{where}: 'duration_s' must be > 0 s (leave it out for ever), got {duration_s!r}")
    registered = FAULTS.get(kind)
    problem = registered.cls.check_target(target) if hasattr(registered.cls, "check_target") else None
    if problem:
        raise FaultError(f"{where}: {problem}")
    params = dict(params or {})
    if registered.family == "process":
        params, duration = _down_window(registered, params, duration, where)
    full = check_params(registered, params, where)
    return FaultSpec(kind, target, start, duration, MappingProxyType(full))


def _down_window(kind, params: dict, duration: float, where: str) -> tuple[dict, float]:
    """A process fault's window is its down time: ``duration_s`` = ``down_s`` (either given, or
    both equal; neither: the kind's default ``down_s``)."""
    if "down_s" not in params:
        down = duration if math.isfinite(duration) else kind.parameters()["down_s"]
        return {**params, "down_s": down}, down
    down = _number(params["down_s"], f"{where}: 'down_s'")
    if math.isfinite(duration) and duration != down:
        raise FaultError(f"{where}: 'duration_s' ({duration:g} s) and 'down_s' ({down:g} s) differ: a process "
                         "fault lasts its down time, give one of them")
    return params, down


def parse_fault_tables(value: object, where: str = "[[faults]]") -> tuple[FaultSpec, ...]:
    """An experiment file's ``faults`` (a list of tables) as fault specs."""
    if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
        raise FaultError(f"{where} must be a list of tables ([[faults]] kind = ..., target = ...), got {value!r}")
    specs = []
    for i, table in enumerate(value):
        here = f"{where} #{i + 1}"
        for key in ("kind", "target"):
            if key not in table:
                raise FaultError(f"{here}: missing key {key!r}")
        params = {k: v for k, v in table.items() if k not in WINDOW_KEYS}
        specs.append(make_fault(table["kind"], table["target"], table.get("start_s", 0.0),
                                table.get("duration_s", math.inf), params, here))
    return tuple(specs)


def parse_fault_option(text: str) -> FaultSpec:
    """``KIND:TARGET[:key=value,...]`` (the CLI's ``--fault``); values are numbers, ``inf``,
    or words (a bus frame's name)."""
    where = f"--fault {text!r}"
    parts = text.split(":", 2)
    if len(parts) < 2 or not parts[0] or not parts[1]:
        raise FaultError(f"{where}: expected KIND:TARGET[:key=value,...]")
    items: dict[str, object] = {}
    for item in filter(None, (parts[2].split(",") if len(parts) == 3 else [])):
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise FaultError(f"{where}: {item!r} is not key=value")
        if key in items:
            raise FaultError(f"{where}: {key!r} given twice")
        items[key] = _value(raw)
    start, duration = items.pop("start_s", 0.0), items.pop("duration_s", math.inf)
    for key in ("kind", "target"):
        if key in items:
            raise FaultError(f"{where}: {key!r} goes before the first ':' (KIND:TARGET)")
    return make_fault(parts[0], parts[1], start, duration, items, "--fault")


def faults_json(faults: Sequence[FaultSpec]) -> str:
    """The faults as JSON (the session's ``faults`` metadata)."""
    return json.dumps([f.as_dict() for f in faults], sort_keys=True)


def faults_from_json(text: str) -> tuple[FaultSpec, ...]:
    """The inverse of :func:`faults_json` ("" is no faults)."""
    if not text:
        return ()
    return tuple(make_fault(d["kind"], d["target"], d["start_s"], float(d["duration_s"]), d["params"])
                 for d in json.loads(text))


def toml_value(value: object) -> str:
    """A TOML literal of a number, inf, bool, string, list or inline table."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"
    return json.dumps(str(value))


def toml_tables(faults: Sequence[FaultSpec]) -> str:
    """``faults`` as ``[[faults]]`` tables (TOML text); parsing it gives the same specs."""
    out = []
    for f in faults:
        items = {"kind": f.kind, "target": f.target, "start_s": f.start_s, "duration_s": f.duration_s, **f.params}
        out.append("[[faults]]\n" + "".join(f"{k} = {toml_value(v)}\n" for k, v in items.items()))
    return "\n".join(out)


def _value(raw: str) -> object:
    for convert in (int, float):
        try:
            return convert(raw)
        except ValueError:
            pass
    return raw


def _number(value: object, what: str) -> float:
    if isinstance(value, str) and value in ("inf", "+inf"):
        return math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise FaultError(f"{what} must be a number, got {value!r}")
    return float(value)

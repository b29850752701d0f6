"""Checks for experiment-file tables: unknown keys (with a suggestion), types, ranges.

Every failure is a :class:`SchemaError` whose message names the table and the key, so the
loader can prefix the file and print one line.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any


class SchemaError(ValueError):
    """One thing wrong in one table: ``[table] key ...``."""


#: Tables and arrays nest at most this deep in an experiment file (the bench's own files nest
#: 3 deep: ``[reference] segments = [{...}]``); deeper is refused before anything walks it.
MAX_DEPTH = 16
#: The longest string (and key) an experiment file may hold, in characters.
MAX_STRING = 4096
#: The longest a value is shown in a message, in characters (then ``...``).
SHOWN = 60


def shown(value: Any) -> str:
    """``repr(value)`` cut to :data:`SHOWN` characters, so a message stays one short line."""
    text = repr(value)
    return text if len(text) <= SHOWN else text[:SHOWN] + "..."


def check_document(data: Mapping[str, Any]) -> None:
    """Every value of a parsed file: nesting at most :data:`MAX_DEPTH` deep, strings and keys
    at most :data:`MAX_STRING` characters and without NUL or other control characters (tab,
    newline and carriage return aside), integers within what a float holds. Iterative, so a
    deep file cannot exhaust the stack."""
    stack: list[tuple[tuple[str, ...], Any]] = [((), data)]
    while stack:
        path, value = stack.pop()
        if isinstance(value, Mapping | list):
            if len(path) > MAX_DEPTH:
                raise SchemaError(f"[top level] {_dotted(path[:MAX_DEPTH])} nests more than {MAX_DEPTH} tables "
                                  "or arrays deep")
            items = value.items() if isinstance(value, Mapping) else ((f"[{i}]", v) for i, v in enumerate(value))
            for key, item in items:
                if isinstance(value, Mapping):
                    _check_string(key, path, "key")
                stack.append(((*path, key), item))
        elif isinstance(value, str):
            _check_string(value, path, "value")
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > _FLOAT_MAX:
            raise SchemaError(f"[top level] {_dotted(path)} = {shown(value)} is larger than any number the "
                              "bench holds (a float's 1.8e308)")


_FLOAT_MAX = 1.7976931348623157e308
_ALLOWED_CONTROLS = "\t\n\r"


def _check_string(text: str, path: tuple[str, ...], what: str) -> None:
    where = f"'{_dotted(path)}'" if path else "the top level"
    subject = f"{where} =" if what == "value" else f"a key in {where}:"
    if len(text) > MAX_STRING:
        raise SchemaError(f"[top level] {subject} a string of {len(text)} characters (at most {MAX_STRING})")
    bad = next((c for c in text if (ord(c) < 0x20 or ord(c) == 0x7F) and c not in _ALLOWED_CONTROLS), None)
    if bad is not None:
        name = "a NUL" if bad == "\0" else f"the control character {bad!r}"
        raise SchemaError(f"[top level] {subject} {shown(text)} holds {name}, which no experiment value may")


def _dotted(path: tuple[str, ...]) -> str:
    return "".join(p if p.startswith("[") else f".{p}" for p in path).lstrip(".")


def check_keys(table: Mapping[str, Any], where: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> None:
    """Unknown keys (with "did you mean") and missing required keys of ``table``."""
    if not isinstance(table, Mapping):
        raise SchemaError(f"{where} must be a table, got {shown(table)}")
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(allowed)})"
            raise SchemaError(f"{where} unknown key {key!r}{hint}")
    for key in required:
        if key not in table:
            raise SchemaError(f"{where} missing key {key!r}")


def get_table(table: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    value = table.get(key, {})
    if not isinstance(value, Mapping):
        raise SchemaError(f"{where} {key!r} must be a table, got {shown(value)}")
    return value


def get_str(table: Mapping[str, Any], key: str, where: str, default: str | None = None) -> str | None:
    value = table.get(key, default)
    if value is not None and not isinstance(value, str):
        raise SchemaError(f"{where} {key!r} must be a string, got {shown(value)}")
    return value


def check_number(value: Any, what: str) -> None:
    """``value`` is a finite number (an int or a float, not a bool): SchemaError naming ``what``
    ("must be a number" for another type or NaN, "must be a finite number" for ±inf)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value:
        raise SchemaError(f"{what} must be a number, got {shown(value)}")
    if not -_FLOAT_MAX <= value <= _FLOAT_MAX:
        raise SchemaError(f"{what} must be a finite number, got {shown(value)}")


def get_path_str(table: Mapping[str, Any], key: str, where: str) -> str | None:
    """A string that names a file or folder: no control character at all (a newline or tab,
    which other strings may hold, would make the path, and every message naming it, span lines)."""
    value = get_str(table, key, where)
    if value is not None and any(ord(c) < 0x20 or ord(c) == 0x7F for c in value):
        raise SchemaError(f"{where} {key!r} = {shown(value)} is a path and holds a control character")
    return value


def get_number(table: Mapping[str, Any], key: str, where: str, default: float | None = None,
               positive: bool = False, minimum: float | None = None,
               maximum: float | None = None) -> float | None:
    value = table.get(key, default)
    if value is None:
        return None
    check_number(value, f"{where} {key!r}")
    if positive and not value > 0:
        raise SchemaError(f"{where} {key!r} must be > 0 and finite, got {shown(value)}")
    if minimum is not None and not value >= minimum:
        raise SchemaError(f"{where} {key!r} must be >= {minimum}, got {shown(value)}")
    if maximum is not None and not value <= maximum:
        raise SchemaError(f"{where} {key!r} must be <= {maximum:.6g}, got {shown(value)}")
    return float(value)


def get_int(table: Mapping[str, Any], key: str, where: str, default: int | None = None) -> int | None:
    value = table.get(key, default)
    if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
        raise SchemaError(f"{where} {key!r} must be an integer, got {shown(value)}")
    return value


def number_table(table: Mapping[str, Any], where: str) -> dict[str, float | int]:
    """A table of plant parameter or initial values: every value a finite number (the plants
    refuse NaN and ±inf in either back end; here the key is named)."""
    out: dict[str, float | int] = {}
    for key, value in table.items():
        check_number(value, f"{where} {key!r}")
        out[key] = value
    return out


def known_names(names: list[str], allowed: tuple[str, ...], where: str, what: str) -> None:
    """Every name in ``names`` must be in ``allowed`` (e.g. a plant's parameters)."""
    for name in names:
        if name not in allowed:
            close = difflib.get_close_matches(name, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(allowed)})"
            raise SchemaError(f"{where} {what} {name!r} does not exist{hint}")

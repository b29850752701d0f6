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


def check_keys(table: Mapping[str, Any], where: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> None:
    """Unknown keys (with "did you mean") and missing required keys of ``table``."""
    if not isinstance(table, Mapping):
        raise SchemaError(f"{where} must be a table, got {table!r}")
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
        raise SchemaError(f"{where} {key!r} must be a table, got {value!r}")
    return value


def get_str(table: Mapping[str, Any], key: str, where: str, default: str | None = None) -> str | None:
    value = table.get(key, default)
    if value is not None and not isinstance(value, str):
        raise SchemaError(f"{where} {key!r} must be a string, got {value!r}")
    return value


def get_number(table: Mapping[str, Any], key: str, where: str, default: float | None = None,
               positive: bool = False, minimum: float | None = None) -> float | None:
    value = table.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise SchemaError(f"{where} {key!r} must be a number, got {value!r}")
    if positive and not (0 < value < math.inf):
        raise SchemaError(f"{where} {key!r} must be > 0 and finite, got {value!r}")
    if minimum is not None and not value >= minimum:
        raise SchemaError(f"{where} {key!r} must be >= {minimum}, got {value!r}")
    return float(value)


def get_int(table: Mapping[str, Any], key: str, where: str, default: int | None = None) -> int | None:
    value = table.get(key, default)
    if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
        raise SchemaError(f"{where} {key!r} must be an integer, got {value!r}")
    return value


def number_table(table: Mapping[str, Any], where: str) -> dict[str, float | int]:
    """A table of plant parameter or initial values: every value a number (not NaN)."""
    out: dict[str, float | int] = {}
    for key, value in table.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (isinstance(value, float) and math.isnan(value)):
            raise SchemaError(f"{where} {key!r} must be a number, got {value!r}")
        out[key] = value
    return out


def known_names(names: list[str], allowed: tuple[str, ...], where: str, what: str) -> None:
    """Every name in ``names`` must be in ``allowed`` (e.g. a plant's parameters)."""
    for name in names:
        if name not in allowed:
            close = difflib.get_close_matches(name, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(allowed)})"
            raise SchemaError(f"{where} {what} {name!r} does not exist{hint}")

"""The reproduction's data files: the claims, their rules, the variants, the replication and
sweep tables and the findings, as TOML beside the experiments (``experiments/claims/``).

Every ``*.toml`` of a claims folder is read (in name order) and its top-level sections are
merged: tables (``rules``, ``variants``, ``variant_sets``, ``report_variants``,
``replication``, ``protocols``) by name, a name defined twice being an error; arrays (``claims``, ``sweeps``,
``findings``) by concatenation, in file order. Each entry remembers the file it came from, so
an error is one line naming the file and the key (:class:`ClaimsFileError`). The engines that
read the sections are :mod:`~afc_hil.reproduction.claims` (rules, claims),
:mod:`~afc_hil.reproduction.sweep` (variants), :mod:`~afc_hil.reproduction.plan`
(replication, protocols, sweeps) and :mod:`~afc_hil.reproduction.findings` (findings); docs/reproduction.md
documents the format.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

#: The project's claims folder (beside the project's experiment files).
PROJECT_CLAIMS_DIR = Path(__file__).resolve().parents[2] / "experiments" / "claims"

#: The sections a claims file may have: merged by name (tables) or concatenated (arrays).
TABLE_SECTIONS = ("rules", "variants", "variant_sets", "report_variants", "replication", "protocols")
ARRAY_SECTIONS = ("claims", "sweeps", "findings")


class ClaimsFileError(ValueError):
    """A claims file is malformed: one line naming the file and the key."""

    def __init__(self, file: Path | str, key: str, problem: str) -> None:
        super().__init__(f"{file}: {key}: {problem}")
        self.file, self.key, self.problem = str(file), key, problem


@dataclass(frozen=True)
class Entry:
    """One entry of a section: its value, the file it came from and its key there
    (``claims[3]``, ``variants.rip_lqr``)."""

    value: Any
    file: Path
    key: str

    def error(self, problem: str, subkey: str = "") -> ClaimsFileError:
        """The one-line error about this entry (``subkey`` appended to its key)."""
        return ClaimsFileError(self.file, self.key + subkey, problem)


@dataclass(frozen=True)
class ClaimsData:
    """The merged sections of one or more claims folders.

    ``tables[section]`` maps each name to its :class:`Entry`; ``arrays[section]`` lists the
    entries in file order.
    """

    tables: Mapping[str, Mapping[str, Entry]]
    arrays: Mapping[str, tuple[Entry, ...]]

    def table(self, section: str) -> Mapping[str, Entry]:
        return self.tables.get(section, MappingProxyType({}))

    def array(self, section: str) -> tuple[Entry, ...]:
        return self.arrays.get(section, ())


def _read(path: Path) -> Mapping[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ClaimsFileError(path, "(syntax)", str(exc)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ClaimsFileError(path, "(file)", f"cannot be read ({exc})") from None


def claims_files(folder: Path | str) -> list[Path]:
    """The ``*.toml`` files of a claims folder, in name order (an error if there is none)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ClaimsFileError(folder, "(folder)", "is not a folder of claims files")
    files = sorted(folder.glob("*.toml"))
    if not files:
        raise ClaimsFileError(folder, "(folder)", "has no claims files (*.toml)")
    return files


def read_claims_data(folders: Sequence[Path | str]) -> ClaimsData:
    """Every claims file of ``folders`` (in that order, each folder's files in name order), merged."""
    tables: dict[str, dict[str, Entry]] = {s: {} for s in TABLE_SECTIONS}
    arrays: dict[str, list[Entry]] = {s: [] for s in ARRAY_SECTIONS}
    for path in (p for folder in folders for p in claims_files(folder)):
        for section, value in _read(path).items():
            if section in TABLE_SECTIONS:
                _merge_table(tables[section], section, value, path)
            elif section in ARRAY_SECTIONS:
                _append_array(arrays[section], section, value, path)
            else:
                raise ClaimsFileError(path, section, "unknown section (known: "
                                      + ", ".join(TABLE_SECTIONS + ARRAY_SECTIONS) + ")")
    return ClaimsData(MappingProxyType({k: MappingProxyType(v) for k, v in tables.items()}),
                      MappingProxyType({k: tuple(v) for k, v in arrays.items()}))


def _merge_table(into: dict[str, Entry], section: str, value: Any, path: Path) -> None:
    if not isinstance(value, dict):
        raise ClaimsFileError(path, section, f"must be a table, got {value!r}")
    for name, item in value.items():
        key = f"{section}.{name}"
        if name in into:
            raise ClaimsFileError(path, key, f"defined twice (first in {into[name].file})")
        into[name] = Entry(item, path, key)


def _append_array(into: list[Entry], section: str, value: Any, path: Path) -> None:
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ClaimsFileError(path, section, f"must be an array of tables ([[{section}]]), got {value!r}")
    into.extend(Entry(item, path, f"{section}[{i}]") for i, item in enumerate(value))


def check_keys(entry: Entry, table: Any, allowed: Sequence[str], required: Sequence[str] = (),
               subkey: str = "") -> Mapping[str, Any]:
    """``table`` (part of ``entry`` at ``subkey``) as a mapping with only ``allowed`` keys and
    every ``required`` one, or the one-line error."""
    if not isinstance(table, dict):
        raise entry.error(f"must be a table, got {table!r}", subkey)
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise entry.error(f"unknown key {unknown[0]!r} (known: {', '.join(allowed)})", subkey)
    missing = [k for k in required if k not in table]
    if missing:
        raise entry.error(f"missing key {missing[0]!r}", subkey)
    return table


def get_typed(entry: Entry, table: Mapping[str, Any], key: str, kind: type | tuple[type, ...], default: Any = None,
              subkey: str = "") -> Any:
    """``table[key]`` checked to be of ``kind`` (``default`` when absent and not None)."""
    if key not in table:
        if default is None:
            raise entry.error(f"missing key {key!r}", subkey)
        return default
    value = table[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise entry.error(f"must be {names}, got {value!r}", f"{subkey}.{key}")
    return value


def frozen(value: Any, top: bool = True) -> Any:
    """A TOML value made immutable as the bench's literals were: the top-level table as a
    read-only mapping, arrays as tuples, nested tables as plain dicts of frozen values."""
    if isinstance(value, dict):
        inner = {k: frozen(v, top=False) for k, v in value.items()}
        return MappingProxyType(inner) if top else inner
    if isinstance(value, list):
        return tuple(frozen(v, top=False) for v in value)
    return value

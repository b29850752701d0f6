"""Small sweep files for the tests: short runs, few points (the machine is shared)."""

from __future__ import annotations

import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"
KEEPS_BALANCE = "balanced == true and saturated_fraction <= 0.05"


def write_sweep(folder: Path, body: str, experiments=("p97_rip_lqr",), name: str = "t") -> Path:
    """A sweep file in ``folder`` over the project's ``experiments`` (by stem), ``body`` after the header."""
    files = ", ".join(f'"{EXPERIMENTS / e}.toml"' for e in experiments)
    path = folder / f"{name}.toml"
    path.write_text(f'name = "{name}"\nexperiments = [{files}]\n{body}')
    return path


def same(a: object, b: object) -> bool:
    """Equal, NaN equal to NaN."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def differences(rows_a: list[dict], rows_b: list[dict]) -> list[str]:
    """Where two tables' rows differ (empty: row for row the same)."""
    if len(rows_a) != len(rows_b):
        return [f"{len(rows_a)} rows vs {len(rows_b)}"]
    return [f"row {i} {k}: {a[k]!r} vs {b.get(k)!r}" for i, (a, b) in enumerate(zip(rows_a, rows_b))
            for k in a.keys() | b.keys() if not same(a.get(k), b.get(k))]

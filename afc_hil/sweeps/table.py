"""The sweep's table: one row per finished point, in point order; Parquet and CSV.

Columns, in order: ``point`` (the row's index in the plan), ``experiment`` (file stem),
``controller``, ``conditions``, ``disturbance``, one column per axis, ``seed``, ``replicate``,
every metric (float64; ``balanced`` is 1.0/0.0; in the order they first appear), one
``rule_<name>`` column per rule (true, false, or null for a point that failed), ``error``
("" when the point ran) and ``session`` (the kept session's file in ``sessions/``, or "").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from afc_hil.sweeps.point_run import PointResult
from afc_hil.sweeps.points import Point

FIRST_COLUMNS = ("point", "experiment", "controller", "conditions", "disturbance")


def table_rows(points: Sequence[Point], results: Mapping[str, PointResult],
               rule_names: Sequence[str]) -> list[dict[str, object]]:
    """The rows of the points that have a result (by point key), in point order; every row
    has every column (a metric a run lacks is NaN)."""
    done = [(p, results[p.key]) for p in points if p.key in results]
    metric_names = list(dict.fromkeys(name for _, r in done for name in r.metrics))
    rows = []
    for p, r in done:
        row: dict[str, object] = {"point": p.index, "experiment": Path(p.experiment).stem, "controller": p.controller,
                                  "conditions": p.conditions, "disturbance": p.disturbance}
        row.update(p.columns)
        row.update(seed=p.seed, replicate=p.replicate)
        row.update({m: metric_float(r.metrics.get(m, math.nan)) for m in metric_names})
        row.update({f"rule_{name}": r.verdicts.get(name) for name in rule_names})
        row.update(error=r.error, session=r.session)
        rows.append(row)
    return rows


def metric_float(value: object) -> float:
    """A metric as a float (``balanced`` True → 1.0); a non-number as NaN."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def arrow_table(rows: Sequence[Mapping[str, object]], axis_names: Sequence[str], rule_names: Sequence[str]):
    """The rows as a ``pyarrow.Table`` with fixed types (so two sweeps' tables compare equal)."""
    import pyarrow as pa

    names = list(rows[0]) if rows else [*FIRST_COLUMNS, *axis_names, "seed", "replicate",
                                        *(f"rule_{n}" for n in rule_names), "error", "session"]
    rules = {f"rule_{n}" for n in rule_names}
    strings = {"experiment", "controller", "conditions", "disturbance", "error", "session"}
    columns = {}
    for name in names:
        values = [row[name] for row in rows]
        if name in strings:
            kind = pa.string()
        elif name in rules:
            kind = pa.bool_()
        elif name in ("point", "seed", "replicate") or (name in axis_names and _integers(values)):
            kind = pa.int64()
        else:
            kind = pa.float64()
        columns[name] = pa.array(values, type=kind)
    return pa.table(columns)


def _integers(values: Sequence[object]) -> bool:
    return bool(values) and all(isinstance(v, int) and not isinstance(v, bool) for v in values)


def write_table(table, folder: Path, stem: str = "points") -> tuple[Path, Path]:
    """``<stem>.parquet`` and ``<stem>.csv`` in ``folder``, each written under a temporary name
    and renamed."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from afc_hil.sessions.atomic import atomic_path

    parquet, csv = folder / f"{stem}.parquet", folder / f"{stem}.csv"
    with atomic_path(parquet) as temporary:
        pq.write_table(table, temporary)
    with atomic_path(csv) as temporary:
        pacsv.write_csv(table, temporary)
    return parquet, csv


def read_table(path: Path):
    """A sweep table written by :func:`write_table` (the Parquet file)."""
    import pyarrow.parquet as pq

    return pq.read_table(path)


__all__ = ["FIRST_COLUMNS", "arrow_table", "read_table", "table_rows", "write_table"]

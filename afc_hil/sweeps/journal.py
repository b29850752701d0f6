"""The sweep's journal: each finished point appended as one JSON line, as it finishes.

``DIR/points.jsonl`` is what survives a Ctrl-C or a crash: ``--resume`` reads it back and
runs only the points whose key is not in it. Floats are written with ``repr`` (Python's
``json``; NaN as ``NaN``), so they read back bit for bit. A line cut short by a kill is
ignored.
"""

from __future__ import annotations

import json
from pathlib import Path

from afc_hil.sweeps.point_run import PointResult

JOURNAL = "points.jsonl"


class Journal:
    """Appends results to ``folder/points.jsonl`` (``fresh``: an earlier journal is removed first)."""

    def __init__(self, folder: Path, fresh: bool) -> None:
        self.path = folder / JOURNAL
        folder.mkdir(parents=True, exist_ok=True)
        if fresh:
            self.path.unlink(missing_ok=True)
        self._file = self.path.open("a", encoding="utf-8")

    def append(self, result: PointResult) -> None:
        record = {"index": result.index, "key": result.key, "metrics": dict(result.metrics),
                  "verdicts": dict(result.verdicts), "error": result.error, "session": result.session}
        self._file.write(json.dumps(record) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "Journal":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_journal(folder: Path) -> dict[str, PointResult]:
    """The results in ``folder``'s journal by point key (the last one of a key wins)."""
    path = folder / JOURNAL
    if not path.exists():
        return {}
    out = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            r = json.loads(line)
            out[r["key"]] = PointResult(r["index"], r["key"], r["metrics"], r["verdicts"], r["error"], r["session"])
        except (json.JSONDecodeError, KeyError, TypeError):
            continue  # a line cut short when the sweep was killed
    return out


__all__ = ["JOURNAL", "Journal", "read_journal"]

"""Experiment files for the hardening tests: a real ``experiments/*.toml`` with changes."""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"
sys.path.insert(0, str(ROOT / "benchmarks"))

import reliability_files  # noqa: E402  (benchmarks/ is no package)


def experiment(tmp_path: Path, base: str, changes: dict[tuple[str, ...], Any], drop: tuple[str, ...] = (),
               duration_s: float = 0.03) -> Path:
    """``experiments/<base>`` with each ``path -> value`` of ``changes`` set (tables made as
    needed) and the top-level keys ``drop`` removed, written to ``tmp_path/experiment.toml``."""
    data = tomllib.loads((EXPERIMENTS / base).read_text())
    data["duration_s"] = duration_s
    for key in drop:
        data.pop(key, None)
    for path, value in changes.items():
        reliability_files.set_path(data, path, value)
    out = tmp_path / "experiment.toml"
    out.write_bytes(reliability_files.toml_document(data))
    return out


def one_line_error(capsys) -> str:
    """stderr of a refused command: one line, no traceback, ``afc-hil: error: ...``."""
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith("afc-hil: error: "), err
    return err

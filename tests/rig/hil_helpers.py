"""Shared by the rig tests: run an experiment with ``afc-hil run`` and with ``afc-hil hil``, compare."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from afc_hil.cli import main
from afc_hil.sessions.mcap_log import read_session

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"
#: The channels lockstep must reproduce bit for bit.
COMPARED = ("/plant/state", "/sensors", "/reference", "/control", "/controller/diagnostics")


def run_cosim(experiment: Path, out: Path, *args: str) -> Path:
    assert main(["run", str(experiment), "--out", str(out), *args]) == 0
    return out / "session.mcap"


def run_hil_subprocess(experiment: Path, out: Path, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "afc_hil.cli", "hil", str(experiment), "--out", str(out), *args],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def differences(a: Path, b: Path) -> list[str]:
    """The channel fields where two sessions differ (shape or any value, NaN equal to NaN)."""
    x, y = read_session(a), read_session(b)
    found = []
    for channel in COMPARED:
        cx, cy = x.channel(channel), y.channel(channel)
        if set(cx) != set(cy):
            found.append(f"{channel}: fields {sorted(cx)} vs {sorted(cy)}")
            continue
        for name, values in cx.items():
            other = cy[name]
            same = values.shape == other.shape and (
                np.array_equal(values, other, equal_nan=values.dtype.kind == "f"))
            if not same:
                found.append(f"{channel}.{name}")
    return found

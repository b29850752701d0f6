"""The crashing FMUs (crashing_fmus.py), built once per test session."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from crashing_fmus import build_crashing_fmu  # noqa: E402


@pytest.fixture(scope="session")
def crashing_fmu(tmp_path_factory):
    """``crashing_fmu(mode, fmi_version)`` -> the built ``.fmu`` (each built once per session)."""
    out = tmp_path_factory.mktemp("crashing_fmus")
    built: dict[tuple[str, int], Path] = {}

    def get(mode: str, fmi_version: int) -> Path:
        if (mode, fmi_version) not in built:
            try:
                built[mode, fmi_version] = build_crashing_fmu(mode, fmi_version, out)
            except subprocess.CalledProcessError as exc:
                pytest.fail(f"building the crashing FMU {mode} (FMI {fmi_version}) failed:\n{exc.stderr}")
        return built[mode, fmi_version]

    return get

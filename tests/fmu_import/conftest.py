"""The toy FMUs, built once per test session from tests/fmu_import/sources/ (toy_fmus.py)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from toy_fmus import build_toy_fmu


@pytest.fixture(scope="session")
def toy_fmu(tmp_path_factory):
    """``toy_fmu(model, fmi_version)`` -> the built ``.fmu`` (each built once per session)."""
    out = tmp_path_factory.mktemp("toy_fmus")
    built: dict[tuple[str, int], Path] = {}

    def get(model: str, fmi_version: int) -> Path:
        key = (model, fmi_version)
        if key not in built:
            try:
                built[key] = build_toy_fmu(model, fmi_version, out)
            except subprocess.CalledProcessError as exc:
                pytest.fail(f"building the toy FMU {model} (FMI {fmi_version}) failed:\n{exc.stderr}")
        return built[key]

    return get

"""Fixtures for the plant tests: the FMUs of every plant in fmus/*/, built once per session.

``fmu_dir`` builds (or reuses, by the build stamp) every FMU, FMI 2 and 3, into the default
location (``$AFC_HIL_FMU_DIR`` or ``~/.cache/afc-hil/fmus``). A plant whose sources do not
build does not stop the others: ``fmu_file(name, version)`` fails, with the compiler's
message, only the tests that need that FMU.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from plant_emulators.fmu.build import FMI_VERSIONS, FmuBuildError, build_fmu, fmu_file as _fmu_file, plant_names
from plant_emulators.fmu.locate import default_fmu_dir


@dataclass(frozen=True)
class FmuBuilds:
    """Where the session's FMUs are, and the build errors by (plant, FMI version)."""

    folder: Path
    errors: dict[tuple[str, int], str] = field(default_factory=dict)


@pytest.fixture(scope="session")
def fmu_builds() -> FmuBuilds:
    builds = FmuBuilds(default_fmu_dir())
    for name in plant_names():
        for version in FMI_VERSIONS:
            try:
                build_fmu(name, builds.folder, version)
            except FmuBuildError as exc:
                builds.errors[(name, version)] = str(exc)
    return builds


@pytest.fixture(scope="session")
def fmu_dir(fmu_builds: FmuBuilds) -> Path:
    """The folder holding ``fmi2/<Name>.fmu`` and ``fmi3/<Name>.fmu`` of every plant."""
    return fmu_builds.folder


@pytest.fixture(scope="session")
def fmu_file(fmu_builds: FmuBuilds) -> Callable[[str, int], Path]:
    """``fmu_file(name, version)``: the built ``.fmu``; fails the test if it did not build."""

    def get(name: str, version: int) -> Path:
        error = fmu_builds.errors.get((name, version))
        if error:
            pytest.fail(f"{name} (FMI {version}) did not build:\n{error}")
        return _fmu_file(fmu_builds.folder, name, version)

    return get

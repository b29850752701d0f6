"""Where the built FMUs live, and finding (or building) one.

The default folder is ``$AFC_HIL_FMU_DIR`` if set, else ``~/.cache/afc-hil/fmus``; inside
it, ``fmi2/<Name>.fmu`` and ``fmi3/<Name>.fmu`` (design.md, "FMU names").
"""

from __future__ import annotations

import os
from pathlib import Path

from .build import build_fmu, fmu_file, plant_names
from .errors import FmuFileError

#: Environment variable that overrides the default FMU folder.
FMU_DIR_ENV = "AFC_HIL_FMU_DIR"


def default_fmu_dir() -> Path:
    """``$AFC_HIL_FMU_DIR`` if set (and not empty), else ``~/.cache/afc-hil/fmus``."""
    env = os.environ.get(FMU_DIR_ENV, "").strip()
    return Path(env).expanduser() if env else Path.home() / ".cache" / "afc-hil" / "fmus"


def fmu_path(name: str, fmi_version: int = 2, build_missing: bool = True, fmu_dir: Path | None = None) -> Path:
    """The ``.fmu`` of plant ``name`` for ``fmi_version`` (2 or 3).

    Parameters
    ----------
    name : str
        Plant name (``CartPole`` ...).
    fmi_version : int
        2 or 3.
    build_missing : bool
        Build the FMU first if it is missing or older than its sources (a plant whose sources
        are not in this checkout is only looked up).
    fmu_dir : Path, optional
        Folder to use instead of :func:`default_fmu_dir`.

    Raises
    ------
    FmuFileError
        If the file does not exist (and was not built).
    """
    folder = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    if build_missing and name in plant_names():
        return build_fmu(name, folder, fmi_version).path
    path = fmu_file(folder, name, fmi_version)
    if not path.is_file():
        raise FmuFileError(f"{path}: no such FMU (build it with `afc-hil fmus build --out {folder}`)")
    return path

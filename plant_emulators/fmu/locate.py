"""Where the built FMUs live, and finding (or building) one.

The default folder is ``$AFC_HIL_FMU_DIR`` if set, else ``~/.cache/afc-hil/fmus``; inside
it, ``fmi2/<Name>.fmu`` and ``fmi3/<Name>.fmu`` (design.md, "FMU names"), each with its stamp
``<Name>.fmu.stamp`` (the sources' hash and the archive's SHA-256, :mod:`.build`). No FMU is
returned whose bytes differ from its stamp's SHA-256: the bench loads only the native code it
built.
"""

from __future__ import annotations

from pathlib import Path

from .build import build_fmu, file_sha256, fmu_file, has_sources, read_stamp
from .errors import FmuFileError
from .folder import FMU_DIR_ENV, default_fmu_dir  # noqa: F401 (the names callers import from here)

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
        If the file does not exist (and was not built), or is not the file its stamp recorded
        (:class:`~plant_emulators.fmu.build.FmuCacheError` if it must be rebuilt and the
        folder is read-only).
    """
    folder = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    if build_missing and has_sources(name):
        return build_fmu(name, folder, fmi_version).path
    path = fmu_file(folder, name, fmi_version)
    if not path.is_file():
        raise FmuFileError(f"{path}: no such FMU (build it with `afc-hil fmus build --out {folder}`)")
    check_stamped_sha256(path)
    return path


def check_stamped_sha256(path: Path) -> None:
    """Refuse (FmuFileError) a ``.fmu`` whose stamp records a SHA-256 its bytes do not have
    (a file without a stamp, e.g. a copied one, is not checked)."""
    stamp = path.with_name(path.name + ".stamp")
    recorded = read_stamp(stamp).get("fmu_sha256") if stamp.is_file() else None
    if recorded and file_sha256(path) != recorded:
        raise FmuFileError(f"{path}: the file is not the one built (its sha256 differs from its stamp's: "
                           f"it was replaced or changed); rebuild it with `afc-hil fmus build --out {path.parents[1]}`")

"""A small native helper library of the bench's own: built once from its C source with the FMUs'
compiler and flags, stamped as an FMU is, and loaded.

The fused FMU step (:mod:`.fused_step`) and the session writer's record assembler
(:mod:`afc_hil.sessions.native_records`) are such helpers. Each lives beside the FMUs, in
``<fmu_dir>/native/<name>.so``, with a stamp holding the hash of what went into it (its
sources, the headers, its loader module, the flags) and the library's own SHA-256, so only a
library the bench built from the current sources is loaded; a stale or replaced one is built
again, under the FMU folder's build lock (several processes may want it at once).
"""

from __future__ import annotations

import ctypes
import os
from pathlib import Path
from typing import Sequence

from .folder import default_fmu_dir
from .stamped import CFLAGS, LIBS, FmuBuildError, _locked, compile_library, file_sha256, files_digest, stale_reason, stamp_text

__all__ = ["build_and_load", "native_path"]


def native_path(fmu_dir: Path | None, name: str) -> Path:
    """``<fmu_dir>/native/<name>.so`` as an absolute path (default folder: :func:`~.folder.default_fmu_dir`)."""
    return Path(fmu_dir if fmu_dir is not None else default_fmu_dir()).absolute() / "native" / f"{name}.so"


def build_and_load(target: Path, sources: Sequence[Path], include_dirs: Sequence[Path], hashed: Sequence[Path],
                   label: str, loader: type[ctypes.CDLL] = ctypes.CDLL) -> ctypes.CDLL:
    """The library ``target``, built first from ``sources`` if it is missing or stale.

    ``hashed`` are the files besides the sources whose change makes it stale (the headers it
    includes, the module that loads it); ``label`` names it in a compiler's error. ``loader``
    is :class:`ctypes.CDLL`, or :class:`ctypes.PyDLL` for a library of the Python C API (its
    calls keep the GIL and raise the exception a call leaves set).

    Raises
    ------
    OSError
        The folder cannot be written, or the library cannot be loaded.
    FmuBuildError
        No compiler, or the compiler failed.
    """
    digest = files_digest((*sources, *hashed), (*CFLAGS, *LIBS))
    if stale_reason(target, digest):
        target.parent.mkdir(parents=True, exist_ok=True)
        with _locked(target.parent):
            if stale_reason(target, digest):  # another process may have built it meanwhile
                _build(target, sources, include_dirs, digest, label)
    return loader(str(target))


def _build(target: Path, sources: Sequence[Path], include_dirs: Sequence[Path], digest: str, label: str) -> None:
    """Compile ``sources`` into ``target`` (via a ``.part`` renamed into place) and stamp it."""
    part = target.with_name(f"{target.name}.{os.getpid()}.part")
    try:
        compile_library(part, list(sources), list(include_dirs), label, label)
    except FmuBuildError:
        part.unlink(missing_ok=True)
        raise
    os.replace(part, target)
    target.with_name(target.name + ".stamp").write_text(stamp_text(digest, file_sha256(target)))

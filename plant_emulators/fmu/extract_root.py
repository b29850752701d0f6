"""Where the bench unpacks FMUs and stages builds: one temporary root it owns, a folder per process.

An unpacked FMU (its shared library and resources) and a build's staging folder live under

    <temp>/afc-hil-<uid>/<kind>-<pid>-<start>/...

(``<temp>``: :func:`tempfile.gettempdir`, ``$TMPDIR``; ``<kind>``: ``fmu`` for unpacked FMUs,
``build`` for builds; ``<start>``: the process's start time in clock ticks since boot, from
``/proc/<pid>/stat``, so a reused pid is not taken for the dead process). The root is the
user's own (mode 0700). A process's folder is removed when it exits normally (``atexit``;
a user's FMU's own folder is removed when the plant is closed, in a ``finally``; the bench's
own FMUs are unpacked once per process and kept until then, :mod:`.unpacked`); the folder of a
process that was killed, or crashed inside an FMU, is removed by the next bench process that
unpacks or builds an FMU (:func:`remove_stale`), because its process is gone.

Other code asks for a fresh folder with :func:`fresh_folder` (e.g.
``fmpy.extract(path, unzipdir=fresh_folder(), include=...)``).
"""

from __future__ import annotations

import atexit
import os
import shutil
import stat
import tempfile
from functools import lru_cache
from pathlib import Path

from .errors import FmuFileError

__all__ = ["KINDS", "bench_temp_root", "fresh_folder", "process_folder", "process_start", "remove_stale"]

#: The kinds of per-process folder (a name prefix each).
KINDS = ("fmu", "build")


def bench_temp_root() -> Path:
    """``<temp>/afc-hil-<uid>``, created (mode 0700) if missing.

    Raises
    ------
    FmuFileError
        If that name is taken by a symlink, a file, or a folder another user owns or others may
        write (in a shared ``/tmp`` someone could have made it first).
    """
    root = Path(tempfile.gettempdir()) / f"afc-hil-{os.getuid()}"
    root.mkdir(mode=0o700, exist_ok=True)
    st = root.lstat()
    if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() \
            or st.st_mode & 0o022:
        raise FmuFileError(f"{root}: the bench's temporary folder is not a folder of yours that only you may "
                           f"write (owner uid {st.st_uid}, mode {stat.filemode(st.st_mode)}); remove it or set TMPDIR")
    return root


def process_start(pid: int) -> str | None:
    """Process ``pid``'s start time (field 22 of ``/proc/<pid>/stat``, clock ticks since boot);
    ``"0"`` where there is no ``/proc`` but the process exists; None if it does not exist."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[19]
    except FileNotFoundError:
        return None
    except OSError:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return None
        except PermissionError:
            pass
        return "0"


def process_folder(kind: str = "fmu") -> Path:
    """This process's folder of ``kind`` under :func:`bench_temp_root`, created on first use.

    The first call of a process (for each kind) removes the stale folders of dead processes
    and registers this one's removal at exit.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    return _process_folder(kind, os.getpid())


@lru_cache(maxsize=None)
def _process_folder(kind: str, pid: int) -> Path:
    """Cached per (kind, pid): a forked child gets a folder of its own."""
    remove_stale()
    folder = bench_temp_root() / f"{kind}-{pid}-{process_start(pid) or '0'}"
    folder.mkdir(mode=0o700, exist_ok=True)
    atexit.register(_remove_own, folder, pid)
    return folder


def _remove_own(folder: Path, pid: int) -> None:
    """At exit: remove ``folder`` if this is still the process that made it (not a fork)."""
    if os.getpid() == pid:
        shutil.rmtree(folder, ignore_errors=True)


def fresh_folder(kind: str = "fmu", prefix: str = "") -> str:
    """A new empty folder inside :func:`process_folder` (for one unpacked FMU or one build)."""
    return tempfile.mkdtemp(prefix=prefix, dir=process_folder(kind))


def remove_stale(root: Path | None = None) -> list[Path]:
    """Remove the per-process folders under ``root`` (default :func:`bench_temp_root`) whose
    process is gone (or whose pid now belongs to a process started later); the folders removed."""
    root = Path(root) if root is not None else bench_temp_root()
    removed = []
    for folder in root.iterdir():
        owner = _owner(folder.name)
        if owner is None or not folder.is_dir() or folder.is_symlink():
            continue
        pid, start = owner
        alive = process_start(pid)
        if alive is None or (start != "0" and alive != "0" and alive != start):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def _owner(name: str) -> tuple[int, str] | None:
    """``(pid, start)`` from ``<kind>-<pid>-<start>``, or None for any other name."""
    parts = name.split("-")
    if len(parts) != 3 or parts[0] not in KINDS or not parts[1].isdigit() or not parts[2].isdigit():
        return None
    return int(parts[1]), parts[2]

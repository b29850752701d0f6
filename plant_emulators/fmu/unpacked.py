"""The bench's own FMUs, unpacked once per process and kept while the process runs.

Unpacking an FMU (its zip's library and model description into a fresh folder) and deleting
the folder when the plant is closed cost ~1.7 ms of a fresh plant's ~4 (an unzip ~1.0 ms, the
delete ~0.65 ms; docs/performance.md, round 6): work the same for every plant made from the
same file. :class:`UnpackedFmus` unpacks a file once and hands its folder to every plant made
from it; a plant's ``close`` hands it back (its instance is freed and its library unloaded as
before, so a fresh plant is still a fresh instance of a freshly loaded library).

A folder serves one version of one file: it is found by the file's identity
(:func:`.stamped.identity`: device, inode, size, modification and status-change time), so a
rebuilt FMU (written to a new file and renamed into place) is unpacked anew. The folders are
this process's (under :func:`.extract_root.process_folder`, removed when the process exits); a
forked child unpacks its own. At most :data:`KEPT` folders no plant uses are kept; the oldest
are deleted beyond that. Only the bench's own FMUs are kept (users' FMUs, whose libraries may
keep state between instances, are unpacked per plant as before).
"""

from __future__ import annotations

import os
import shutil
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path

from .stamped import identity

__all__ = ["KEPT", "UnpackedFmus"]

#: How many unpacked folders no plant uses a process keeps.
KEPT = 8

_Key = tuple[int, int, int, int, int, str]


class UnpackedFmus:
    """Folders of unpacked FMUs, one per file version, shared by the plants made from it.

    Parameters
    ----------
    unpack : callable
        ``unpack(path) -> folder`` (a str or a Path): the FMU's files in a fresh folder (raises what it raises).
    """

    def __init__(self, unpack: Callable[[Path], str]) -> None:
        self._unpack = unpack
        self._pid = os.getpid()
        self._folders: OrderedDict[_Key, str] = OrderedDict()  # least recently used first
        self._users: dict[str, int] = {}

    def acquire(self, path: Path) -> str:
        """The folder of ``path``'s files (unpacked now if this process has none for this version)."""
        self._forget_parent()
        key = _identity(path)
        folder = self._folders.get(key)
        if folder is None or not os.path.isdir(folder):
            folder = self._folders[key] = str(self._unpack(path))
        self._folders.move_to_end(key)
        self._users[folder] = self._users.get(folder, 0) + 1
        return folder

    def release(self, folder: str) -> bool:
        """A plant is done with ``folder``; False if it is not one of these (the caller deletes it)."""
        if folder not in self._users or os.getpid() != self._pid:
            return False
        self._users[folder] -= 1
        self._trim()
        return True

    def _trim(self) -> None:
        """Delete the least recently used folders no plant uses, beyond :data:`KEPT` of them."""
        unused = [key for key, folder in self._folders.items() if self._users.get(folder, 0) == 0]
        for key in unused[:max(0, len(unused) - KEPT)]:
            folder = self._folders.pop(key)
            del self._users[folder]
            shutil.rmtree(folder, ignore_errors=True)

    def _forget_parent(self) -> None:
        """In a forked child: the parent's folders are the parent's (removed when it exits)."""
        if os.getpid() != self._pid:
            self._pid, self._folders, self._users = os.getpid(), OrderedDict(), {}


def _identity(path: Path) -> _Key:
    return (*identity(os.stat(path)), str(Path(path).absolute()))

"""One run per output folder: an exclusive ``flock`` held for the whole run.

Two commands writing into one folder at once would remove each other's temporaries and
rename their files over each other's. So every command that writes a folder (``run``,
``hil``, ``sweep``, ``reproduce``) holds :class:`OutputLock` on it from before it removes an
earlier run's outputs until its last file is renamed into place; a second command into a
folder in use is refused with one line (:class:`FolderInUseError`) naming the folder and the
holder's pid. A node (``afc-hil rig`` / ``controller``) locks its session file instead, so
the two nodes of one run may share a folder.

The lock is :func:`fcntl.flock` on the folder itself (opened read-only), or on a lock file
``.<session name>.lock`` beside a node's session: the kernel releases it when the holder
dies, however it dies, so a killed run never leaves a folder locked, and locking the folder
itself leaves no file behind in it. The holder's pid is read from ``/proc/locks`` (Linux;
elsewhere it is not named). The descriptor is opened close-on-exec: programs the run
starts do not inherit it.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

__all__ = ["FolderInUseError", "OutputLock", "lock_holder"]

_LOCKS_TABLE = Path("/proc/locks")


class FolderInUseError(RuntimeError):
    """Another process holds the output folder (or session file); the message names it."""


def lock_holder(fd: int) -> int | None:
    """The pid that holds a ``flock`` on the file open as ``fd`` (from ``/proc/locks``), or None.

    A line of the table reads ``1: FLOCK ADVISORY WRITE <pid> <major>:<minor>:<inode> 0 EOF``
    (major and minor in hex).
    """
    st = os.fstat(fd)
    device = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    try:
        lines = _LOCKS_TABLE.read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        fields = line.split()
        if len(fields) >= 6 and fields[1] == "FLOCK" and fields[5] == device and fields[4].isdigit():
            return int(fields[4])
    return None


class OutputLock:
    """An exclusive lock on an output folder (or on one file's name in it), held until released.

    Parameters
    ----------
    folder : Path
        The output folder.
    option : str
        How the user named it (``--out``, ``[logging] out_dir``, ``--session``), for messages.
    file_name : str, optional
        Lock only this name in ``folder`` (through ``.<file_name>.lock``), not the whole folder.

    Use as a context manager: entering takes the lock if the folder exists (so a folder in use
    is refused before any work); :meth:`acquire` takes it later, creating the folder, which a
    run does only when it starts. Leaving releases it.
    """

    def __init__(self, folder: str | Path, option: str = "--out", file_name: str | None = None) -> None:
        self.folder, self.option, self.file_name = Path(folder), option, file_name
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        """Whether this object holds the lock."""
        return self._fd is not None

    @property
    def _target(self) -> Path:
        return self.folder if self.file_name is None else self.folder / f".{self.file_name}.lock"

    def acquire(self, create: bool = True) -> "OutputLock":
        """Take the lock (creating the folder if ``create``; without it, a missing folder is
        left for later); a no-op when already held.

        Raises
        ------
        FolderInUseError
            If another process holds it.
        OSError
            If the folder cannot be created or opened.
        """
        if self._fd is not None or (not create and not self.folder.is_dir()):
            return self
        self.folder.mkdir(parents=True, exist_ok=True)
        while self._fd is None:
            fd = self._open()
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = lock_holder(fd)
                os.close(fd)
                raise FolderInUseError(self._busy_message(holder)) from None
            if self.file_name is not None and not _same_file(fd, self._target):
                os.close(fd)  # its holder removed it as we opened it: lock the new one
                continue
            self._fd = fd
        return self

    def release(self) -> None:
        """Give the lock up (a node's lock file is removed first, while still held)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if self.file_name is not None:
                self._target.unlink(missing_ok=True)
        finally:
            os.close(fd)

    def __enter__(self) -> "OutputLock":
        return self.acquire(create=False)

    def __exit__(self, *exc) -> None:
        self.release()

    def _open(self) -> int:
        if self.file_name is None:
            return os.open(self._target, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        return os.open(self._target, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)

    def _busy_message(self, holder: int | None) -> str:
        what = self.folder if self.file_name is None else self.folder / self.file_name
        by = f" (pid {holder})" if holder is not None else ""
        return (f"{self.option} {what}: in use by another afc-hil run{by}; "
                f"wait for it to end or choose another folder")


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the file open as ``fd``."""
    try:
        st = path.stat()
    except FileNotFoundError:
        return False
    mine = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (mine.st_dev, mine.st_ino)

"""Files that appear whole or not at all: write under a temporary name, then rename.

Every file the bench leaves for a user (a session, ``metrics.json``, a figure, a report) is
written as ``.<stem>.partial-<token><suffix>`` in its own folder and renamed into place with
:func:`os.replace` (atomic on POSIX within one file system), so an interrupted run leaves
either the previous file or the new one, never a half-written one. The suffix is kept, so a
writer that picks its format from the name (matplotlib) writes the right format.

:func:`remove_partials` deletes the temporaries an abrupt end (SIGKILL) left behind.
"""

from __future__ import annotations

import os
import secrets
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["PARTIAL_MARK", "atomic_path", "atomic_write_text", "is_partial", "partial_path", "remove_partials",
           "staging_folder"]

#: What marks a temporary name (files and staging folders).
PARTIAL_MARK = ".partial-"


def partial_path(path: str | Path) -> Path:
    """A fresh temporary name beside ``path``: ``.<stem>.partial-<pid>-<hex><suffix>``."""
    path = Path(path)
    return path.with_name(f".{path.stem}{PARTIAL_MARK}{os.getpid()}-{secrets.token_hex(4)}{path.suffix}")


def is_partial(path: str | Path) -> bool:
    """Whether ``path`` is a temporary name made by this module."""
    name = Path(path).name
    return name.startswith(".") and PARTIAL_MARK in name


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``.

    On any exception (KeyboardInterrupt and SystemExit included) the temporary file is
    removed and the exception goes on; ``path`` keeps what it held before.
    """
    path = Path(path)
    temporary = partial_path(path)
    try:
        yield temporary
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file; returns ``path``."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return Path(path)


@contextmanager
def staging_folder(folder: str | Path) -> Iterator[Path]:
    """Yield a fresh hidden folder inside ``folder``; on success move each file it holds into
    ``folder`` (one rename each), then remove it. On an exception it is removed with its files.

    For writers that choose their own file names in a folder they are given.
    """
    folder = Path(folder)
    stage = partial_path(folder / "staging")
    stage.mkdir()
    try:
        yield stage
        for item in sorted(stage.iterdir()):
            os.replace(item, folder / item.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def remove_partials(folder: str | Path) -> list[Path]:
    """Delete the temporaries (files and staging folders) left in ``folder``; the paths removed."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    removed = []
    for item in folder.iterdir():
        if is_partial(item):
            if item.is_dir() and not item.is_symlink():
                shutil.rmtree(item, ignore_errors=True)
            else:
                item.unlink(missing_ok=True)
            removed.append(item)
    return removed

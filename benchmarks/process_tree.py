"""A command's processes read from /proc (Linux), and polling for a condition: for the benchmarks
and tests that interrupt or kill a command and then check what it left running.

``benchmarks/`` is no package: a benchmark run as a script imports this as ``process_tree``;
the tests import it through ``tests/process_groups.py`` (``benchmarks.process_tree``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

__all__ = ["children", "group", "wait_until"]


def _stat_fields(pid: str) -> list[str]:
    """Fields 3 onwards of ``/proc/<pid>/stat`` (state, ppid, pgrp, ...), past the command name."""
    with open(f"/proc/{pid}/stat") as f:
        return f.read().rsplit(")", 1)[1].split()


def group(pgid: int) -> list[int]:
    """Live processes (zombies aside) of process group ``pgid``, from /proc."""
    found = []
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            fields = _stat_fields(entry)
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(int(entry))
    return found


def children(pid: int) -> dict[int, str]:
    """Direct children of ``pid``: their command lines (arguments joined by spaces)."""
    found = {}
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            fields = _stat_fields(entry)
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found[int(entry)] = cmdline
    return found


def wait_until(condition: Callable[[], bool], timeout_s: float) -> bool:
    """Poll ``condition()`` every 20 ms until it holds (True) or ``timeout_s`` passes (False)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def ctrl_c_as_in_a_terminal() -> None:
    """``preexec_fn`` for a command that is to be interrupted: SIGINT back to its default, as a
    command started from a terminal has it. A non-interactive shell starts background jobs
    (``cmd &``, e.g. a CI script) with SIGINT ignored, and an ignored signal is inherited, so
    without this a Ctrl-C sent by a test would never reach the command."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)

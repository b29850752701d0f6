"""Every thread's stack on SIGUSR2 (a leaf: standard library only).

``kill -USR2 PID`` makes a process that called :func:`dump_stacks_on_sigusr2` write the stack
of each of its threads to stderr (:mod:`faulthandler`) and go on: where a command or a pool
worker that seems hung is. The CLI registers it for every command, a pool worker when it
starts (the pool asks a worker that does not stop on SIGTERM for its stacks before it kills it).
"""

from __future__ import annotations

import faulthandler
import signal
import sys

__all__ = ["dump_stacks_on_sigusr2"]


def dump_stacks_on_sigusr2() -> None:
    """Register SIGUSR2 with faulthandler, if stderr is a file (not when a caller such as
    pytest has replaced it with an object that has no file descriptor: then nothing)."""
    try:
        faulthandler.register(signal.SIGUSR2, file=sys.stderr, all_threads=True, chain=False)
    except (AttributeError, ValueError, OSError):  # io.UnsupportedOperation is both an OSError and a ValueError
        pass

"""The bench's process pool: run a function over items in worker processes, results as they come.

The workers come from a fork server (:func:`afc_hil.sessions.processes.pool_context`: the
parent, which runs rich's refresh thread, is never forked) and ignore Ctrl-C: the parent
decides. On Ctrl-C (or any exception in the parent, ``on_result``'s included)
:func:`run_in_pool` terminates the workers (SIGTERM; a worker exits at once through
``SystemExit``, so its ``finally`` blocks remove a half-written file) and re-raises; no
worker outlives it. A second Ctrl-C while the workers are being terminated is ignored.

This is the one pool of the bench: the sweeps' local executor and the reproduction's runs.
"""

from __future__ import annotations

import functools
import os
import signal
import threading
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from typing import Any

from afc_hil.sessions.processes import pool_context


def run_in_pool(fn: Callable[[Any], Any], items: Sequence[Any], on_result: Callable[[int, Any], None],
                workers: int | None = None) -> None:
    """Call ``fn(item)`` for every item over ``workers`` processes (default: the CPU count).

    ``fn`` must be a module-level function (it is pickled by name). ``on_result(i, result)``
    is called in this process, in the order the items finish.
    """
    if not items:
        return
    workers = min(workers or os.cpu_count() or 1, len(items))
    pool = pool_context().Pool(workers, initializer=_worker_signals)
    try:
        for i, result in pool.imap_unordered(functools.partial(_call_indexed, fn), enumerate(items)):
            on_result(i, result)
        pool.close()
    except BaseException:
        with second_ctrl_c_ignored():  # a second press must not cut the terminate short
            pool.terminate()
            pool.join()
        raise
    pool.join()


@contextmanager
def second_ctrl_c_ignored():
    """Ignore SIGINT inside the block (main thread only; elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _call_indexed(fn: Callable[[Any], Any], indexed: tuple[int, Any]) -> tuple[int, Any]:
    return indexed[0], fn(indexed[1])


def _worker_signals() -> None:
    """A worker ignores Ctrl-C (the parent decides) and exits on SIGTERM through SystemExit,
    so its ``finally`` blocks remove a half-written file."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)


def _exit_on_sigterm(signum: int, frame) -> None:
    raise SystemExit(128 + signum)


__all__ = ["run_in_pool", "second_ctrl_c_ignored"]

"""The bench's process pool: run a function over items in worker processes, results as they come.

The workers come from a fork server (:func:`afc_hil.sessions.processes.pool_context`: the
parent, which runs rich's refresh thread, is never forked) and ignore Ctrl-C: the parent
decides. On Ctrl-C (or any exception in the parent, ``on_result``'s included)
:func:`run_in_pool` terminates the workers (SIGTERM; a worker exits at once through
``SystemExit``, so its ``finally`` blocks remove a half-written file: a
:class:`~afc_hil.experiment.user_models.StopSignalExit`, which the run's guards against a
user's ``sys.exit`` let through) and re-raises; no
worker outlives it: one still alive :data:`STOP_GRACE_S` after its SIGTERM writes its stacks
to stderr and is killed. A second Ctrl-C while the workers are being terminated is ignored.

This is the one pool of the bench: the sweeps' local executor and the reproduction's runs.

**Start-up.** Python 3.11's fork server preloads nothing useful by default (its ``__main__``
preload looks for a key the parent never sends), so every worker imported the run path
itself: about a second of CPU per worker, per pool. :func:`start_server` starts the fork
server with ``fn``'s module preloaded (for a sweep :mod:`afc_hil.sweeps.worker`: the
experiment loader, every controller, numpy, scipy, fmpy) and ``OPENBLAS_NUM_THREADS=1`` in its
environment (so importing numpy there starts no BLAS thread and the server stays
single-threaded); a worker is then a fork of a process that has everything imported. The
server lives as long as this process, so a second pool starts in milliseconds. A function
from another module still works: its module is imported in the worker when the function is
unpickled, as before (only slower). Only the bench's own modules are preloaded
(:data:`PRELOADED_PACKAGES`): a function of ``__main__``, a user's or a test's module is
imported afresh in each worker, so an edited module is seen by the next pool.
"""

from __future__ import annotations

import functools
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from multiprocessing.context import BaseContext
from typing import Any

from afc_hil.experiment.user_models import StopSignalExit
from afc_hil.sessions.processes import pool_context
from afc_hil.stacks import dump_stacks_on_sigusr2


def run_in_pool(fn: Callable[[Any], Any], items: Sequence[Any], on_result: Callable[[int, Any], None],
                workers: int | None = None) -> None:
    """Call ``fn(item)`` for every item over ``workers`` processes (default: the CPU count).

    ``fn`` must be a module-level function (it is pickled by name). ``on_result(i, result)``
    is called in this process, in the order the items finish.
    """
    if not items:
        return
    workers = min(workers or os.cpu_count() or 1, len(items))
    pool = start_server(fn).Pool(workers, initializer=_worker_signals)
    try:
        for i, result in pool.imap_unordered(functools.partial(_call_indexed, fn), enumerate(items)):
            on_result(i, result)
        pool.close()
    except BaseException:
        with second_ctrl_c_ignored():  # a second press must not cut the terminate short
            _terminate(pool)
        raise
    pool.join()


#: How long terminated workers get to run their ``finally`` blocks and exit before they are killed.
STOP_GRACE_S = 2.0


def _terminate(pool) -> None:
    """``pool.terminate()`` and ``join()`` (SIGTERM: each worker's ``finally`` blocks run). A
    worker still alive :data:`STOP_GRACE_S` later has its stacks written to stderr (SIGUSR2,
    which :func:`_worker_signals` gives to faulthandler) and is killed (SIGKILL), with a line
    saying so: a worker that does not exit cannot hold up the stop. (A sweep's Ctrl-C once
    waited for ever in this join, under load in CI.)"""
    stopper = threading.Thread(target=_terminate_and_join, args=(pool,), name="afc-hil-pool-stop", daemon=True)
    stopper.start()
    stopper.join(STOP_GRACE_S)
    if not stopper.is_alive():
        return
    # multiprocessing.Pool keeps its worker processes in ``_pool`` (no public accessor)
    stuck = [worker for worker in list(getattr(pool, "_pool", ())) if worker.is_alive()]
    for worker in stuck:
        _signal(worker.pid, signal.SIGUSR2)
    time.sleep(0.2)  # the stacks are written
    for worker in stuck:
        _signal(worker.pid, signal.SIGKILL)
    if stuck:
        print(f"afc-hil: pool worker(s) {', '.join(str(w.pid) for w in stuck)} had not exited {STOP_GRACE_S:g} s "
              "after SIGTERM and were killed (their stacks are above)", file=sys.stderr, flush=True)
    stopper.join()


def _terminate_and_join(pool) -> None:
    pool.terminate()
    pool.join()


def _signal(pid: int, signum: int) -> None:
    try:
        os.kill(pid, signum)
    except ProcessLookupError:  # it exited meanwhile
        pass


#: Only the bench's own modules are preloaded: they do not change while a process runs, where a
#: user's or a test's module may be edited between two pools (a preloaded copy would be stale).
PRELOADED_PACKAGES = ("afc_hil.", "plant_emulators.")


def start_server(fn: Callable[[Any], Any], also: Sequence[str] = ()) -> BaseContext:
    """Start the workers' fork server now if it is not running, preloading ``fn``'s module
    and the modules named in ``also`` (see the module docstring); returns the context pools
    are made from. A server already running keeps what it preloaded.

    It returns at once: the server imports while the caller goes on, and the first worker
    waits for it. Calling it early (before loading a sweep) hides most of the start-up.
    """
    context = pool_context()
    if context.get_start_method() != "forkserver":
        return context
    module = getattr(fn, "__module__", None) or ""
    preload = [module] if module.startswith(PRELOADED_PACKAGES) else []
    if preload or also:
        context.set_forkserver_preload([*preload, *also])
    from multiprocessing import forkserver

    with _environment(OPENBLAS_NUM_THREADS="1"):
        forkserver.ensure_running()
    return context


@contextmanager
def _environment(**values: str) -> Iterator[None]:
    """``os.environ`` with ``values`` set where they are not already (the fork server's
    environment is this process's at its start), restored after."""
    added = [name for name in values if name not in os.environ]
    for name in added:
        os.environ[name] = values[name]
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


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
    """A worker ignores Ctrl-C (the parent decides) and exits on SIGTERM through SystemExit
    (:class:`StopSignalExit`, which the run's guards against a user's ``sys.exit`` let through),
    so its ``finally`` blocks remove a half-written file; on SIGUSR2 it writes its stacks."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    dump_stacks_on_sigusr2()  # what :func:`_terminate` asks a stuck worker for


def _exit_on_sigterm(signum: int, frame) -> None:
    raise StopSignalExit(128 + signum)


__all__ = ["PRELOADED_PACKAGES", "STOP_GRACE_S", "run_in_pool", "second_ctrl_c_ignored", "start_server"]

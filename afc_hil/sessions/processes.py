"""How the bench starts child processes: never by forking a process that has threads.

The run's process has threads (numpy's BLAS pool, rich's progress refresh), and a ``fork``
copies only the calling thread, with every lock another thread held locked forever. So:

* the session writers come from a **writer server** (:class:`WriterServer`): a small
  single-threaded process started with fork+exec (``python -m
  afc_hil.sessions.writer_server``, no numpy, so no thread) the first time a session is
  written, which hands each session (the two pipe ends it is handed over a Unix socket) to
  a writer that is idle, or forks one for it (:mod:`.writer_server`). A writer then starts
  in about a millisecond, and a reused one runs warm. The server and its writers exit when
  the run's process closes the socket or dies;
* the reproduction's workers come from ``multiprocessing``'s *forkserver*
  (:func:`pool_context`), likewise a single-threaded server started with fork+exec.
"""

from __future__ import annotations

import multiprocessing
import os
import socket
import struct
import subprocess
import sys
import threading
from multiprocessing.context import BaseContext

__all__ = ["WriterServer", "pool_context", "start_server", "writer_server"]

_PID = struct.Struct("<q")


def pool_context() -> BaseContext:
    """The ``multiprocessing`` context worker pools are started from (forkserver)."""
    return multiprocessing.get_context("forkserver")


class WriterServer:
    """The run's handle on its writer server (see the module docstring).

    Parameters
    ----------
    python : str
        The interpreter that runs the server (this one by default).
    """

    def __init__(self, python: str = sys.executable) -> None:
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self.process = subprocess.Popen(
                [python, "-m", "afc_hil.sessions.writer_server", str(theirs.fileno())],
                pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL, close_fds=True)
        finally:
            theirs.close()
        self._socket = ours
        self._lock = threading.Lock()  # one request at a time on the socket

    def fork_writer(self, data_r: int, status_w: int) -> int:
        """Have the server give a writer (an idle one, or one forked for it) ``data_r`` to read
        and ``status_w`` to answer on (both handed over, the caller closes its copies); the
        writer's pid."""
        with self._lock:
            socket.send_fds(self._socket, [b"w"], [data_r, status_w])
            answer = _receive(self._socket, _PID.size)
        if len(answer) < _PID.size:
            raise OSError(f"the session writer server (pid {self.process.pid}) is gone "
                          f"(exit status {self.process.poll()})")
        return _PID.unpack(answer)[0]

    def close(self) -> None:
        """Ask the server to exit (its busy writers finish their sessions on their own, its idle
        ones exit)."""
        self._socket.close()
        self.process.wait()


def _receive(sock: socket.socket, size: int) -> bytes:
    data = b""
    while len(data) < size:
        part = sock.recv(size - len(data))
        if not part:
            break
        data += part
    return data


class _Servers:
    """This process's writer server, started on first use (and again in a forked child)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._server: WriterServer | None = None
        self._pid = 0

    def get(self) -> WriterServer:
        with self._lock:
            if self._server is None or self._pid != os.getpid() or self._server.process.poll() is not None:
                self._server, self._pid = WriterServer(), os.getpid()
            return self._server


_SERVERS = _Servers()


def writer_server() -> WriterServer:
    """This process's writer server (started if it is not running)."""
    return _SERVERS.get()


def start_server() -> None:
    """Start the writer server now, so it loads while the caller sets the run up."""
    writer_server()

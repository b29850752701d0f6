"""The writer server: a single-threaded process that hands each session to a writer process.

Started with fork+exec by the run's process (:mod:`.processes`: ``python -m
afc_hil.sessions.writer_server``, no numpy, so no thread, so its forks are safe), it takes
requests on a Unix socket: a byte and two file descriptors (the session's data pipe's reading
end and its status pipe's writing end). Each request goes to a writer that is idle, or to a
new one forked for it, and is answered with the writer's pid.

A writer (:func:`_writer`) serves one session (:func:`.writer_process.serve`); if the
session ended on its finish(), it tells the server it is idle (a byte on its own socket pair
with the server) and waits there for the next session's two descriptors. A writer reused so
runs warm: a freshly forked one first faults in its pages (its heap, the zstd contexts, the
code the interpreter specializes), which made a 1000-tick session take ~40 % longer in a
new writer than in one that had written a session before (docs/performance.md, round 5). A
writer whose session was abandoned (its run's process died) or failed exits instead, as
every writer did before reuse; so does every writer when the server goes (its socket pair
closes), and the server goes when the run's process closes its socket or dies. At most
:data:`IDLE_WRITERS` writers wait; more are told to exit.
"""

from __future__ import annotations

import ctypes
import os
import select
import signal
import socket
import struct
import sys
from multiprocessing.connection import Connection

from afc_hil.sessions import native_records
from afc_hil.sessions.writer_process import FAILED, FINISHED, serve

__all__ = ["IDLE_WRITERS", "PROCESS_NAME", "serve_forks"]

#: The name a writer process shows in ``ps`` / ``/proc/<pid>/comm``.
PROCESS_NAME = b"afc-hil-writer"
#: How many idle writers the server keeps (the machine's two cores: a run and a sweep worker
#: writing at once is the most the bench does).
IDLE_WRITERS = 2
_PR_SET_NAME = 15
_PID = struct.Struct("<q")  # the server's answer to a request: the writer's pid
_IDLE = b"i"  # a writer to the server: my session is done, I can take the next
_SESSION = b"s"  # the server to a writer: here is your next session's pair of descriptors


class _Writers:
    """The server's writers: its end of each one's socket pair, the writer's pid, and whether
    it is idle."""

    def __init__(self) -> None:
        self._pids: dict[socket.socket, int] = {}
        self._idle: list[socket.socket] = []

    def links(self) -> list[socket.socket]:
        """The server's end of every writer's socket pair (a new writer closes them all)."""
        return list(self._pids)

    def hand_over(self, fds: list[int]) -> int:
        """Give ``fds`` to an idle writer: its pid, or 0 if none is idle (or alive)."""
        self._note_idle()
        while self._idle:
            link = self._idle.pop()
            try:
                socket.send_fds(link, [_SESSION], fds)
            except OSError:  # it died while idle
                self._drop(link)
                continue
            self._trim()
            return self._pids[link]
        return 0

    def add(self, link: socket.socket, pid: int) -> None:
        """A writer just forked, busy with its first session."""
        self._pids[link] = pid

    def _note_idle(self) -> None:
        """Read the busy writers' news: an idle byte, or the end of a writer that exited."""
        busy = [link for link in self._pids if link not in self._idle]
        if not busy:
            return
        ready, _, _ = select.select(busy, [], [], 0)
        for link in ready:
            try:
                news = link.recv(1)
            except OSError:
                news = b""
            if news == _IDLE:
                self._idle.append(link)
            else:
                self._drop(link)

    def _trim(self) -> None:
        while len(self._idle) > IDLE_WRITERS:
            self._drop(self._idle.pop(0))  # the writer sees its socket pair close and exits

    def _drop(self, link: socket.socket) -> None:
        self._pids.pop(link, None)
        if link in self._idle:
            self._idle.remove(link)
        link.close()


def serve_forks(socket_fd: int) -> None:
    """The writer server: for each request on the socket (a byte and two file descriptors),
    hand the pair to an idle writer or fork a new one (:func:`_writer`) and answer its pid;
    exit when the socket closes.

    Single-threaded, so its forks are safe. Ctrl-C is ignored (the run decides); its writers
    are reaped by the kernel (SIGCHLD ignored).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)
    native_records.library()  # built if need be and loaded here once: every writer forked has it
    server = socket.socket(fileno=socket_fd)
    writers = _Writers()
    while True:
        try:
            request, fds, _, _ = socket.recv_fds(server, 16, 2)
        except OSError:
            break
        if not request:  # the run's process closed the socket, or died
            break
        pid = writers.hand_over(fds) or _fork(server, writers, fds)
        for fd in fds:
            os.close(fd)
        server.sendall(_PID.pack(pid))


def _fork(server: socket.socket, writers: _Writers, fds: list[int]) -> int:
    """A new writer for the session on ``fds``; its pid."""
    ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            for link in (server, ours, *writers.links()):  # only the server holds these
                link.close()
            code = _writer(theirs, fds)
        finally:
            os._exit(code)
    theirs.close()
    writers.add(ours, pid)
    return pid


def _writer(link: socket.socket, fds: list[int]) -> int:
    """A writer's life: sessions one after the other, each handed over on ``link``, until one
    does not end on its finish() or the server goes; the exit code."""
    _name_process()
    while True:
        ended = serve(Connection(fds[0], writable=False), Connection(fds[1], readable=False),
                      idle=lambda: _tell_idle(link))
        if ended != FINISHED:
            return 1 if ended == FAILED else 0
        try:
            message, fds, _, _ = socket.recv_fds(link, 1, 2)
        except OSError:
            return 0
        if message != _SESSION or len(fds) != 2:  # the server is gone (or told this writer to go)
            for fd in fds:
                os.close(fd)
            return 0


def _tell_idle(link: socket.socket) -> None:
    try:
        link.sendall(_IDLE)
    except OSError:  # the server is gone: the next receive ends this writer
        pass


def _name_process() -> None:
    """Show the writer as ``afc-hil-writer`` in ``ps`` (Linux; elsewhere nothing)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_NAME, ctypes.c_char_p(PROCESS_NAME), 0, 0, 0)
    except (OSError, AttributeError):
        pass


if __name__ == "__main__":
    serve_forks(int(sys.argv[1]))

"""The hil nodes' live hand-off: one UDP datagram per tick on 127.0.0.1, never waited for.

A node's writer thread (never the tick: it drains the tick's bounded queue, as for the session
file) hands each tick's messages to a :class:`RelaySender`, which sends them as one JSON
datagram ``{"node", "seq", "t", "messages", "frames"}`` with a non-blocking ``sendto``: a
datagram the kernel does not take at once (a full buffer, no listener) is dropped and counted.
The hil parent's :class:`RelayReceiver` reads them on a thread of its own and counts the
datagrams lost on the way by the gaps in each node's ``seq``.

``afc-hil hil --live`` tells its nodes where to send through the environment variable
``AFC_HIL_LIVE_RELAY`` (the port), which the node processes inherit; ``afc-hil rig`` and
``afc-hil controller`` also take it as ``--live-relay PORT``.
"""

from __future__ import annotations

import json
import os
import socket
import threading
from collections.abc import Callable, Mapping

#: The environment variable that holds the hil parent's relay port.
LIVE_RELAY_ENV = "AFC_HIL_LIVE_RELAY"
HOST = "127.0.0.1"
#: The receiver's socket buffer: some seconds of ticks of both nodes.
RECEIVE_BUFFER_BYTES = 4 * 1024 * 1024
#: Largest datagram read (a tick's messages and frames are a few kB).
MAX_DATAGRAM = 65507


def relay_port_from_environment(environ: Mapping[str, str] = os.environ) -> int | None:
    """The port in ``AFC_HIL_LIVE_RELAY``, or None; ValueError names a malformed one."""
    text = environ.get(LIVE_RELAY_ENV, "").strip()
    if not text:
        return None
    if not text.isdigit() or not 0 < int(text) <= 65535:
        raise ValueError(f"{LIVE_RELAY_ENV} must be a port 1 … 65535, got {text!r}")
    return int(text)


def _plain(value: object) -> object:
    """A numpy scalar as the Python number it holds (anything else: TypeError, a bug)."""
    item = getattr(value, "item", None)
    if item is None:
        raise TypeError(f"{type(value).__name__} is not a session value")
    return item()


class RelaySender:
    """Sends each tick of one node (``node``: ``rig`` or ``controller``) to the relay port.

    Call it as ``sender(t, messages, frames)`` (the node session's hook); ``sent`` and
    ``dropped`` count the datagrams.
    """

    def __init__(self, node: str, port: int) -> None:
        self.node, self.address = node, (HOST, port)
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind((HOST, 0))  # else the first sendto binds it to 0.0.0.0: reachable from any interface
        self._socket.setblocking(False)
        self.sent = self.dropped = self._seq = 0

    def __call__(self, t: float, messages: Mapping[str, Mapping], frames: Mapping[str, list]) -> None:
        payload = json.dumps({"node": self.node, "seq": self._seq, "t": t, "messages": messages, "frames": frames},
                             separators=(",", ":"), default=_plain).encode()
        self._seq += 1
        try:
            self._socket.sendto(payload, self.address)
        except OSError:  # EAGAIN / ENOBUFS (buffer full), ECONNREFUSED (no listener), EMSGSIZE
            self.dropped += 1
        else:
            self.sent += 1

    def summary(self) -> dict:
        """For the node's summary: datagrams sent to the live view and dropped."""
        return {"live_sent": self.sent, "live_dropped": self.dropped}

    def close(self) -> None:
        self._socket.close()


class RelayReceiver:
    """Reads the nodes' datagrams on a thread and hands each decoded one to ``handle(tick)``.

    ``received``, ``lost`` (gaps in a node's ``seq``) and ``rejected`` (not our JSON) count them.
    """

    def __init__(self, handle: Callable[[dict], None]) -> None:
        self.handle = handle
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        self._socket.bind((HOST, 0))
        self._socket.settimeout(0.05)
        self.port = self._socket.getsockname()[1]
        self.received: dict[str, int] = {}
        self.lost: dict[str, int] = {}
        self.rejected = 0
        self._next: dict[str, int] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="live-relay", daemon=True)
        self.error: BaseException | None = None

    def start(self) -> "RelayReceiver":
        self._thread.start()
        return self

    def stop(self) -> None:
        """Read what has arrived, then stop the thread and close the socket."""
        self._stop.set()
        self._thread.join()
        self._socket.close()

    def _run(self) -> None:
        while True:
            try:
                datagram = self._socket.recv(MAX_DATAGRAM)
            except socket.timeout:
                if self._stop.is_set():
                    return
                continue
            except OSError:
                return
            tick = self._decode(datagram)
            if tick is not None:
                try:
                    self.handle(tick)
                except Exception as exc:  # the live view must not stop the run: keep the first error
                    self.error = self.error or exc

    def _decode(self, datagram: bytes) -> dict | None:
        try:
            tick = json.loads(datagram)
            node, seq = tick["node"], int(tick["seq"])
        except (ValueError, KeyError, TypeError):
            self.rejected += 1
            return None
        self.received[node] = self.received.get(node, 0) + 1
        self.lost[node] = self.lost.get(node, 0) + max(seq - self._next.get(node, 0), 0)
        self._next[node] = max(seq + 1, self._next.get(node, 0))
        return tick

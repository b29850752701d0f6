"""A pymodbus TCP server on a thread of its own (its own asyncio loop), bound to a loopback
address only, started and stopped from any other thread.

The rig's real-time thread never waits on it: the server answers requests from the device's
registers and its ``action`` (see :mod:`afc_hil.rig.modbus_link`) on this thread.
"""

from __future__ import annotations

import asyncio
import ipaddress
import socket
import threading
from collections.abc import Callable

from pymodbus.pdu import ModbusPDU
from pymodbus.server import ModbusTcpServer
from pymodbus.simulator import SimDevice

from afc_hil.rig.link import LinkError

#: How long the constructor waits for the server to listen (or fail to), and close() for it to stop.
START_TIMEOUT_S = 5.0
STOP_TIMEOUT_S = 5.0


def check_loopback(host: str) -> str:
    """``host`` if it is a literal loopback address (127.0.0.1, ::1), else a one-line ValueError."""
    try:
        loopback = ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise ValueError(f"modbus link: host must be a loopback address such as 127.0.0.1, got {host!r}")
    return host


def bind_failure_cause(host: str, port: int) -> str:
    """Why ``(host, port)`` cannot be listened on, found by trying it (pymodbus only says that
    listening failed); the socket options are the server's own (``SO_REUSEADDR``)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    try:
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind((host, port))
            probe.listen()
    except OSError as exc:
        return str(exc)
    return "pymodbus could not listen (the address was free when tried again)"


class ModbusServerThread:
    """Serve one pymodbus device over TCP on ``host:port`` from a daemon thread.

    Parameters
    ----------
    device : pymodbus.simulator.SimDevice
        The registers and the access hook.
    host : str
        A loopback address (checked).
    port : int
        The TCP port; 0 picks a free one (see :attr:`address`).
    trace_pdu : callable
        pymodbus' ``trace_pdu(sending, pdu) -> pdu``, called on this thread for every PDU.
    trace_connect : callable or None
        pymodbus' ``trace_connect(connected)``, called on this thread when a client connects
        (True) or goes (False).

    Attributes
    ----------
    address : tuple of (str, int)
        The listening socket's own address (``getsockname()``), the chosen port included.

    Raises
    ------
    LinkError
        When the server cannot listen, naming host:port and the cause.
    """

    def __init__(
        self,
        device: SimDevice,
        host: str,
        port: int,
        trace_pdu: Callable[[bool, ModbusPDU], ModbusPDU],
        trace_connect: Callable[[bool], None] | None = None,
    ) -> None:
        self.address: tuple[str, int] = (check_loopback(host), port)
        self._ready = threading.Event()
        self._failure: str | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._thread = threading.Thread(
            target=self._run, args=(device, trace_pdu, trace_connect), name=f"modbus-server-{host}:{port}", daemon=True
        )
        self._thread.start()
        if not self._ready.wait(START_TIMEOUT_S):
            raise LinkError(f"modbus {host}:{port}: server did not start within {START_TIMEOUT_S} s")
        if self._failure is not None:
            self._thread.join(STOP_TIMEOUT_S)
            raise LinkError(f"modbus {host}:{port}: cannot serve: {self._failure}")

    def _run(self, device: SimDevice, *traces: Callable | None) -> None:
        try:
            asyncio.run(self._serve(device, *traces))
        except Exception as exc:  # noqa: BLE001 - reported to the constructor, never lost
            self._failure = self._failure or f"{type(exc).__name__}: {exc}"
        finally:
            self._ready.set()

    async def _serve(self, device: SimDevice, trace_pdu: Callable, trace_connect: Callable | None) -> None:
        host, port = self.address
        self._loop, self._stop = asyncio.get_running_loop(), asyncio.Event()
        server = ModbusTcpServer(device, address=(host, port), trace_pdu=trace_pdu, trace_connect=trace_connect)
        try:
            await server.serve_forever(background=True)
        except RuntimeError:
            self._failure = bind_failure_cause(host, port)
            return
        self.address = tuple(server.transport.sockets[0].getsockname()[:2])
        self._ready.set()
        try:
            await self._stop.wait()
        finally:
            await server.shutdown()

    @property
    def running(self) -> bool:
        """True while the server thread is alive."""
        return self._thread.is_alive()

    def close(self) -> None:
        """Stop serving (closes every client connection) and join the thread; idempotent."""
        if self._loop is not None and self._thread.is_alive():
            try:
                self._loop.call_soon_threadsafe(self._stop.set)
            except RuntimeError:  # the loop closed meanwhile
                pass
        self._thread.join(STOP_TIMEOUT_S)

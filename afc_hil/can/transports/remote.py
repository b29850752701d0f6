"""The ``remote`` transport: a hub for more than two nodes, through python-can-remote.

:class:`RemoteHub` runs python-can-remote's ``RemoteServer`` on 127.0.0.1 (a free port
unless one is given); every node joins it with python-can's ``remote`` interface at
``hub.url``. The server opens one python-can virtual bus per client on one channel, so
a frame one node sends reaches every other node (not its sender). Frames travel as
WebSocket messages over TCP: fine for monitoring and several nodes, slower than slcan
(a few hundred microseconds per hop on this machine).
"""

from __future__ import annotations

import threading

import can
from can_remote.server import RemoteServer

from afc_hil.can.transports.base import TRANSPORTS, BusConfig, check_role

HUB_HOST = "127.0.0.1"


class RemoteHub:
    """A python-can-remote server on 127.0.0.1 in a background thread.

    Parameters
    ----------
    port : int
        TCP port; 0 picks a free one (read it back from :attr:`url`).
    channel : str
        Name of the server's internal virtual bus.
    """

    def __init__(self, port: int = 0, channel: str = "afc-hil-hub") -> None:
        self._server = RemoteServer(host=HUB_HOST, port=port, interface="virtual", channel=channel)
        self._thread = threading.Thread(target=self._server.serve_forever, name="can-hub", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        """The channel nodes pass to the ``remote`` transport: ``ws://127.0.0.1:PORT/``."""
        return f"ws://{HUB_HOST}:{self._server.server_port}/"

    def close(self) -> None:
        """Stop serving and close the listening socket."""
        self._server.shutdown()
        self._server.server_close()
        self._thread.join()

    def __enter__(self) -> RemoteHub:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@TRANSPORTS.register("remote")
def open_remote(role: str, config: BusConfig) -> can.BusABC:
    """python-can's ``remote`` interface joined to the hub at ``config.channel`` (its URL)."""
    check_role(role)
    if not config.channel:
        raise ValueError("remote transport needs channel = the hub's ws://127.0.0.1:PORT/ URL")
    return can.Bus(interface="remote", channel=config.channel)

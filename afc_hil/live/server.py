"""The live server: a session's channels over the Foxglove WebSocket protocol (foxglove-sdk).

Each session channel becomes a foxglove channel at its first message, with the schema the MCAP
file gives it (``json_schema(name, fields, first)``, encoding ``jsonschema``, schema named as the
channel) and message encoding ``json``. Message data are the bytes the session writer writes
(:class:`~afc_hil.sessions.encoding.ChannelCodec`), stamped ``log_time = round(t·1e9)`` ns of
experiment time, as in the file; the server also broadcasts that time (the ``time``
capability), so a viewer's clock is the experiment's and one layout serves live runs and
recorded sessions alike.

Publishing never waits for a client: foxglove-sdk queues each client's messages
(``message_backlog_size`` of them) and drops the oldest of a slow client's queue.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from dataclasses import dataclass

from afc_hil.sessions.encoding import ChannelCodec, json_schema

#: The port ``--live`` serves on when none is given (Foxglove's default).
DEFAULT_PORT = 8765
#: Only this host: the live view is for the machine's own user (and an SSH tunnel).
HOST = "127.0.0.1"


class LiveServerError(RuntimeError):
    """The live server cannot start (the port is taken, out of range)."""


@dataclass(frozen=True)
class LiveConfig:
    """Where and how the live server serves.

    Attributes
    ----------
    port : int
        TCP port on 127.0.0.1 (0: any free one; :attr:`LiveServer.port` tells which).
    backlog : int
        Messages queued per client before its oldest are dropped.
    linger_s : float
        At :meth:`LiveServer.stop`, how long the clients get to receive what is queued (s).
    """

    port: int = DEFAULT_PORT
    backlog: int = 4096
    linger_s: float = 0.3

    def __post_init__(self) -> None:
        if not (isinstance(self.port, int) and 0 <= self.port <= 65535):
            raise LiveServerError(f"--live: the port must be 0 … 65535, got {self.port!r}")


class LiveServer:
    """A foxglove-sdk WebSocket server of its own (its own ``Context``: no global state).

    Use :meth:`publish` (a message as a dict) or :meth:`publish_row` (values in field order);
    :meth:`stop` once. ``published`` counts the messages handed to the server.
    """

    def __init__(self, config: LiveConfig = LiveConfig(), name: str = "afc-hil") -> None:
        import foxglove
        from foxglove.websocket import Capability

        self.config = config
        self._foxglove = foxglove
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name=name, host=HOST, port=config.port, context=self._context,
                                                 capabilities=[Capability.Time], message_backlog_size=config.backlog)
        except RuntimeError as exc:
            raise LiveServerError(f"--live: cannot serve on {HOST}:{config.port}: {exc}") from None
        self._port = self._server.port
        self._channels: dict[str, tuple[object, ChannelCodec]] = {}
        self._last_time_ns = -1
        self.published = 0

    @property
    def port(self) -> int:
        """The port served on (the one chosen when the config asked for 0)."""
        return self._port

    @property
    def channels(self) -> tuple[str, ...]:
        """The channels advertised so far."""
        return tuple(self._channels)

    def publish(self, t: float, channel: str, message: Mapping[str, object],
                fields: tuple[str, ...] | None = None) -> None:
        """Publish one message of ``channel`` at experiment time ``t`` (s)."""
        base, codec = self._channels.get(channel) or self._open(channel, fields or tuple(message), message)
        stamp = round(t * 1e9)
        base.log(codec.encode(t, message), stamp)
        self._tick(stamp)

    def publish_row(self, t: float, channel: str, fields: tuple[str, ...], row: tuple) -> None:
        """Publish one message given as values in the order of ``fields`` (the master's rows)."""
        entry = self._channels.get(channel) or self._open(channel, fields, dict(zip(fields, row)))
        stamp = round(t * 1e9)
        entry[0].log(entry[1].encode_row(t, row), stamp)
        self._tick(stamp)

    def stop(self) -> None:
        """Let the clients take what is queued (``linger_s``), then stop serving."""
        if self._server is None:
            return
        if self._channels and self.config.linger_s > 0:
            time.sleep(self.config.linger_s)
        server, self._server = self._server, None
        for base, _ in self._channels.values():
            base.close()
        server.stop()

    def _open(self, channel: str, fields: tuple[str, ...], first: Mapping[str, object]) -> tuple[object, ChannelCodec]:
        schema = json.dumps(json_schema(channel, fields, first)).encode()
        fg = self._foxglove
        base = fg.Channel(channel, schema=fg.Schema(name=channel, encoding="jsonschema", data=schema),
                          message_encoding="json", context=self._context).base
        entry = self._channels[channel] = (base, ChannelCodec.of(tuple(fields)))
        return entry

    def _tick(self, stamp: int) -> None:
        self.published += 1
        if stamp > self._last_time_ns:
            self._last_time_ns = stamp
            self._server.broadcast_time(stamp)

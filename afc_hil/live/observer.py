"""The co-simulation's live observer: every tick of every channel to a :class:`LiveServer`."""

from __future__ import annotations

from collections.abc import Mapping

from afc_hil.live.server import LiveServer


class LiveObserver:
    """Observer (and row observer) that publishes each tick as the MCAP writer writes it.

    Put it after the session writer: the master calls observers in order. It owns nothing:
    the caller stops the server after the run.
    """

    def __init__(self, server: LiveServer) -> None:
        self.server = server
        self._fields: tuple[tuple[str, tuple[str, ...]], ...] = ()

    def start(self, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]]) -> None:
        self._fields = tuple((name, tuple(names)) for name, names in fields.items())

    def record_rows(self, t: float, rows: tuple[tuple, ...]) -> None:
        publish = self.server.publish_row
        for (name, names), row in zip(self._fields, rows):
            publish(t, name, names, row)

    def record(self, t: float, messages: Mapping[str, Mapping[str, object]]) -> None:
        fields = dict(self._fields)
        for name, message in messages.items():
            self.server.publish(t, name, message, fields.get(name))

    def finish(self) -> None:
        """Nothing to close (the server outlives the run's observers until the caller stops it)."""

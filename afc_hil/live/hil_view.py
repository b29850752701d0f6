"""``afc-hil hil --live``: the parent serves the merged session's channels while the nodes run.

Each node's writer thread sends its tick (:mod:`afc_hil.live.relay`); here the rig's part
(``/plant/state``, ``u_applied`` of ``/rig/actuator``) and the controller's part (``/sensors``,
``/reference``, ``/controller/control``, ``/controller/diagnostics``) of tick k are joined by
:func:`afc_hil.loop.rows.row_merger`, the function the co-simulation's tick and
:mod:`afc_hil.rig.merge` call, so the live ``/plant/state``, ``/sensors``, ``/reference``,
``/control`` and ``/controller/diagnostics`` are what ``session.mcap`` will hold; ``/timing``,
``/rig/actuator``, ``/controller/timing``, ``/can/tx`` and ``/can/rx`` pass through as recorded.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from afc_hil.live.relay import LIVE_RELAY_ENV, RelayReceiver
from afc_hil.live.server import LiveConfig, LiveServer
from afc_hil.loop.rows import row_merger
from afc_hil.loop.wiring import Loop, channel_fields

#: Channels each node records as the merged session has them.
PASS_THROUGH = {"rig": ("/timing", "/rig/actuator"), "controller": ("/controller/timing",)}
#: Ticks kept waiting for the other node's part before they are given up (and counted).
PENDING_TICKS = 1000
#: After the nodes stop, how long the last datagrams get to arrive (s).
SETTLE_S = 0.2


@dataclass
class _Parts:
    rig: tuple | None = None
    controller: tuple | None = None


class HilLiveView:
    """Joins the nodes' ticks and publishes them on ``server`` (call it with each decoded tick)."""

    def __init__(self, server: LiveServer, loop: Loop) -> None:
        self.server = server
        self.period_s = loop.period_s
        self.fields = channel_fields(loop)
        self.outputs, self.sensors = self.fields["/plant/state"], self.fields["/sensors"]
        self.rows = row_merger(loop.reference_output_index, loop.to_reference_units)
        self.pending: dict[int, _Parts] = {}
        self.unmatched = 0

    def __call__(self, tick: dict) -> None:
        t, node, messages = tick["t"], tick["node"], tick["messages"]
        for name in PASS_THROUGH.get(node, ()):
            if name in messages:
                self.server.publish(t, name, messages[name])
        for name, items in tick.get("frames", {}).items():
            for item in items:
                self.server.publish(t, name, item)
        k = round(t / self.period_s)
        parts = self.pending.setdefault(k, _Parts())
        if node == "rig":
            parts.rig = (tuple(messages["/plant/state"][f] for f in self.outputs), messages["/rig/actuator"]["u_applied"])
        elif node == "controller":
            reference, control = messages["/reference"], messages["/controller/control"]
            diagnostics = messages["/controller/diagnostics"]
            self.fields["/controller/diagnostics"] = tuple(diagnostics)
            parts.controller = (tuple(messages["/sensors"][f] for f in self.sensors),
                                (reference["value"], reference["rate"], reference["accel"]),
                                control["u"], control["mode"], tuple(diagnostics.values()))
        if parts.rig is not None and parts.controller is not None:
            del self.pending[k]
            self._publish(k * self.period_s, self.rows(parts.rig[0], parts.rig[1], parts.controller))
        elif len(self.pending) > PENDING_TICKS:
            del self.pending[min(self.pending)]
            self.unmatched += 1

    def _publish(self, t: float, rows: tuple) -> None:
        for (name, names), row in zip(self.fields.items(), rows):
            self.server.publish_row(t, name, names, row)


@dataclass
class HilLive:
    """The running live view of a hil run: its server, its receiver, its joiner."""

    server: LiveServer
    receiver: RelayReceiver
    view: HilLiveView

    def summary(self) -> str:
        """One line for the end of the run: published, lost on the way, not joined."""
        lost = ", ".join(f"{node} {n}" for node, n in sorted(self.receiver.lost.items())) or "none"
        line = (f"live: {self.server.published} messages published on ws://127.0.0.1:{self.server.port}; "
                f"datagrams lost between the nodes and the view: {lost}; ticks not joined: {self.view.unmatched + len(self.view.pending)}")
        if self.receiver.error is not None:
            line += f"; the live view failed: {type(self.receiver.error).__name__}: {self.receiver.error}"
        return line


@contextmanager
def hil_live(port: int | None, loop: Loop, say: Callable[[str], None] = print) -> Iterator[HilLive | None]:
    """Serve on ``port`` (None: yield None, nothing served) while the nodes run; the nodes find
    the relay through ``AFC_HIL_LIVE_RELAY`` in their environment, set here and removed after."""
    if port is None:
        yield None
        return
    server = LiveServer(LiveConfig(port=port))
    view = HilLiveView(server, loop)
    receiver = RelayReceiver(view).start()
    before = os.environ.get(LIVE_RELAY_ENV)
    os.environ[LIVE_RELAY_ENV] = str(receiver.port)
    say(f"live: serving on ws://127.0.0.1:{server.port} (Foxglove: open connection, layout docs/foxglove/afc-hil.json)")
    try:
        yield HilLive(server, receiver, view)
    finally:
        if before is None:
            os.environ.pop(LIVE_RELAY_ENV, None)
        else:
            os.environ[LIVE_RELAY_ENV] = before
        time.sleep(SETTLE_S)
        receiver.stop()
        server.stop()

"""Each node's own MCAP session, written from its writer thread (never from the tick).

The rig node records ``/plant/state``, ``/rig/actuator``, ``/timing``, ``/can/tx`` and
``/can/rx``; the controller node ``/sensors``, ``/reference``, ``/controller/control``,
``/controller/diagnostics``, ``/controller/timing``, ``/can/tx`` and ``/can/rx``. Every message
of tick k is stamped t = k·T (the tick index is the clock); frames carry their monotonic
timestamp (ns, the machine's one CLOCK_MONOTONIC, shared by both processes) as a field.
A session given ``live`` also hands each tick's messages to it, from the same writer thread
(``afc-hil hil --live``: :class:`afc_hil.live.relay.RelaySender`, which never waits).
:mod:`afc_hil.rig.merge` rebuilds the usual session from the two.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from afc_hil.loop.wiring import Loop, channel_fields
from afc_hil.rig.controller_node import ControllerTickRecord
from afc_hil.rig.rig_node import RigTickRecord
from afc_hil.sessions.mcap_log import McapSessionWriter

RIG_ACTUATOR_FIELDS = ("command", "u_applied", "watchdog_tripped", "mode", "command_arrived")
TIMING_FIELDS = ("scheduled_ns", "woke_ns", "lateness_us", "exec_us", "overruns", "command_latency_us")
FRAME_FIELDS = ("timestamp_ns", "node", "id", "data", "decode")
CONTROLLER_FIELDS = ("u", "mode", "command")
CONTROLLER_TIMING_FIELDS = ("received_ns", "sent_ns", "compute_us")


def frame_messages(frames, node: str) -> dict[str, list[dict]]:
    """The node's frames of one tick as ``/can/tx`` and ``/can/rx`` messages."""
    out: dict[str, list[dict]] = {"/can/tx": [], "/can/rx": []}
    for ns, direction, frame_id, data, decode in frames:
        out[f"/can/{direction}"].append(dict(timestamp_ns=ns, node=node, id=frame_id, data=data, decode=decode))
    return out


class NodeSession:
    """A node's session file: metadata, channels, and ``add`` for one tick's messages."""

    def __init__(self, path: Path, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]],
                 live=None) -> None:
        self.writer = McapSessionWriter(path)
        self.live = live  # also called with each tick (the live view's relay), or None
        self.writer.start(dict(metadata), {**fields, "/can/tx": FRAME_FIELDS, "/can/rx": FRAME_FIELDS})

    def add(self, t: float, messages: Mapping[str, dict], frames: dict[str, list[dict]]) -> None:
        self.writer.record(t, messages)
        for channel, items in frames.items():
            for item in items:
                self.writer.record(t, {channel: item})
        if self.live is not None:
            self.live(t, messages, frames)

    def finish(self) -> None:
        self.writer.finish()


class RigSession(NodeSession):
    """The rig node's session: its sink turns a :class:`RigTickRecord` into messages."""

    def __init__(self, path: Path, metadata: Mapping[str, str], loop: Loop, live=None) -> None:
        self.outputs = channel_fields(loop)["/plant/state"]
        self.period_s = loop.period_s
        super().__init__(path, metadata, {"/plant/state": self.outputs, "/rig/actuator": RIG_ACTUATOR_FIELDS,
                                          "/timing": TIMING_FIELDS}, live)

    def __call__(self, r: RigTickRecord) -> None:
        _, scheduled, woke, lateness, exec_ns, overruns = r.timing
        self.add(r.k * self.period_s, {
            "/plant/state": dict(zip(self.outputs, r.y)),
            "/rig/actuator": dict(command=r.command, u_applied=r.u_applied, watchdog_tripped=int(r.watchdog_tripped),
                                  mode=r.mode, command_arrived=int(r.command_arrived)),
            "/timing": dict(scheduled_ns=scheduled, woke_ns=woke, lateness_us=lateness / 1e3, exec_us=exec_ns / 1e3,
                            overruns=overruns, command_latency_us=r.latency_ns / 1e3 if r.latency_ns >= 0 else float("nan")),
        }, frame_messages(r.frames, "rig"))


class ControllerSession(NodeSession):
    """The controller node's session: its sink turns a :class:`ControllerTickRecord` into messages."""

    def __init__(self, path: Path, metadata: Mapping[str, str], loop: Loop, diagnostics: tuple[str, ...],
                 live=None) -> None:
        fields = channel_fields(loop)
        self.sensors, self.diagnostics = fields["/sensors"], diagnostics
        self.period_s = loop.period_s
        super().__init__(path, metadata, {"/sensors": self.sensors, "/reference": ("value", "rate", "accel"),
                                          "/controller/control": CONTROLLER_FIELDS,
                                          "/controller/diagnostics": diagnostics,
                                          "/controller/timing": CONTROLLER_TIMING_FIELDS}, live)

    def __call__(self, r: ControllerTickRecord) -> None:
        values, (value, rate, accel), u, mode, diag = r.record
        self.add(r.k * self.period_s, {
            "/sensors": dict(zip(self.sensors, values)),
            "/reference": dict(value=value, rate=rate, accel=accel),
            "/controller/control": dict(u=u, mode=mode, command=r.command),
            "/controller/diagnostics": dict(zip(self.diagnostics, diag)),
            "/controller/timing": dict(received_ns=r.received_ns, sent_ns=r.sent_ns,
                                       compute_us=(r.sent_ns - r.received_ns) / 1e3),
        }, frame_messages(r.frames, "controller"))

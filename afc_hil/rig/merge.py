"""Rebuild the usual session from the rig node's and the controller node's sessions.

Tick k's rows are assembled by :func:`afc_hil.loop.rows.row_merger`, the function the
co-simulation tick calls, from the rig's part (``/plant/state``, ``u_applied``) and the
controller's part (``/sensors``, ``/reference``, ``u``, ``mode``, diagnostics): the standard
channels of every tick both nodes recorded. Besides them the merged session has the rig's
``/timing`` and ``/rig/actuator`` for every tick the rig ran (so the safe state after a
controller's death is in it), the controller's ``/controller/timing``, and every frame of both
nodes on ``/can/tx`` and ``/can/rx`` (each with its node).

A run whose controller was restarted (``controller_restart``) has one controller session per
instance (``controller.mcap``, ``controller.1.mcap``, ...): each tick's controller part comes
from the instance that recorded it (a later one where two did), every frame of every instance
is kept, and the ticks no controller recorded (the restart's gap) are missing from the standard
channels; what the plant did then is in ``/rig/plant_state``: the rig's outputs on every tick
it ran, written for a run with a gap in its standard channels (a restart, or a controller that
died before the end) and for no other.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from afc_hil.loop.rows import row_merger
from afc_hil.loop.wiring import Loop, channel_fields
from afc_hil.rig.node_sessions import (CONTROLLER_TIMING_FIELDS, FRAME_FIELDS, RIG_ACTUATOR_FIELDS,
                                       TIMING_FIELDS)
from afc_hil.sessions.data import SessionData
from afc_hil.sessions.mcap_log import McapSessionWriter, read_session

#: Channels taken over as they are, and from which node.
_RIG_EXTRA = (("/timing", TIMING_FIELDS), ("/rig/actuator", RIG_ACTUATOR_FIELDS))
_CONTROLLER_EXTRA = (("/controller/timing", CONTROLLER_TIMING_FIELDS),)


def _ticks(channel: Mapping[str, np.ndarray], period_s: float) -> np.ndarray:
    return np.rint(channel["t"] / period_s).astype(np.int64)


def _column_rows(channel: Mapping[str, np.ndarray], fields: tuple[str, ...]) -> list[tuple]:
    columns = [channel[f].tolist() for f in fields]
    return list(zip(*columns)) if columns else [()] * len(channel["t"])


#: The rig's outputs on every tick it ran, in a merged session with a gap in its standard channels.
RIG_PLANT_STATE = "/rig/plant_state"


def merge_sessions(rig_path: Path, controller_paths: Path | Sequence[Path], out: Path, loop: Loop,
                   metadata: Mapping[str, str]) -> int:
    """Write ``out`` from the rig's session and the controller's (one per controller instance, in
    start order); returns the number of ticks with every channel."""
    rig = read_session(rig_path)
    controllers = [read_session(p) for p in ([controller_paths] if isinstance(controller_paths, Path) else controller_paths)]
    fields = channel_fields(loop)
    diag = tuple(f for f in controllers[0].channel("/controller/diagnostics") if f != "t")
    fields["/controller/diagnostics"] = diag
    dt = loop.period_s
    rig_k = _ticks(rig.channel("/plant/state"), dt).tolist()
    parts = _controller_parts(controllers, fields["/sensors"], diag, dt)
    both = sorted(set(rig_k) & parts.keys())
    rig_at = {k: i for i, k in enumerate(rig_k)}
    y = _column_rows(rig.channel("/plant/state"), fields["/plant/state"])
    u_applied = rig.channel("/rig/actuator")["u_applied"].tolist()
    rows = row_merger(loop.reference_output_index, loop.to_reference_units)
    gap = len(both) < len(rig_k)
    writer = McapSessionWriter(out)
    extra = {name: f for name, f in _RIG_EXTRA + _CONTROLLER_EXTRA}
    if gap:
        extra[RIG_PLANT_STATE] = fields["/plant/state"]
    writer.start(dict(metadata), {**fields, **extra, "/can/tx": FRAME_FIELDS, "/can/rx": FRAME_FIELDS})
    try:
        for k in both:
            i = rig_at[k]
            writer.record(k * dt, _as_messages(fields, rows(y[i], u_applied[i], parts[k])))
        _copy(writer, rig, _RIG_EXTRA)
        if gap:
            _copy(writer, rig, (("/plant/state", fields["/plant/state"]),), RIG_PLANT_STATE)
        for ctl in controllers:
            _copy(writer, ctl, _CONTROLLER_EXTRA)
        for data in (rig, *controllers):
            for name in ("/can/tx", "/can/rx"):
                if name in data.channels:
                    _copy(writer, data, ((name, FRAME_FIELDS),))
    finally:
        writer.finish()
    return len(both)


def _controller_parts(controllers: Sequence[SessionData], sensor_fields: tuple[str, ...], diag: tuple[str, ...],
                      dt: float) -> dict[int, tuple]:
    """Tick -> the controller's part of its rows (``ControllerRecord``), from every instance's
    session in start order (a later instance's tick wins)."""
    parts: dict[int, tuple] = {}
    for ctl in controllers:
        ticks = _ticks(ctl.channel("/sensors"), dt).tolist()
        sensors = _column_rows(ctl.channel("/sensors"), sensor_fields)
        reference = _column_rows(ctl.channel("/reference"), ("value", "rate", "accel"))
        control = ctl.channel("/controller/control")
        u, mode = control["u"].tolist(), control["mode"].tolist()
        diagnostics = _column_rows(ctl.channel("/controller/diagnostics"), diag)
        for j, k in enumerate(ticks):
            parts[k] = (sensors[j], reference[j], u[j], mode[j], diagnostics[j])
    return parts


def _as_messages(fields: Mapping[str, tuple[str, ...]], rows: tuple) -> dict[str, dict]:
    return {name: dict(zip(names, row)) for (name, names), row in zip(fields.items(), rows)}


def _copy(writer: McapSessionWriter, data: SessionData, channels, as_name: str | None = None) -> None:
    for name, names in channels:
        if name not in data.channels:
            continue
        channel = data.channel(name)
        for t, row in zip(channel["t"].tolist(), _column_rows(channel, names)):
            writer.record(t, {as_name or name: dict(zip(names, row))})

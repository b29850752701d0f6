"""Rebuild the usual session from the rig node's and the controller node's sessions.

Tick k's rows are assembled by :func:`afc_hil.loop.rows.row_merger`, the function the
co-simulation tick calls, from the rig's part (``/plant/state``, ``u_applied``) and the
controller's part (``/sensors``, ``/reference``, ``u``, ``mode``, diagnostics): the standard
channels of every tick both nodes recorded. Besides them the merged session has the rig's
``/timing`` and ``/rig/actuator`` for every tick the rig ran (so the safe state after a
controller's death is in it), the controller's ``/controller/timing``, and every frame of both
nodes on ``/can/tx`` and ``/can/rx`` (each with its node).
"""

from __future__ import annotations

from collections.abc import Mapping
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


def merge_sessions(rig_path: Path, controller_path: Path, out: Path, loop: Loop,
                   metadata: Mapping[str, str]) -> int:
    """Write ``out`` from the two node sessions; returns the number of ticks with every channel."""
    rig, ctl = read_session(rig_path), read_session(controller_path)
    fields = channel_fields(loop)
    diag = tuple(f for f in ctl.channel("/controller/diagnostics") if f != "t")
    fields["/controller/diagnostics"] = diag
    dt = loop.period_s
    rig_k = _ticks(rig.channel("/plant/state"), dt)
    ctl_k = _ticks(ctl.channel("/sensors"), dt)
    both = sorted(set(rig_k.tolist()) & set(ctl_k.tolist()))
    rig_at = {k: i for i, k in enumerate(rig_k.tolist())}
    ctl_at = {k: i for i, k in enumerate(ctl_k.tolist())}
    y = _column_rows(rig.channel("/plant/state"), fields["/plant/state"])
    u_applied = rig.channel("/rig/actuator")["u_applied"].tolist()
    sensors = _column_rows(ctl.channel("/sensors"), fields["/sensors"])
    reference = _column_rows(ctl.channel("/reference"), ("value", "rate", "accel"))
    control = ctl.channel("/controller/control")
    u, mode = control["u"].tolist(), control["mode"].tolist()
    diagnostics = _column_rows(ctl.channel("/controller/diagnostics"), diag)
    rows = row_merger(loop.reference_output_index, loop.to_reference_units)
    writer = McapSessionWriter(out)
    extra = {name: f for name, f in _RIG_EXTRA + _CONTROLLER_EXTRA}
    writer.start(dict(metadata), {**fields, **extra, "/can/tx": FRAME_FIELDS, "/can/rx": FRAME_FIELDS})
    try:
        for k in both:
            i, j = rig_at[k], ctl_at[k]
            writer.record(k * dt, _as_messages(fields, rows(y[i], u_applied[i], (sensors[j], reference[j], u[j], mode[j],
                                                                                  diagnostics[j]))))
        _copy(writer, rig, _RIG_EXTRA)
        _copy(writer, ctl, _CONTROLLER_EXTRA)
        for data in (rig, ctl):
            for name in ("/can/tx", "/can/rx"):
                if name in data.channels:
                    _copy(writer, data, ((name, FRAME_FIELDS),))
    finally:
        writer.finish()
    return len(both)


def _as_messages(fields: Mapping[str, tuple[str, ...]], rows: tuple) -> dict[str, dict]:
    return {name: dict(zip(names, row)) for (name, names), row in zip(fields.items(), rows)}


def _copy(writer: McapSessionWriter, data: SessionData, channels) -> None:
    for name, names in channels:
        if name not in data.channels:
            continue
        channel = data.channel(name)
        for t, row in zip(channel["t"].tolist(), _column_rows(channel, names)):
            writer.record(t, {name: dict(zip(names, row))})

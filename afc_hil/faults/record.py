"""The ``/faults`` channel: what was injected and when.

One message per change: ``event`` is ``start`` (the first tick of the fault's window) or
``end`` (the first tick after it), with the fault's ``kind``, ``target``, ``start_s``,
``duration_s`` (``inf``: for ever) and ``params`` (JSON). The session's metadata holds the
whole list as ``faults`` (JSON, :func:`~afc_hil.faults.spec.faults_json`). A run with no
faults has neither, so its session is what it was.

In co-simulation the windows are known before the run (the stages act on exactly the ticks
``start_s <= k·dt < start_s + duration_s``), so the events are written as the ticks pass
(:class:`FaultChannel` around the session writer). A rig run's channel is added to its merged
session afterwards (:func:`annotate`), on the same ticks (the bus faults and the rig's restarts
act on exactly them), except for a real-time ``controller_restart``, which the hil parent
carries out by the wall clock: its start is the first tick at or after the kill and its end
the first at or after the new controller's start, as measured.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence

import numpy as np

from afc_hil.faults.spec import FaultSpec, faults_json

CHANNEL = "/faults"
FIELDS = ("event", "kind", "target", "start_s", "duration_s", "params")


def first_tick(time_s: float, period_s: float) -> float:
    """The first tick k with k·dt >= ``time_s`` (inf for inf)."""
    if not math.isfinite(time_s):
        return math.inf
    k = max(math.floor(time_s / period_s) - 1, 0)
    while k * period_s < time_s:
        k += 1
    return k


def message(event: str, fault: FaultSpec) -> dict[str, object]:
    """One ``/faults`` message (``t`` not included)."""
    d = fault.as_dict()
    return {"event": event, "kind": fault.kind, "target": fault.target, "start_s": fault.start_s,
            "duration_s": str(d["duration_s"]) if d["duration_s"] == "inf" else repr(fault.duration_s),
            "params": json.dumps(d["params"], sort_keys=True)}


def events(faults: Sequence[FaultSpec], period_s: float, n_ticks: int,
           happened: Mapping[int, tuple[float, float]] | None = None) -> list[tuple[int, dict[str, object]]]:
    """(tick, message) of every start and end within ``n_ticks``, in tick order (a bus fault's
    window is on the same ticks: the rig's k-th Sensors frame opens tick k). ``happened`` gives,
    by index in ``faults``, the (start, end) ticks a fault really had (end inf: not reached)."""
    out = []
    for i, fault in enumerate(faults):
        start, end = (happened or {}).get(i, (first_tick(fault.start_s, period_s), first_tick(fault.end_s, period_s)))
        for event, tick in (("start", start), ("end", end)):
            if tick < n_ticks:
                out.append((int(tick), message(event, fault)))
    return sorted(out, key=lambda e: e[0])


class FaultChannel:
    """An observer around ``inner`` (the session writer) that adds the ``faults`` metadata and
    the ``/faults`` channel's events as the ticks pass; everything else goes through."""

    def __init__(self, inner, faults: Sequence[FaultSpec]) -> None:
        self.inner, self.faults = inner, tuple(faults)
        self._due: list[tuple[int, dict]] = []
        self._period = 1.0

    def start(self, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]]) -> None:
        self._period = float(metadata.get("period_s", "1.0"))
        duration = float(metadata.get("duration_s", "inf"))
        n = round(duration / self._period) if math.isfinite(duration) else 2**62
        self._due = events(self.faults, self._period, max(n, 1))
        self._k = 0
        self.inner.start({**metadata, "faults": faults_json(self.faults)}, {**fields, CHANNEL: FIELDS})

    def _after(self, t: float) -> None:
        while self._due and self._due[0][0] <= self._k:
            tick, msg = self._due.pop(0)
            self.inner.record(tick * self._period, {CHANNEL: msg})
        self._k += 1

    def record(self, t: float, messages) -> None:
        self.inner.record(t, messages)
        self._after(t)

    def record_rows(self, t: float, rows) -> None:
        self.inner.record_rows(t, rows)
        self._after(t)

    def begin_finish(self) -> None:
        """The inner writer's ``begin_finish`` (sessions.data.Observer), if it has one."""
        begin = getattr(self.inner, "begin_finish", None)
        if begin is not None:
            begin()

    def finish(self) -> None:
        self.inner.finish()


def fault_channel(inner, faults: Sequence[FaultSpec]):
    """``inner`` itself when there are no faults, else wrapped in :class:`FaultChannel`."""
    return FaultChannel(inner, faults) if faults else inner


def annotate(data, faults: Sequence[FaultSpec], n_ticks: int | None = None,
             happened: Mapping[int, tuple[float, float]] | None = None) -> None:
    """Add the ``faults`` metadata and the ``/faults`` channel to a recorded SessionData
    (what :class:`FaultChannel` puts in the file); no faults: nothing changes. ``happened``: as
    :func:`events`'."""
    if not faults:
        return
    period = float(data.metadata.get("period_s", "1.0"))
    n = n_ticks if n_ticks is not None else _ticks_run(data, period)
    found = events(faults, period, n, happened)
    data.metadata["faults"] = faults_json(faults)
    columns: dict[str, np.ndarray] = {"t": np.asarray([k * period for k, _ in found], dtype=float)}
    for name in FIELDS:
        values = [m[name] for _, m in found]
        columns[name] = np.asarray(values, dtype=float if name == "start_s" else object)
    data.channels[CHANNEL] = columns


def _ticks_run(data, period_s: float) -> int:
    """How many ticks the run had: the rig's (a rig session's standard channels may have a gap
    where no controller answered), else the ``/control`` rows'."""
    rig = data.channels.get("/rig/actuator")
    if rig is not None and len(rig["t"]):
        return int(round(float(rig["t"][-1]) / period_s)) + 1
    return len(data.channel("/control")["t"])

"""The metrics a fault adds (docs/faults.md, "Metrics"): how soon the bench saw it, how long
the rig sat in its safe state, how soon the loop was back.

Computed for a session whose metadata names faults (``faults``, JSON); a rig session (one with
``/rig/actuator``) gets ``safe_state_s`` with or without faults (a trip after arming, say from a
late controller, is worth seeing in every hil run). A co-simulated run with no faults gets none
of them, so its metrics are what they were.

* ``fault_start_s``: the earliest fault's start (s);
* ``time_to_detect_s``: from it to the first watchdog trip (the tick ``/rig/actuator``
  ``watchdog_tripped`` goes to 1), the first tick of a rig restart (``mode`` rebooting: the rig's
  own safe state, at once) or rejected frame (``/can/rx`` ``decode`` = ``rejected: ...``) at or
  after it; NaN if the bench saw nothing (a co-simulated sensor fault: there is no bus);
* ``safe_state_s``: time in the safe state once the watchdog had armed, ticks × dt (0 without a
  rig): the watchdog tripped, the rig rebooting, or waiting again (unarmed after a rig restart,
  until a command arms it);
* ``recovery_time_s``: from the last fault's end to the first tick from which |e| stays within
  the recovery band for the rest of the run; NaN if it never does or a fault lasts for ever.
  The band is ``RECOVERY_BAND_FACTOR`` × the largest |e| over the ``PRE_FAULT_S`` before the
  first fault, at least ``MIN_RECOVERY_BAND`` (reference units) [proposed];
* ``rejoin_time_s`` (process faults only): from the last process fault's end (its ``/faults``
  ``end`` event: the new controller started, the rig's electronics back) to the first tick the
  rig applies a controller's command again (``mode`` run with ``command_arrived``); NaN if it
  never does (a trip that no re-arm cleared keeps the rig safe to the end).
"""

from __future__ import annotations

import json
import math

import numpy as np

from afc_hil.can.modes import MODE_REBOOTING, MODE_RUN, MODE_WAITING

#: Recovery band: this many times the pre-fault error [proposed].
RECOVERY_BAND_FACTOR = 2.0
#: The window before the fault the band is measured over (s) [proposed].
PRE_FAULT_S = 1.0
#: The band's floor (reference units) [proposed].
MIN_RECOVERY_BAND = 1e-3


def fault_metrics(data) -> dict[str, float]:
    """The fault metrics of ``data`` (a SessionData); {} for a co-simulated run without faults,
    only ``safe_state_s`` for a rig session without faults."""
    dt = float(data.metadata.get("period_s", "nan"))
    rig = {"safe_state_s": _safe_s(data, dt)} if "/rig/actuator" in data.channels else {}
    faults = json.loads(data.metadata.get("faults", "") or "[]")
    if not faults:
        return rig
    start = min(float(f["start_s"]) for f in faults)
    ends = [float(f["start_s"]) + float(f["duration_s"]) for f in faults]
    out = {"fault_start_s": start, "time_to_detect_s": _detect(data, start) - start,
           "safe_state_s": _safe_s(data, dt), "recovery_time_s": _recovery(data, start, max(ends))}
    process = [f for f in faults if f["kind"] in PROCESS_KINDS]
    if process:
        out["rejoin_time_s"] = _rejoin(data, process)
    return out


#: The process fault kinds (afc_hil/faults/process.py), whose metrics add ``rejoin_time_s``.
PROCESS_KINDS = ("controller_restart", "rig_restart")


def _detect(data, start: float) -> float:
    times = []
    if "/rig/actuator" in data.channels:
        rig = data.channels["/rig/actuator"]
        tripped = np.asarray(rig["watchdog_tripped"], dtype=float) > 0
        trips = tripped & ~np.concatenate(([False], tripped[:-1]))  # a trip: the tick it goes safe
        rebooting = np.asarray(rig["mode"], dtype=float) == MODE_REBOOTING
        hit = np.flatnonzero((trips | rebooting) & (rig["t"] >= start))
        if hit.size:
            times.append(float(rig["t"][hit[0]]))
    if "/can/rx" in data.channels:
        rx = data.channels["/can/rx"]
        for t, decode in zip(rx["t"], rx["decode"]):
            if t >= start and str(decode).startswith("rejected"):
                times.append(float(t))
                break
    return min(times) if times else math.nan


def _safe_s(data, dt: float) -> float:
    """Ticks in the safe state after the watchdog first armed × dt: tripped, rebooting, or
    waiting again (a rig restart unarms it; before the first arming, waiting is not counted)."""
    if "/rig/actuator" not in data.channels:
        return 0.0
    rig = data.channels["/rig/actuator"]
    mode = np.asarray(rig["mode"], dtype=float)
    armed = np.cumsum(np.asarray(rig["command_arrived"], dtype=float) > 0) > 0  # the first command arms it
    safe = (np.asarray(rig["watchdog_tripped"], dtype=float) > 0) | (mode == MODE_REBOOTING) | (mode == MODE_WAITING)
    return float(np.count_nonzero(safe & armed) * dt)


def _rejoin(data, process: list[dict]) -> float:
    """From the last process fault's end to the first tick at or after it with a controller's
    command applied (mode run, the command arrived); NaN if none."""
    if "/rig/actuator" not in data.channels:
        return math.nan
    last = max(process, key=lambda f: float(f["start_s"]))
    end = _event_time(data, last, "end", float(last["start_s"]) + float(last["duration_s"]))
    rig = data.channels["/rig/actuator"]
    applied = (np.asarray(rig["mode"], dtype=float) == MODE_RUN) & (np.asarray(rig["command_arrived"], dtype=float) > 0)
    hit = np.flatnonzero(applied & (rig["t"] >= end - 1e-9))
    return float(rig["t"][hit[0]] - end) if hit.size else math.nan


def _event_time(data, fault: dict, event: str, default: float) -> float:
    """The time of ``fault``'s ``event`` on the ``/faults`` channel (what happened), else ``default``."""
    channel = data.channels.get("/faults")
    if channel is None:
        return default
    for t, e, kind, start in zip(channel["t"], channel["event"], channel["kind"], channel["start_s"]):
        if e == event and kind == fault["kind"] and float(start) == float(fault["start_s"]):
            return float(t)
    return default


def _recovery(data, start: float, end: float) -> float:
    if not math.isfinite(end):
        return math.nan
    ref = data.channel("/reference")
    t, e = ref["t"], np.abs(np.asarray(ref["error"], dtype=float))
    before = e[(t >= start - PRE_FAULT_S) & (t < start)]
    band = max(RECOVERY_BAND_FACTOR * float(before.max()) if before.size else 0.0, MIN_RECOVERY_BAND)
    outside = np.flatnonzero(~(e <= band) & (t >= end))
    after = t >= end
    if not after.any():
        return math.nan
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last + 1 >= len(t):
        return math.nan
    return float(t[last + 1] - end)

"""The metrics a fault adds (docs/faults.md, "Metrics"): how soon the bench saw it, how long
the rig sat in its safe state, how soon the loop was back.

Computed for a session whose metadata names faults (``faults``, JSON); a rig session (one with
``/rig/actuator``) gets ``safe_state_s`` with or without faults (a trip after arming, say from a
late controller, is worth seeing in every hil run). A co-simulated run with no faults gets none
of them, so its metrics are what they were.

* ``fault_start_s``: the earliest fault's start (s);
* ``time_to_detect_s``: from it to the first watchdog trip (the tick ``/rig/actuator``
  ``watchdog_tripped`` goes to 1) or rejected frame (``/can/rx`` ``decode`` = ``rejected: ...``) at or
  after it; NaN if the bench saw nothing (a co-simulated sensor fault: there is no bus);
* ``safe_state_s``: time with the watchdog tripped, ticks × dt (0 without a rig);
* ``recovery_time_s``: from the last fault's end to the first tick from which |e| stays within
  the recovery band for the rest of the run; NaN if it never does or a fault lasts for ever.
  The band is ``RECOVERY_BAND_FACTOR`` × the largest |e| over the ``PRE_FAULT_S`` before the
  first fault, at least ``MIN_RECOVERY_BAND`` (reference units) [proposed].
"""

from __future__ import annotations

import json
import math

import numpy as np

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
    return {"fault_start_s": start, "time_to_detect_s": _detect(data, start) - start,
            "safe_state_s": _safe_s(data, dt), "recovery_time_s": _recovery(data, start, max(ends))}


def _detect(data, start: float) -> float:
    times = []
    if "/rig/actuator" in data.channels:
        rig = data.channels["/rig/actuator"]
        tripped = np.asarray(rig["watchdog_tripped"], dtype=float) > 0
        trips = tripped & ~np.concatenate(([False], tripped[:-1]))  # a trip: the tick it goes safe
        hit = np.flatnonzero(trips & (rig["t"] >= start))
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
    if "/rig/actuator" not in data.channels:
        return 0.0
    return float(np.count_nonzero(np.asarray(data.channels["/rig/actuator"]["watchdog_tripped"], dtype=float) > 0) * dt)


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

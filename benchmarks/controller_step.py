"""Microseconds per ``Controller.update`` and per ``Controller.diagnostics`` (the bench logs
both every tick) for every controller in the registry; prints JSON.

Each controller is fed plausible, slowly varying sensor values for its plant (the pendulum
near upright, so that its balancing law runs, not the swing-up) and timed over many ticks
with ``time.perf_counter``. Target: <= 20 us for the pendulum IAFC and DAFC (5 rules).

Usage: ``python benchmarks/controller_step.py [--ticks N] [--repeats R]``
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable

from afc_hil.controllers import CONTROLLERS, Reference

TARGET_US = {"rip_iafc": 20.0, "rip_iafc_known": 20.0, "rip_dafc_fl": 20.0, "rip_dafc_lqr": 20.0}


def _pendulum(k: int) -> dict[str, float]:
    s = math.sin(0.01 * k)
    return {"pend_angle": 0.05 * s, "pend_rate": 0.5 * math.cos(0.01 * k), "base_angle": 0.2 * s, "base_rate": 0.3 * s}


#: Plausible sensors per plant (docs/architecture.md, "what the bench hands a controller").
SENSORS: dict[str, Callable[[int], dict[str, float]]] = {
    "RotaryPendulum": _pendulum,
    "TankProcess": lambda k: {"volume": 3.0 + 0.5 * math.sin(0.01 * k)},
    "BallBeam": lambda k: {"ball_diode": float(16 + round(5 * math.sin(0.01 * k)))},
    "CartPole": lambda k: {"pole_angle": 0.05 * math.sin(0.01 * k)},
}


def time_controller(cid: str, ticks: int, repeats: int) -> dict[str, object]:
    """Best-of-``repeats`` mean microseconds per update, and per diagnostics call after it,
    over ``ticks`` ticks."""
    cls = CONTROLLERS.get(cid)
    sensors_of = SENSORS[cls.plant]
    sensors = [sensors_of(k) for k in range(ticks)]
    ref = Reference()
    best = best_diag = math.inf
    for _ in range(repeats):
        controller = cls(period=0.01)
        if hasattr(controller, "phase"):  # the pendulum supervisor: time the balancing law
            controller.phase = "balance"
        update_s = diag_s = 0.0
        for k in range(ticks):
            t0 = time.perf_counter()
            controller.update(k, k * 0.01, sensors[k], ref)
            t1 = time.perf_counter()
            controller.diagnostics()
            t2 = time.perf_counter()
            update_s, diag_s = update_s + (t1 - t0), diag_s + (t2 - t1)
        best, best_diag = min(best, update_s / ticks * 1e6), min(best_diag, diag_s / ticks * 1e6)
    row: dict[str, object] = {"plant": cls.plant, "us_per_update": round(best, 2),
                              "us_per_diagnostics": round(best_diag, 2)}
    if cid in TARGET_US:
        row["target_us"] = TARGET_US[cid]
        row["meets_target"] = best <= TARGET_US[cid]
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    results = {}
    for cid in CONTROLLERS.names():
        try:
            results[cid] = time_controller(cid, args.ticks, args.repeats)
        except Exception as exc:  # a controller that cannot run on these sensors: say so
            results[cid] = {"plant": CONTROLLERS.get(cid).plant, "error": f"{type(exc).__name__}: {exc}"}
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()

"""Rig timing: a real-time ``afc-hil hil`` run of p97_rip_iafc_known over slcan, idle and with one
core loaded by a busy process this script starts and stops itself. Prints JSON.

From the rig's own session (``nodes/rig.mcap``): period jitter = |wake-up − scheduled| of each tick
start (µs, median/p99/max), the latency from the rig sending a tick's Sensors frame to receiving
the Command that answers it (µs), missed ticks, overruns, queue drops, watchdog trips.
Targets (the rig issue): p99 jitter <= 100 µs idle, <= 200 µs loaded; p99 latency <= 1.5 ms;
no missed tick; no queue drop.

    .venv/bin/python benchmarks/rig_timing.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENT = ROOT / "experiments" / "p97_rip_iafc_known.toml"


def _stats(values: np.ndarray) -> dict:
    values = values[np.isfinite(values)]
    if not len(values):
        return {"median": None, "p99": None, "max": None}
    return {k: round(float(v), 1) for k, v in
            (("median", np.median(values)), ("p99", np.percentile(values, 99)), ("max", values.max()))}


def run(seconds: float, load: bool) -> dict:
    from afc_hil.sessions.mcap_log import read_session

    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if load else None
    try:
        if busy is not None:
            os.sched_setaffinity(busy.pid, {1})  # the rig's core
        with tempfile.TemporaryDirectory() as tmp:
            done = subprocess.run([sys.executable, "-m", "afc_hil.cli", "hil", str(EXPERIMENT), "--disturbance", "bolts",
                                   "--duration", str(seconds), "--out", tmp, "--max-overruns", "1000000"],
                                  capture_output=True, text=True, cwd=ROOT)
            if done.returncode != 0:
                return {"error": (done.stderr or done.stdout).strip().splitlines()[-1]}
            timing = read_session(Path(tmp) / "nodes" / "rig.mcap").channel("/timing")
            summary = json.loads((Path(tmp) / "nodes" / "rig.summary.json").read_text())
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
    return {"ticks": len(timing["t"]), "jitter_us": _stats(np.abs(timing["lateness_us"])),
            "latency_us": _stats(timing["command_latency_us"]), "missed_ticks": summary["missed"],
            "overruns": summary["overruns"], "queue_drops": summary["queue_drops"],
            "watchdog_trips": summary["watchdog_trips"], "late_commands": summary["late_commands"],
            "realtime": summary["realtime"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    result = {"seconds": args.seconds, "transport": "slcan", "idle": run(args.seconds, False),
              "loaded_one_core": run(args.seconds, True), "loadavg_1min": os.getloadavg()[0]}
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

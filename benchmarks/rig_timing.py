"""Rig timing: a real-time ``afc-hil hil`` run of p97_rip_iafc_known over slcan, idle and with one
core loaded by a busy process this script starts and stops itself. Prints JSON.

From the rig's own session (``nodes/rig.mcap``): period jitter = |wake-up − scheduled| of each tick
start (µs, median/p99/max), the latency from the rig sending a tick's Sensors frame to receiving
the Command that answers it (µs), missed ticks, overruns, queue drops, watchdog trips.
Targets (the rig issue): p99 jitter <= 100 µs idle, <= 200 µs loaded; p99 latency <= 1.5 ms;
no missed tick; no queue drop. A third run (``idle_live``) adds ``--live`` with a Foxglove
WebSocket client subscribed to every channel (the live-view issue: the same targets hold), and
reports the messages the client received and the datagrams the nodes dropped.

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


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _watch(port: int, counts: dict) -> None:
    """A Foxglove WebSocket client: subscribe to every advertised channel, count message frames."""
    import asyncio
    import time

    import websockets

    deadline = time.monotonic() + 120
    while True:
        try:
            ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"])
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.05)
    async with ws:
        sid = 0
        try:
            async for frame in ws:
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message.get("op") == "advertise":
                        subs = []
                        for channel in message["channels"]:
                            sid += 1
                            subs.append({"id": sid, "channelId": channel["id"]})
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                elif frame[0] == 1:
                    counts["messages"] = counts.get("messages", 0) + 1
        except websockets.ConnectionClosed:
            pass


def run(seconds: float, load: bool, live: bool = False) -> dict:
    import asyncio
    import threading

    from afc_hil.sessions.mcap_log import read_session

    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if load else None
    counts: dict = {}
    port = _free_port() if live else None
    client = threading.Thread(target=lambda: asyncio.run(_watch(port, counts)), daemon=True) if live else None
    try:
        if busy is not None:
            os.sched_setaffinity(busy.pid, {1})  # the rig's core
        if client is not None:
            client.start()
        with tempfile.TemporaryDirectory() as tmp:
            done = subprocess.run([sys.executable, "-m", "afc_hil.cli", "hil", str(EXPERIMENT), "--disturbance", "bolts",
                                   "--duration", str(seconds), "--out", tmp, "--max-overruns", "1000000",
                                   *(["--live", str(port)] if live else [])],
                                  capture_output=True, text=True, cwd=ROOT)
            if done.returncode != 0:
                return {"error": (done.stderr or done.stdout).strip().splitlines()[-1]}
            timing = read_session(Path(tmp) / "nodes" / "rig.mcap").channel("/timing")
            summary = json.loads((Path(tmp) / "nodes" / "rig.summary.json").read_text())
            controller = json.loads((Path(tmp) / "nodes" / "controller.summary.json").read_text())
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
        if client is not None:
            client.join(10)
    extra = {"live_client_messages": counts.get("messages", 0),
             "live_dropped": {"rig": summary.get("live_dropped"), "controller": controller.get("live_dropped")}} if live else {}
    return {**extra, "ticks": len(timing["t"]), "jitter_us": _stats(np.abs(timing["lateness_us"])),
            "latency_us": _stats(timing["command_latency_us"]), "missed_ticks": summary["missed"],
            "overruns": summary["overruns"], "queue_drops": summary["queue_drops"],
            "watchdog_trips": summary["watchdog_trips"], "late_commands": summary["late_commands"],
            "realtime": summary["realtime"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    result = {"seconds": args.seconds, "transport": "slcan", "idle": run(args.seconds, False),
              "loaded_one_core": run(args.seconds, True), "idle_live": run(args.seconds, False, live=True),
              "loadavg_1min": os.getloadavg()[0]}
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

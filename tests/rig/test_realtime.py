"""The rig in real time over slcan: a 20 s run of p97_rip_iafc_known completes without a halt
and its session accounts for every tick; a controller killed mid-run leaves the rig safe within
the watchdog's 3 ticks, the session readable, and ``afc-hil hil`` naming the controller.

No wall-clock figure is asserted (benchmarks/rig_timing.py measures those).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hil_helpers import EXPERIMENTS, ROOT
from tests.process_groups import children
from afc_hil.sessions.mcap_log import read_session

EXPERIMENT = EXPERIMENTS / "p97_rip_iafc_known.toml"


def test_twenty_seconds_in_real_time(tmp_path: Path) -> None:
    out = tmp_path / "hil"
    done = subprocess.run([sys.executable, "-m", "afc_hil.cli", "hil", str(EXPERIMENT), "--duration", "20",
                           "--disturbance", "bolts", "--out", str(out), "--max-overruns", "1000"],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    session = read_session(out / "session.mcap")
    ticks = 2000
    assert len(session.channel("/timing")["t"]) == ticks
    assert len(session.channel("/plant/state")["t"]) == ticks
    rx = session.channel("/can/rx")
    sensors_at_controller = (rx["node"] == "controller") & (rx["decode"] == "Sensors")
    assert int(sensors_at_controller.sum()) == ticks  # every sensor frame reached the controller
    assert (out / "metrics.json").exists() and (out / "figure.png").exists()


def test_controller_killed_leaves_the_rig_safe_within_three_ticks(tmp_path: Path) -> None:
    out = tmp_path / "hil"
    hil = subprocess.Popen([sys.executable, "-m", "afc_hil.cli", "hil", str(EXPERIMENT), "--duration", "10",
                            "--out", str(out), "--max-overruns", "1000"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    try:
        deadline = time.monotonic() + 120
        while not (out / "nodes" / "controller.ready.json").exists():
            assert hil.poll() is None and time.monotonic() < deadline, hil.stdout.read() if hil.poll() else "timeout"
            time.sleep(0.05)
        time.sleep(3.0)  # the run is going
        controller = [pid for pid, cmd in children(hil.pid).items() if " controller " in f" {cmd} "]
        assert len(controller) == 1
        os.kill(controller[0], signal.SIGKILL)
        output, _ = hil.communicate(timeout=120)
    finally:
        if hil.poll() is None:
            hil.kill()
    assert hil.returncode == 3, output
    assert "controller" in output.splitlines()[-1]
    assert children(hil.pid) == {}
    rig = read_session(out / "nodes" / "rig.mcap").channel("/rig/actuator")
    # by tick number, not by row: under load the writer queue may drop a record (counted), so a
    # row index is not a tick
    ticks = np.rint(rig["t"] / 0.01).astype(int)
    arrived, tripped = rig["command_arrived"], rig["watchdog_tripped"]
    last = int(ticks[np.nonzero(arrived)[0][-1]])
    at = {k: i for i, k in enumerate(ticks)}
    assert tripped[at[last + 3]] == 1 and (last + 2 not in at or not tripped[at[last + 2]])  # safe on the 3rd tick
    after = ticks >= last + 3
    assert np.all(tripped[after] == 1)
    assert np.all(rig["command"][after] == rig["command"][at[last + 3]])  # the safe code, held
    merged = read_session(out / "session.mcap")
    # readable up to the controller's death, less what its writer had not been handed yet
    # (a batch is at most half a chunk, 0.5 s of experiment: docs/review.md)
    assert last - 50 <= len(merged.channel("/plant/state")["t"]) <= last + 1

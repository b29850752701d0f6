"""Lockstep over SocketCAN on a real ``vcan0`` (inside the VM of scripts/socketcan_vm/run):
the pendulum's rig and controller nodes as two processes on the kernel's CAN stack give
``afc-hil run``'s numbers bit for bit. Skipped where there is no ``vcan0`` (this machine's kernel).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "experiments" / "p97_rip_iafc_known.toml"

pytestmark = pytest.mark.skipif(not Path("/sys/class/net/vcan0").exists(), reason="no vcan0 on this kernel")


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "afc_hil.cli", *args], capture_output=True, text=True, timeout=900)


def test_pendulum_lockstep_over_vcan0_equals_cosimulation(tmp_path: Path) -> None:
    from afc_hil.sessions.mcap_log import read_session

    common = ["--duration", "1.0", "--backend", "python", "--disturbance", "bolts"]
    run = _cli("run", str(EXPERIMENT), "--out", str(tmp_path / "run"), *common)
    assert run.returncode == 0, run.stderr[-2000:]
    hil = _cli("hil", str(EXPERIMENT), "--transport", "socketcan", "--channel", "vcan0", "--lockstep",
               "--out", str(tmp_path / "hil"), *common)
    assert hil.returncode == 0, hil.stdout[-2000:] + hil.stderr[-2000:]
    a, b = read_session(tmp_path / "run" / "session.mcap"), read_session(tmp_path / "hil" / "session.mcap")
    for channel in ("/plant/state", "/sensors", "/reference", "/control", "/controller/diagnostics"):
        for name, values in a.channel(channel).items():
            other = b.channel(channel)[name]
            assert values.shape == other.shape and np.array_equal(values, other, equal_nan=values.dtype.kind == "f"), \
                f"{channel}.{name}"

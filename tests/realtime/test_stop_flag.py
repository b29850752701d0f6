"""A node's stop request survives a storm of signals whose handlers set it while its own thread
is setting it (afc_hil/realtime/stop_flag.py, docs/rig.md "Stopping a node"): the process goes
on and ends. (With a threading.Event in its place, ``_storm("event")``, the same storm killed
the child in each of three tries, its nested handlers overflowing; once they stop, one left
blocked on the Event's lock hangs it, as the rig node hung.)"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHILD = r"""
import signal, sys, threading, time
from afc_hil.realtime.stop_flag import StopFlag
flag = StopFlag() if sys.argv[1] == "flag" else threading.Event()
signal.signal(signal.SIGUSR1, lambda *_: flag.set())
print("ready", flush=True)
end = time.monotonic() + 1.5
while time.monotonic() < end:
    flag.set()  # the node's own set() as the signals land
    assert flag.is_set()
print("done", flush=True)
"""


def _storm(kind: str, signals: int = 3000) -> tuple[int | None, str]:
    """(the child's exit code, or None if it hung; its output) after ``signals`` SIGUSR1s."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen([sys.executable, "-c", CHILD, kind], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                             text=True, env=env)
    try:
        assert child.stdout.readline().strip() == "ready"
        for _ in range(signals):
            if child.poll() is not None:
                break
            os.kill(child.pid, signal.SIGUSR1)
            time.sleep(0.0002)
        out = child.communicate(timeout=15)[0]
        return child.returncode, out
    except subprocess.TimeoutExpired:
        return None, ""
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()


def test_a_flag_set_by_a_storm_of_handlers_lets_the_process_go_on_and_end():
    code, out = _storm("flag")
    assert code == 0 and out.strip() == "done"

"""For the tests that interrupt or kill a command: its process group read from /proc, waiting for
a condition, and a Ctrl-C as a terminal sends it (to the whole group), timed."""

from __future__ import annotations

import os
import signal
import subprocess
import time


def group(pgid: int) -> list[int]:
    """Live processes (zombies aside) of process group ``pgid``, from /proc."""
    found = []
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(int(entry))
    return found


def wait_until(condition, timeout_s: float) -> bool:
    """Poll ``condition()`` every 20 ms until it holds (True) or ``timeout_s`` passes (False)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def interrupt_group(proc: subprocess.Popen, timeout_s: float) -> tuple[str, float]:
    """SIGINT to ``proc``'s whole group (started with ``start_new_session``); its stderr and how
    long it took to exit (s). The group is SIGKILLed if it is still there after ``timeout_s``."""
    try:
        sent = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=timeout_s)
        return err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()

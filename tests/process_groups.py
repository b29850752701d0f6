"""For the tests that interrupt or kill a command: its process group and children read from /proc
and waiting for a condition (benchmarks/process_tree.py, shared with the benchmarks), and a
Ctrl-C as a terminal sends it (to the whole group), timed."""

from __future__ import annotations

import os
import signal
import subprocess
import time

from benchmarks.process_tree import children, ctrl_c_as_in_a_terminal, group, wait_until

__all__ = ["children", "ctrl_c_as_in_a_terminal", "group", "interrupt_group", "wait_until"]


def interrupt_group(proc: subprocess.Popen, timeout_s: float) -> tuple[str, float]:
    """SIGINT to ``proc``'s whole group (started with ``start_new_session``); its stderr and how
    long it took to exit (s). The group is SIGKILLed if it is still there after ``timeout_s``."""
    try:
        sent = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"still running {timeout_s:g} s after Ctrl-C; its stacks:\n{_stacks(proc)}") from None
        return err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _stacks(proc: subprocess.Popen) -> str:
    """The stuck command's stderr after SIGUSR2, on which ``afc-hil`` dumps every thread's stack
    (afc_hil/stacks.py, registered by afc_hil/cli.py): where it hangs."""
    os.kill(proc.pid, signal.SIGUSR2)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGKILL)
    _, err = proc.communicate()
    return err[-6000:] if err else "(nothing on stderr)"

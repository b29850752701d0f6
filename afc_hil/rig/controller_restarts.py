"""The controller restarts of an ``afc-hil hil`` run (``controller_restart``, docs/faults.md): the
parent kills the controller node and starts a new one, which rejoins the running rig.

* Real time: at ``t0 + start_s`` the controller process gets SIGKILL; ``down_s`` after the kill a
  new one is started with the same arguments. It sets itself up, asks to join (its boot-up) and
  takes the tick from the rig's Join (docs/rig.md, "Rejoining"); its start-up is part of the
  time the rig sits safe.
* Lockstep (no wall clock to kill by): controller instance i is started with
  ``--exit-at-tick`` = the i-th window's first tick and SIGKILLs itself on that tick's Sensors
  frame; the parent starts the next one as soon as it has died, and the rig waits for its
  boot-up at the window's end (:mod:`afc_hil.rig.restarts`).

Instance 0 writes ``nodes/controller.mcap`` (its log, ready and summary files beside), instance
i >= 1 ``nodes/controller.<i>.mcap`` and so on: a killed controller's session is kept, and the
merge (:mod:`afc_hil.rig.merge`) takes every one.
"""

from __future__ import annotations

import math
import signal
import subprocess
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from afc_hil.faults.spec import FaultSpec
from afc_hil.rig.restarts import DownWindow


def instance_name(i: int) -> str:
    """The files' name of controller instance ``i``: ``controller``, ``controller.1``, ..."""
    return "controller" if i == 0 else f"controller.{i}"


@dataclass
class RestartEvent:
    """One restart as it happened: when the kill went out and the new process was started
    (monotonic ns; None: not yet)."""

    spec: FaultSpec
    killed_ns: int | None = None
    started_ns: int | None = None


class ControllerRestarts:
    """Carries out the restarts of ``windows`` on the hil parent's child processes.

    Parameters
    ----------
    windows : sequence of DownWindow
        The run's controller restarts (:attr:`RestartPlan.controller`), in time order.
    lockstep : bool
        The controllers die at their exit tick themselves (else: killed by the wall clock).
    launch : callable
        ``launch(instance, exit_at_tick) -> Popen``: start controller instance ``i``.
    run_s : float
        The run's length (s): no new controller is started after its end.
    """

    def __init__(self, windows: Sequence[DownWindow], lockstep: bool,
                 launch: Callable[[int, int | None], subprocess.Popen], run_s: float) -> None:
        self.windows, self.lockstep, self.launch, self.run_s = tuple(windows), lockstep, launch, run_s
        self.events = [RestartEvent(w.spec) for w in self.windows]
        self.instance = 0
        self.t0_ns: int | None = None
        #: The controller processes that were killed (waited for).
        self.dead: list[subprocess.Popen] = []

    def exit_tick(self, instance: int) -> int | None:
        """Lockstep: the tick controller ``instance`` dies at (None: it runs to the end)."""
        return self.windows[instance].first if self.lockstep and instance < len(self.windows) else None

    def start(self, t0_ns: int) -> None:
        """The run's start time (monotonic ns): the kills are timed from it."""
        self.t0_ns = t0_ns

    def poll(self, procs: dict[str, subprocess.Popen]) -> None:
        """Kill or start a controller when one is due (``procs["controller"]`` is the current one;
        it is absent while the controller is down)."""
        if self.instance >= len(self.windows) or self.t0_ns is None:
            return
        event, window = self.events[self.instance], self.windows[self.instance]
        now = time.monotonic_ns()
        if self.lockstep:
            proc = procs.get("controller")
            if proc is not None and proc.poll() == -signal.SIGKILL:
                event.killed_ns = now
                self._buried(procs)
                self._start_next(procs, event)
            return
        if event.killed_ns is None:
            if now >= self.t0_ns + int(window.spec.start_s * 1e9) and "controller" in procs:
                procs["controller"].kill()
                event.killed_ns = time.monotonic_ns()
                self._buried(procs)
        elif now >= event.killed_ns + int(window.spec.params["down_s"] * 1e9):
            if (now - self.t0_ns) / 1e9 < self.run_s:
                self._start_next(procs, event)
            else:
                self.instance = len(self.windows)  # the run is over: no one to start

    def pending(self, procs: dict[str, subprocess.Popen]) -> bool:
        """The controller is down and a new one is still to be started (the parent waits for it)."""
        return "controller" not in procs and self.instance < len(self.windows)

    def planned(self, side: str, proc: subprocess.Popen) -> bool:
        """``proc`` died by a lockstep restart's own kill (not yet taken out by :meth:`poll`)."""
        return (side == "controller" and self.lockstep and self.instance < len(self.windows)
                and proc.returncode == -signal.SIGKILL)

    def next_due_s(self) -> float:
        """Seconds until the next kill or start (real time; inf: none due)."""
        if self.lockstep or self.instance >= len(self.windows) or self.t0_ns is None:
            return math.inf
        event, window = self.events[self.instance], self.windows[self.instance]
        due = (self.t0_ns + window.spec.start_s * 1e9 if event.killed_ns is None
               else event.killed_ns + window.spec.params["down_s"] * 1e9)
        return max(0.0, (due - time.monotonic_ns()) / 1e9)

    def _buried(self, procs: dict[str, subprocess.Popen]) -> None:
        proc = procs.pop("controller")
        proc.wait()
        self.dead.append(proc)

    def _start_next(self, procs: dict[str, subprocess.Popen], event: RestartEvent) -> None:
        self.instance += 1
        event.started_ns = time.monotonic_ns()
        procs["controller"] = self.launch(self.instance, self.exit_tick(self.instance))

    def summary(self) -> list[dict]:
        """Each restart as it happened: real time, the kill's and the new start's times from the
        run's start (s; None: not reached); lockstep, its window's ticks (the kill is the
        controller's own at ``killed_tick``, the new one answers from ``started_tick``)."""
        out = []
        for e, w in zip(self.events, self.windows):
            row = {"fault": e.spec.label(), "start_s": e.spec.start_s, "down_s": e.spec.params["down_s"]}
            if self.lockstep:
                row.update(killed_tick=w.first if e.killed_ns is not None else None,
                           started_tick=w.end if e.started_ns is not None else None)
            else:
                row.update(killed_s=self._since_t0(e.killed_ns), started_s=self._since_t0(e.started_ns))
            out.append(row)
        return out

    def _since_t0(self, ns: int | None) -> float | None:
        return None if ns is None or self.t0_ns is None else round((ns - self.t0_ns) / 1e9, 6)

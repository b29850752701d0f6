"""The process faults of a run (docs/faults.md, "Process") as tick windows, and what the rig does
in them.

A process fault is down over the ticks ``first <= k < end`` with ``first`` the first tick at or
after ``start_s`` and ``end`` the first at or after ``start_s + down_s`` (the ``/faults``
channel's start and end ticks, :func:`afc_hil.faults.record.first_tick`).

* ``rig_restart``: the rig node's electronics are down over the window (:class:`RigReboot`):
  no frames go out and none are taken, the actuator gets the safe command (the amplifier is
  off), the plant steps on. At ``end`` the interface is back as at power-on: a fresh codec
  (:meth:`~afc_hil.rig.can_link.CanRigLink.power_cycle`), the watchdog unarmed, the encoders'
  counters restarted (``encoder_counts = "lost"``), and a Join with the calibration.
* ``controller_restart``: ``afc-hil hil`` kills and restarts the controller
  (:mod:`afc_hil.rig.controller_restarts`); in real time the rig does nothing special (the
  watchdog and the Join do it all). In lockstep the rig does not wait for commands inside the
  window (the controller is down by definition: a command that comes is dropped) and at
  ``end`` waits for the new controller's boot-up before it sends that tick's frames, so the new
  controller answers tick ``end``: the same ticks in every lockstep run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from afc_hil.faults.kinds import FaultError
from afc_hil.faults.record import first_tick
from afc_hil.faults.spec import FaultSpec


@dataclass(frozen=True)
class DownWindow:
    """A node down over ticks ``first <= k < end`` (``spec`` the fault)."""

    first: int
    end: int
    spec: FaultSpec

    def __contains__(self, k: int) -> bool:
        return self.first <= k < self.end

    @property
    def counts_lost(self) -> bool:
        """A rig restart whose encoders' counters restart at zero (``encoder_counts = "lost"``)."""
        return self.spec.params.get("encoder_counts", "lost") == "lost"


@dataclass(frozen=True)
class RestartPlan:
    """The run's process faults as tick windows: the rig's reboots and the controller's restarts."""

    rig: tuple[DownWindow, ...] = ()
    controller: tuple[DownWindow, ...] = ()

    @classmethod
    def of(cls, faults: Sequence[FaultSpec], period_s: float) -> "RestartPlan":
        """The windows of ``faults``' process faults, in time order; overlapping windows of one node
        are an error (one line naming both)."""
        windows: dict[str, list[DownWindow]] = {"rig_restart": [], "controller_restart": []}
        for f in faults:
            if f.kind in windows:
                first = int(first_tick(f.start_s, period_s))
                windows[f.kind].append(DownWindow(first, max(int(first_tick(f.end_s, period_s)), first + 1), f))
        for found in windows.values():
            found.sort(key=lambda w: w.first)
            for a, b in zip(found, found[1:]):
                if b.first < a.end:
                    raise FaultError(f"{a.spec.label()} at {a.spec.start_s:g} s and {b.spec.label()} at "
                                     f"{b.spec.start_s:g} s overlap: the node is down already")
        return cls(tuple(windows["rig_restart"]), tuple(windows["controller_restart"]))

    def rig_down(self, k: int) -> DownWindow | None:
        """The rig reboot tick ``k`` is in, or None."""
        return next((w for w in self.rig if k in w), None)

    def rig_back(self, k: int) -> DownWindow | None:
        """The rig reboot that ends at tick ``k`` (its interface is back), or None."""
        return next((w for w in self.rig if w.end == k), None)

    def controller_down(self, k: int) -> bool:
        """Tick ``k`` is in a controller restart's window."""
        return any(k in w for w in self.controller)

    def controller_back(self, k: int) -> bool:
        """A controller restart's window ends at tick ``k`` (its new controller joins there)."""
        return any(w.end == k for w in self.controller)

    def exit_ticks(self) -> tuple[int, ...]:
        """The ticks the controllers die at, one per restart (lockstep: instance i dies at the
        i-th, the last instance runs to the end)."""
        return tuple(w.first for w in self.controller)



def check_plan(plan: RestartPlan, n_ticks: int, period_s: float, *, lockstep: bool, power_cycles: bool,
               frame_timeout_s: float) -> None:
    """What a run's restarts need, each refused in one line (FaultError):

    * a controller restart must end before the run does (the new controller joins after it);
    * a rig restart needs a link that power cycles (the CAN links; ``power_cycles``), and in
      real time must be shorter than the controller node's ``frame_timeout_s`` (the controller
      ends after that long without a Sensors frame, taking the rig for stopped).
    """
    for w in plan.controller:
        if w.end >= n_ticks:
            raise FaultError(f"{w.spec.label()}: down from {w.spec.start_s:g} s for {w.spec.params['down_s']:g} s "
                             f"reaches the run's end ({n_ticks * period_s:g} s): the new controller could not rejoin")
    for w in plan.rig:
        if not power_cycles:
            raise FaultError(f"{w.spec.label()} needs a CAN link (its Join re-sends the calibration); "
                             "the Modbus link does not restart")
        if not lockstep and w.spec.params["down_s"] >= frame_timeout_s:
            raise FaultError(f"{w.spec.label()}: down_s = {w.spec.params['down_s']:g} s must be < "
                             f"{frame_timeout_s:g} s, after which the controller node takes the rig for stopped")

"""Process faults (rig only): a node of the run goes down for ``down_s`` and comes back.

* ``controller_restart`` (target ``controller``): ``afc-hil hil`` SIGKILLs the controller node at
  ``start_s`` and starts a new one ``down_s`` later, which rejoins the running rig (the Join of
  docs/rig.md); in lockstep the node dies on tick ``start_s``'s Sensors frame and the rig waits
  for the new one's join at tick ``start_s + down_s``;
* ``rig_restart`` (target ``rig``): the rig's electronics reboot for ``down_s`` while the plant
  goes on moving: no frames, the amplifier off, then the interface comes back as at power-on
  (fresh link and alive counters, the watchdog unarmed, a Join with the calibration); with
  ``encoder_counts = "lost"`` the quadrature counters restart at zero where the discs stand.

The window of a process fault is its down time: ``duration_s`` is ``down_s`` (give one or the
other, or both equal). The node that acts is the rig (:mod:`afc_hil.rig.restarts`) and, for the
controller, the ``afc-hil hil`` parent (:mod:`afc_hil.rig.controller_restarts`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from afc_hil.faults.kinds import register_fault

#: What an incremental encoder's counter does over a rig restart (``rig_restart``'s
#: ``encoder_counts``): ``lost`` (a quadrature counter is a register of the rig's electronics:
#: it restarts at zero) or ``kept`` (a counter with its own supply, or absolute encoders).
ENCODER_COUNTS = ("lost", "kept")


@dataclass
class ProcessFault:
    """What both kinds have: how long the node is down.

    Parameters
    ----------
    down_s : float
        From the kill (the reboot's start) to the new process's start (the electronics back), s;
        0.5 [proposed].
    """

    #: The one target of the kind (a node's name).
    target = ""

    down_s: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 < self.down_s < math.inf:
            raise ValueError(f"down_s must be > 0 s and finite, got {self.down_s}")

    @classmethod
    def check_target(cls, target: str) -> str | None:
        """None if ``target`` is this kind's node, else what is wrong."""
        return None if target == cls.target else f"target must be {cls.target!r}, got {target!r}"


@register_fault("controller_restart", family="process", strength="down_s")
@dataclass
class ControllerRestart(ProcessFault):
    """The controller node killed (SIGKILL) at ``start_s`` and a new one started ``down_s`` later."""

    target = "controller"


@register_fault("rig_restart", family="process", strength="down_s")
@dataclass
class RigRestart(ProcessFault):
    """The rig's electronics reboot for ``down_s`` from ``start_s``; the plant keeps moving.

    Parameters
    ----------
    encoder_counts : str
        ``lost`` [proposed]: the encoders' quadrature counters restart at zero when the rig is
        back, and the rig reports its power-on start value there again (so a pendulum upright
        at the reboot reads as hanging); ``kept``: they count on through the reboot.
    """

    target = "rig"

    encoder_counts: str = "lost"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.encoder_counts not in ENCODER_COUNTS:
            raise ValueError(f"encoder_counts must be one of {', '.join(ENCODER_COUNTS)}, got {self.encoder_counts!r}")

"""The rig's modes: the values of the ``Status`` frame's ``mode`` signal (and of the ``mode``
field of a rig session's ``/rig/actuator`` channel), in one place for the rig that sets them
and the review that reads them (:mod:`afc_hil.review.fault_metrics`).

* ``MODE_RUN`` 0: commands applied; ``MODE_SAFE`` 1: the watchdog tripped, amplifier off;
  ``MODE_HALTED`` 2; ``MODE_WAITING`` 3: safe until the controller's first command arms the
  watchdog;
* ``MODE_REBOOTING`` 4: the rig's electronics rebooting (a ``rig_restart``): in the rig's
  session only, never in a Status frame (a rebooting rig sends nothing).
"""

MODE_RUN, MODE_SAFE, MODE_HALTED, MODE_WAITING = 0, 1, 2, 3
MODE_REBOOTING = 4

__all__ = ["MODE_HALTED", "MODE_REBOOTING", "MODE_RUN", "MODE_SAFE", "MODE_WAITING"]

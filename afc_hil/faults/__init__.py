"""Fault injection: faults as scenario events of a run (docs/faults.md).

* :mod:`.spec`: :class:`FaultSpec` (kind, target, window, parameters) from ``[[faults]]`` or
  ``--fault KIND:TARGET:key=value,...``;
* :mod:`.kinds`: the registry :data:`FAULTS` (one registration per kind);
* :mod:`.sensor`, :mod:`.actuator`: instrument stages spliced into the chains (:mod:`.splice`);
* :mod:`.bus`: a python-can bus wrapper that drops, delays, duplicates, reorders, corrupts
  frames, babbles or goes silent;
* :mod:`.process`: a node restarted (the controller killed and started anew; the rig's
  electronics rebooted), acted on by the rig node and ``afc-hil hil``;
* :mod:`.record`: the ``/faults`` channel of a session.

Importing the package registers every kind.
"""

from afc_hil.faults import actuator, bus, process, sensor  # noqa: F401 (registers the kinds)
from afc_hil.faults.kinds import FAULTS, FaultError
from afc_hil.faults.spec import FaultSpec, make_fault, parse_fault_option, parse_fault_tables

__all__ = ["FAULTS", "FaultError", "FaultSpec", "make_fault", "parse_fault_option", "parse_fault_tables"]

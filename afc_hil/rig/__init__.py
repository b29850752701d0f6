"""The hardware-in-the-loop half: the rig side of the tick and the controller side in their own
processes, joined by a link (CAN frames through python-can, or Modbus TCP for the tank), paced
by the wall clock or in lockstep (docs/rig.md)."""

"""The controller's side in a process of its own, fed through a pipe with plain tuples only
(the lockstep property the rig issue relies on: the bus carries values, not objects)."""

from __future__ import annotations

from afc_hil.loop.controller_side import ControllerSide
from afc_hil.loop.messages import Measurement

from tick_wiring import LOOPS


def serve_controller(conn, loop_name: str, duration: float) -> None:
    """Build the loop ``loop_name`` afresh here, keep only its controller side, and answer each
    measurement ``(k, readings, calibration)`` with ``(k, command, record)`` until None."""
    side = ControllerSide.of(LOOPS[loop_name](duration))
    side.reset()
    while (message := conn.recv()) is not None:
        command, record = side.receive(Measurement(*message))
        conn.send((command.k, command.value, record))
    conn.close()

"""Faults on the rig node: the bus faults of the run wrapped around the rig's CAN bus.

The rig node builds its loop from the experiment file (its ``[[faults]]``: sensor and actuator
stages are in its chains already), and :func:`arm_rig_link` reads the same file's bus faults
from the session metadata (``experiment_toml``) and wraps the link's bus in a
:class:`~afc_hil.faults.bus.FaultyBus`. With no bus faults the link is untouched. The same
metadata's process faults are the rig node's own tick windows (:mod:`afc_hil.rig.restarts`).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping

from afc_hil.faults.bus import wrap_bus
from afc_hil.faults.kinds import FaultError
from afc_hil.faults.spec import FaultSpec, parse_fault_tables


def faults_of_metadata(meta: Mapping[str, str]) -> tuple[FaultSpec, ...]:
    """The ``[[faults]]`` of the experiment file the metadata holds (none: ())."""
    text = meta.get("experiment_toml", "")
    data = tomllib.loads(text) if text else {}
    return parse_fault_tables(data["faults"]) if "faults" in data else ()


def arm_rig_link(link, meta: Mapping[str, str], period_s: float):
    """``link`` with its bus wrapped for the run's bus faults (a CAN link; others refuse them)."""
    faults = [f for f in faults_of_metadata(meta) if f.family == "bus"]
    if not faults:
        return link
    if not hasattr(link, "codec") or not hasattr(link, "bus"):
        raise FaultError(f"bus fault(s) {', '.join(f.label() for f in faults)} need a CAN link, not {type(link).__name__}")
    link.bus = wrap_bus(link.bus, faults, period_s, link.codec.database)
    return link


def experiment_copy_text(text: str, faults) -> str:
    """An experiment file's ``text`` with ``faults`` appended as ``[[faults]]`` tables (what the
    nodes load when the faults came from ``--fault``)."""
    from afc_hil.faults.spec import toml_tables

    return text + "\n" + toml_tables(faults)


def lockstep_losses(link):
    """For a lockstep rig behind a :class:`~afc_hil.faults.bus.FaultyBus`: a callable giving how
    many command frames the bus has lost so far (swallowed by a fault, or rejected by the codec:
    a corrupted frame, the first after a gap). The rig node takes a change during its wait as
    "no command this tick" instead of waiting for one that cannot come. None without bus faults
    (the node then waits as it always did)."""
    from afc_hil.faults.bus import FaultyBus

    bus = getattr(link, "bus", None)
    if not isinstance(bus, FaultyBus):
        return None
    command_id = link.codec.database.get_message_by_name("Command").frame_id

    def losses() -> int:  # within one tick (the node takes the tick's frames at its end)
        rejected = sum(1 for f in link.frames if f[1] == "rx" and f[2] == command_id and f[4].startswith("rejected"))
        return bus.swallowed + rejected

    return losses

"""The transport registry: a name -> a factory that opens a python-can bus for a role."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import can

from afc_hil.registry import Registry

ROLES = ("rig", "controller")


@dataclass(frozen=True)
class BusConfig:
    """How a node opens its bus.

    Parameters
    ----------
    channel : str or None
        Transport-specific: the virtual bus's name, the SocketCAN interface, the slcan
        serial device (controller; for the rig, an optional symlink to create for the
        pty), the hub's ``ws://127.0.0.1:PORT/`` URL. None = the transport's default.
    bitrate : int
        CAN bit rate (bit/s): what the slcan host sets, and the bus-timing rate.
    bus_timing : bool
        Wrap the bus in :class:`~afc_hil.can.transports.timing.TimedBus` (frames delayed
        by their transmission time and sent in identifier priority order).
    """

    channel: str | None = None
    bitrate: int = 500_000
    bus_timing: bool = False


TransportFactory = Callable[[str, BusConfig], can.BusABC]

TRANSPORTS: Registry[TransportFactory] = Registry("CAN transport")


def check_role(role: str) -> str:
    """Return ``role`` if it is ``"rig"`` or ``"controller"``, else raise naming it."""
    if role not in ROLES:
        raise ValueError(f"unknown CAN node role {role!r} (known: {', '.join(ROLES)})")
    return role

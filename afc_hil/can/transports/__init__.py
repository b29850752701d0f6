"""CAN transports chosen by name: ``TRANSPORTS.get(name)(role, BusConfig(...))`` or :func:`open_bus`.

Registered: ``slcan`` (emulated USB-CAN adapter on a pty), ``virtual`` (python-can's
in-process bus), ``socketcan`` (kernel CAN, e.g. ``vcan0``), ``remote`` (a
python-can-remote hub on 127.0.0.1 for more than two nodes).
"""

from __future__ import annotations

import can

import pkgutil
from importlib import import_module

from afc_hil.can.transports.base import ROLES, TRANSPORTS, BusConfig, check_role
from afc_hil.can.transports.remote import RemoteHub
from afc_hil.can.transports.slcan_adapter import SlcanPtyAdapter
from afc_hil.can.transports.timing import TimedBus

for _info in pkgutil.iter_modules(__path__):  # each module registers its transports (no list names them)
    import_module(f"{__name__}.{_info.name}")

__all__ = [
    "ROLES", "TRANSPORTS", "BusConfig", "RemoteHub", "SlcanPtyAdapter", "TimedBus",
    "check_role", "open_bus",
]


def open_bus(transport: str, role: str, config: BusConfig | None = None) -> can.BusABC:
    """Open ``role``'s bus on the registered ``transport``, wrapped in :class:`TimedBus`
    when ``config.bus_timing`` is set.

    Parameters
    ----------
    transport : str
        A name in :data:`TRANSPORTS` (``slcan``, ``virtual``, ``socketcan``, ``remote``).
    role : str
        ``"rig"`` or ``"controller"``.
    config : BusConfig or None
        Channel, bit rate and bus timing; None = the transport's defaults.
    """
    config = config or BusConfig()
    bus = TRANSPORTS.get(transport)(role, config)
    return TimedBus(bus, config.bitrate) if config.bus_timing else bus

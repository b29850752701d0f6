"""The ``virtual`` transport: python-can's in-process bus (both roles in one process)."""

from __future__ import annotations

import can

from afc_hil.can.transports.base import TRANSPORTS, BusConfig, check_role

DEFAULT_VIRTUAL_CHANNEL = "afc-hil"


@TRANSPORTS.register("virtual")
def open_virtual(role: str, config: BusConfig) -> can.BusABC:
    """A python-can virtual bus on ``config.channel`` (default ``"afc-hil"``); nodes on the
    same channel name in one process see each other's frames, not their own."""
    check_role(role)
    return can.Bus(interface="virtual", channel=config.channel or DEFAULT_VIRTUAL_CHANNEL)

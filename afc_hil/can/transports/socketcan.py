"""The ``socketcan`` transport: python-can's SocketCAN on a kernel CAN interface.

Needs a kernel with CAN (``modprobe vcan can_raw; ip link add dev vcan0 type vcan;
ip link set up vcan0``); not testable on machines without it.
"""

from __future__ import annotations

import can

from afc_hil.can.transports.base import TRANSPORTS, BusConfig, check_role

DEFAULT_SOCKETCAN_CHANNEL = "vcan0"


@TRANSPORTS.register("socketcan")
def open_socketcan(role: str, config: BusConfig) -> can.BusABC:
    """python-can's ``socketcan`` interface on ``config.channel`` (default ``vcan0``)."""
    check_role(role)
    return can.Bus(interface="socketcan", channel=config.channel or DEFAULT_SOCKETCAN_CHANNEL)

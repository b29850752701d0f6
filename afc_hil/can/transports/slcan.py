"""The ``slcan`` transport: the rig is an emulated USB-CAN adapter on a pty, the controller its host."""

from __future__ import annotations

import can

from afc_hil.can.transports.base import TRANSPORTS, BusConfig, check_role
from afc_hil.can.transports.slcan_adapter import SlcanPtyAdapter


@TRANSPORTS.register("slcan")
def open_slcan(role: str, config: BusConfig) -> can.BusABC:
    """Rig: a new :class:`SlcanPtyAdapter` (``config.channel``, if given, becomes a symlink to
    its slave). Controller: python-can's ``slcan`` interface on ``config.channel`` (the
    slave path or that symlink) at ``config.bitrate``.
    """
    if check_role(role) == "rig":
        return SlcanPtyAdapter(link=config.channel)
    if not config.channel:
        raise ValueError("slcan controller needs channel = the rig adapter's pty path (or its symlink)")
    return can.Bus(
        interface="slcan", channel=config.channel, bitrate=config.bitrate, sleep_after_open=0
    )

"""An emulated USB-CAN adapter speaking the slcan (Lawicel) protocol on a pseudo-terminal.

The rig opens it as its CAN bus; the controller opens the pty's slave path with
python-can's own ``slcan`` interface, exactly as it would open ``/dev/ttyACM0`` of a
real adapter. Host -> adapter lines end in CR; the adapter answers CR for success and
BEL (0x07) for an error, as the protocol defines:

======  =============================================  ======================
line    meaning                                        answer
======  =============================================  ======================
S0..S8  bit rate 10k..1M (channel closed only)         CR / BEL
sXXYY   BTR0/BTR1 bit timing (channel closed only)     CR / BEL
O, L    open the channel (normal / listen-only)        CR / BEL if open
C       close the channel                              CR / BEL if closed
V, v    hardware+software / software version          ``V1013`` / ``v1013``
N       serial number                                  ``NAFC1``
F       status flags                                   ``F00``
Z0, Z1  time stamps off / on (ms, 4 hex digits)        CR
M, m    acceptance code / mask (accepted, not applied) CR
tiiiL   standard data frame (+ 2L hex digits)          ``z`` + CR
Tiiii   extended data frame (8 hex id digits)          ``Z`` + CR
r, R    standard / extended remote frame               ``z`` / ``Z`` + CR
(empty) no-op                                          CR
======  =============================================  ======================

Frames from the bus (this adapter's :meth:`send`) go to the host as the same ``t``/
``T``/``r``/``R`` lines, only while the channel is open; otherwise they are dropped and
counted in ``tx_dropped``, as is a frame the host does not read fast enough (the pty
buffer full): the rig's real-time loop never blocks on a slow host. Closing the channel
(``C``) discards what the host has not read yet: a host that went away without closing it
(a killed controller) leaves frames behind, and the next host to open the pty closes the
channel first (python-can's slcan does), so it starts with the bus as it is now, not with
seconds of stale frames.
"""

from __future__ import annotations

import os
import select
import termios
import threading
import time
import tty
from collections import deque

import can

CR = b"\r"
BEL = b"\a"
SLCAN_BITRATES = {
    "0": 10_000, "1": 20_000, "2": 50_000, "3": 100_000, "4": 125_000,
    "5": 250_000, "6": 500_000, "7": 750_000, "8": 1_000_000,
}
"""The ``S<n>`` bit rate codes of the slcan protocol."""
MAX_PENDING_OUT = 64 * 1024
"""Bytes waiting for the host beyond which frames are dropped."""


class SlcanPtyAdapter(can.BusABC):
    """The adapter side of an slcan link on a new pseudo-terminal (raw mode).

    Parameters
    ----------
    link : str or None
        If given, a symlink created at this path to the pty's slave (removed at shutdown),
        so that another process can open it by a known name.
    **kwargs
        Passed to :class:`can.BusABC` (e.g. ``can_filters``).

    Attributes
    ----------
    slave_path : str
        The device the host opens (``/dev/pts/N``).
    is_open, listen_only : bool
        Channel state as the host set it.
    bitrate : int or None
        The bit rate the host set with ``S<n>``.
    tx_dropped : int
        Frames not delivered to the host (channel closed or host not reading).
    """

    def __init__(self, link: str | None = None, **kwargs) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.slave_path = os.ttyname(self._slave)
        self._link = link
        if link is not None:
            os.symlink(self.slave_path, link)
        self._in = bytearray()
        self._out = bytearray()
        self._out_lock = threading.Lock()
        self._frames: deque[can.Message] = deque()
        self.is_open = False
        self.listen_only = False
        self.bitrate: int | None = None
        self.timestamps = False
        self.tx_dropped = 0
        self._commands = {
            "S": self._cmd_bitrate, "s": self._cmd_btr, "O": self._cmd_open, "L": self._cmd_listen,
            "C": self._cmd_close, "V": self._cmd_version, "v": self._cmd_version,
            "N": self._cmd_serial, "F": self._cmd_flags, "Z": self._cmd_timestamps,
            "M": self._cmd_accept, "m": self._cmd_accept,
            "t": self._cmd_frame, "T": self._cmd_frame, "r": self._cmd_frame, "R": self._cmd_frame,
        }
        super().__init__(channel=self.slave_path, **kwargs)
        self.channel_info = f"emulated slcan adapter on {self.slave_path}"

    # --- host -> adapter ---------------------------------------------------------
    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._frames:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            writers = [self._master] if self._out else []
            readable, writable, _ = select.select([self._master], writers, [], wait)
            if writable:
                self._flush_out()
            if readable:
                self._read_host()
            elif not writable:
                return None, False
        return self._frames.popleft(), False

    def wait_open(self, timeout: float) -> None:
        """Answer the host's commands until it opens the channel; TimeoutError if it does not."""
        deadline = time.monotonic() + timeout
        while not self.is_open:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"slcan host did not open the channel on {self.slave_path} in {timeout} s")
            if select.select([self._master], [], [], left)[0]:
                self._read_host()

    def _read_host(self) -> None:
        try:
            self._in += os.read(self._master, 4096)
        except OSError:  # nothing to read (EAGAIN), or no host on the slave (EIO)
            return
        *lines, rest = self._in.split(CR)
        self._in = bytearray(rest)
        for line in lines:
            self._reply(self._handle(line.replace(b"\n", b"").decode("ascii", "replace")))

    def _handle(self, line: str) -> bytes:
        if not line:
            return CR
        command = self._commands.get(line[0])
        return BEL if command is None else command(line)

    def _cmd_bitrate(self, line: str) -> bytes:
        rate = SLCAN_BITRATES.get(line[1:])
        if rate is None or self.is_open:
            return BEL
        self.bitrate = rate
        return CR

    def _cmd_btr(self, line: str) -> bytes:
        valid = len(line) == 5 and all(c in "0123456789abcdefABCDEF" for c in line[1:])
        return CR if valid and not self.is_open else BEL

    def _cmd_open(self, line: str, listen_only: bool = False) -> bytes:
        if self.is_open or len(line) != 1:
            return BEL
        self.is_open, self.listen_only = True, listen_only
        return CR

    def _cmd_listen(self, line: str) -> bytes:
        return self._cmd_open(line, listen_only=True)

    def _cmd_close(self, line: str) -> bytes:
        if not self.is_open:
            return BEL
        self.is_open = self.listen_only = False
        self._discard_unread()
        return CR

    def _discard_unread(self) -> None:
        """Drop the frames queued for the host and those in the pty it has not read."""
        with self._out_lock:
            self._out.clear()
        termios.tcflush(self._slave, termios.TCIFLUSH)

    def _cmd_version(self, line: str) -> bytes:
        return f"{line[0]}1013".encode() + CR

    def _cmd_serial(self, line: str) -> bytes:
        return b"NAFC1" + CR

    def _cmd_flags(self, line: str) -> bytes:
        return b"F00" + CR if self.is_open else BEL

    def _cmd_timestamps(self, line: str) -> bytes:
        if line[1:] not in ("0", "1") or self.is_open:
            return BEL
        self.timestamps = line[1:] == "1"
        return CR

    def _cmd_accept(self, line: str) -> bytes:
        return CR if len(line) == 9 and not self.is_open else BEL

    def _cmd_frame(self, line: str) -> bytes:
        msg = parse_frame_line(line)
        if msg is None or not self.is_open or self.listen_only:
            return BEL
        self._frames.append(msg)
        return (b"Z" if msg.is_extended_id else b"z") + CR

    # --- adapter -> host ---------------------------------------------------------
    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Forward a frame from the bus to the host (dropped and counted if it cannot take it)."""
        line = format_frame_line(msg)
        if self.timestamps:
            line += f"{int(time.time() * 1000) % 60000:04X}"
        if not (self.is_open and self._reply(line.encode("ascii") + CR)):
            self.tx_dropped += 1

    def _reply(self, data: bytes) -> bool:
        """Queue ``data`` for the host and write what the pty takes; False if it was dropped."""
        with self._out_lock:
            if len(self._out) + len(data) > MAX_PENDING_OUT:
                return False
            self._out += data
        self._flush_out()
        return True

    def _flush_out(self) -> None:
        with self._out_lock:
            try:
                written = os.write(self._master, self._out)
            except (BlockingIOError, InterruptedError):
                return
            del self._out[:written]

    def fileno(self) -> int:
        return self._master

    def shutdown(self) -> None:
        super().shutdown()
        for fd in (self._master, self._slave):
            os.close(fd)
        if self._link is not None and os.path.islink(self._link):
            os.unlink(self._link)


def parse_frame_line(line: str) -> can.Message | None:
    """The frame of an slcan ``t``/``T``/``r``/``R`` line, or None if the line is malformed."""
    extended = line[0] in "TR"
    remote = line[0] in "rR"
    id_digits = 8 if extended else 3
    try:
        frame_id = int(line[1 : 1 + id_digits], 16)
        dlc = int(line[1 + id_digits], 10)
        hex_data = line[2 + id_digits :]
        data = b"" if remote else bytes.fromhex(hex_data)
    except (ValueError, IndexError):
        return None
    if dlc > 8 or frame_id >= (1 << (29 if extended else 11)):
        return None
    if (remote and hex_data) or (not remote and len(data) != dlc) or len(line) < 2 + id_digits:
        return None
    return can.Message(
        arbitration_id=frame_id, is_extended_id=extended, is_remote_frame=remote,
        dlc=dlc, data=data, timestamp=time.time(),
    )


def format_frame_line(msg: can.Message) -> str:
    """The slcan line of a classical frame, without the CR."""
    if msg.is_fd or msg.is_error_frame:
        raise ValueError(f"slcan adapter carries classical data/remote frames only, not {msg!r}")
    kind = ("R" if msg.is_extended_id else "r") if msg.is_remote_frame else ("T" if msg.is_extended_id else "t")
    frame_id = f"{msg.arbitration_id:08X}" if msg.is_extended_id else f"{msg.arbitration_id:03X}"
    data = "" if msg.is_remote_frame else msg.data.hex().upper()
    return f"{kind}{frame_id}{msg.dlc:d}{data}"

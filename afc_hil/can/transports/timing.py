"""Optional bus timing: frames take their transmission time and win arbitration by id.

A classical CAN frame on the wire is SOF, the arbitration and control fields, the data
and the 15-bit CRC (all bit-stuffed: after five equal bits the transmitter inserts one
opposite bit, which counts toward the next run), then the unstuffed CRC delimiter,
ACK slot and delimiter, 7 bits end of frame and 3 bits intermission:

.. math:: n = n_\\text{stuffed}(\\text{SOF} \\ldots \\text{CRC}) + 1 + 2 + 7 + 3,
          \\qquad t_\\text{tx} = n / f_\\text{bit}

:class:`TimedBus` wraps a node's bus: ``send`` queues the frame (as a controller's
transmit mailboxes do) and a transmitter thread, each time the bus falls idle, takes
the waiting frame that wins arbitration (lowest identifier first), holds it for
``t_tx`` and then hands it to the wrapped bus. Each node arbitrates its own frames;
frames of different nodes do not delay each other (each wrapper models its own
view of the bus).
"""

from __future__ import annotations

import heapq
import itertools
import threading
import time

import can

CAN_CRC15_POLY = 0x4599
UNSTUFFED_TAIL_BITS = 1 + 2 + 7 + 3
"""CRC delimiter, ACK slot + delimiter, end of frame, intermission."""


def frame_field_bits(msg: can.Message) -> list[int]:
    """The frame's bits from SOF to the end of the data field, before stuffing (0 = dominant)."""
    rtr = int(msg.is_remote_frame)
    if msg.is_extended_id:
        base, ext = msg.arbitration_id >> 18, msg.arbitration_id & 0x3FFFF
        head = [0, *_bits(base, 11), 1, 1, *_bits(ext, 18), rtr, 0, 0]
    else:
        head = [0, *_bits(msg.arbitration_id, 11), rtr, 0, 0]
    head += _bits(msg.dlc, 4)
    if not msg.is_remote_frame:
        for byte in msg.data:
            head += _bits(byte, 8)
    return head


def _bits(value: int, width: int) -> list[int]:
    return [(value >> i) & 1 for i in range(width - 1, -1, -1)]


def can_crc15(bits: list[int]) -> int:
    """CAN's CRC-15 (polynomial 0x4599, initial 0) of a bit sequence."""
    crc = 0
    for bit in bits:
        feedback = bit ^ (crc >> 14)
        crc = (crc << 1) & 0x7FFF
        if feedback:
            crc ^= CAN_CRC15_POLY
    return crc


def stuff_bit_count(bits: list[int]) -> int:
    """How many stuff bits a transmitter inserts into ``bits`` (one after 5 equal bits)."""
    count, run, last = 0, 0, None
    for bit in bits:
        run = run + 1 if bit == last else 1
        last = bit
        if run == 5:
            count += 1
            last, run = 1 - bit, 1  # the stuff bit starts the next run
    return count


def frame_bit_count(msg: can.Message) -> int:
    """Bits a classical frame takes on the bus, stuff bits and intermission included."""
    if msg.is_fd:
        raise ValueError("bus timing models classical CAN frames only, not CAN FD")
    bits = frame_field_bits(msg)
    bits += _bits(can_crc15(bits), 15)
    return len(bits) + stuff_bit_count(bits) + UNSTUFFED_TAIL_BITS


def transmission_time(msg: can.Message, bitrate: float) -> float:
    """Seconds ``msg`` occupies a bus at ``bitrate`` bit/s: ``frame_bit_count / bitrate``."""
    return frame_bit_count(msg) / bitrate


def arbitration_key(msg: can.Message) -> tuple[int, ...]:
    """Sort key under which the frame that wins CAN arbitration comes first.

    The 11 base id bits decide; on a tie a standard data frame beats a standard remote
    frame (RTR), which beats an extended frame (SRR = 1 then IDE = 1).
    """
    if msg.is_extended_id:
        return (msg.arbitration_id >> 18, 1, 1, msg.arbitration_id & 0x3FFFF, int(msg.is_remote_frame))
    return (msg.arbitration_id, int(msg.is_remote_frame), 0, 0, 0)


class TimedBus(can.BusABC):
    """A bus wrapper that delays sent frames by their transmission time, in priority order.

    Parameters
    ----------
    bus : can.BusABC
        The wrapped bus; received frames pass through unchanged. Shut down with this one.
    bitrate : float
        Bit rate of the modelled bus (bit/s), default 500 kbit/s.

    Attributes
    ----------
    busy_until : float
        ``time.monotonic()`` at which the frame in transmission ends.
    """

    def __init__(self, bus: can.BusABC, bitrate: float = 500_000, **kwargs) -> None:
        if bitrate <= 0:
            raise ValueError(f"bus timing bitrate must be positive, got {bitrate}")
        self.bus = bus
        self.bitrate = bitrate
        self.busy_until = 0.0
        self._queue: list[tuple[tuple[int, ...], int, can.Message]] = []
        self._order = itertools.count()
        self._ready = threading.Condition()
        self._stopping = False
        self._thread = threading.Thread(target=self._transmit_loop, name="can-bus-timing", daemon=True)
        super().__init__(channel=getattr(bus, "channel_info", None), **kwargs)
        self.channel_info = f"{bus.channel_info} with bus timing at {bitrate:g} bit/s"
        self._thread.start()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Queue ``msg`` for transmission; returns at once."""
        frame_bit_count(msg)  # refuse what the bus cannot carry here, not in the thread
        with self._ready:
            heapq.heappush(self._queue, (arbitration_key(msg), next(self._order), msg))
            self._ready.notify()

    def _transmit_loop(self) -> None:
        while True:
            with self._ready:
                while not self._queue and not self._stopping:
                    self._ready.wait()
                if self._stopping:
                    return
                _, _, msg = heapq.heappop(self._queue)
            start = max(time.monotonic(), self.busy_until)
            self.busy_until = start + transmission_time(msg, self.bitrate)
            _sleep_until(self.busy_until)
            self.bus.send(msg)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return self.bus.recv(timeout), False

    def fileno(self) -> int:
        return self.bus.fileno()

    def shutdown(self) -> None:
        """Stop the transmitter (frames still queued are dropped) and shut the wrapped bus down."""
        with self._ready:
            self._stopping = True
            self._ready.notify()
        self._thread.join()
        super().shutdown()
        self.bus.shutdown()


def _sleep_until(deadline: float) -> None:
    """Sleep, then spin the last 0.2 ms, until ``time.monotonic() >= deadline``."""
    remaining = deadline - time.monotonic()
    if remaining > 2e-4:
        time.sleep(remaining - 2e-4)
    while time.monotonic() < deadline:
        pass

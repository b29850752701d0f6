"""Bus timing: frame bit counts (independent count here), the delay, and arbitration order."""

import re
import time

import can
from hypothesis import given
from hypothesis import strategies as st

from afc_hil.can.transports import BusConfig, open_bus
from afc_hil.can.transports.timing import TimedBus, frame_bit_count, transmission_time


def expected_bits(msg: can.Message) -> int:
    """Count the frame's bits from the CAN 2.0 frame format, as strings of '0'/'1'."""
    ident = f"{msg.arbitration_id:029b}" if msg.is_extended_id else f"{msg.arbitration_id:011b}"
    rtr = "1" if msg.is_remote_frame else "0"
    if msg.is_extended_id:
        arbitration = ident[:11] + "1" + "1" + ident[11:] + rtr + "00"  # SRR IDE ... RTR r1 r0
    else:
        arbitration = ident + rtr + "00"  # RTR IDE r0
    data = "" if msg.is_remote_frame else "".join(f"{b:08b}" for b in msg.data)
    body = "0" + arbitration + f"{msg.dlc:04b}" + data
    crc = crc15_long_division(body)
    stuffed = stuff(body + crc)
    return len(stuffed) + 1 + 2 + 7 + 3  # CRC delimiter, ACK, EOF, intermission


def crc15_long_division(bits: str) -> str:
    """Remainder of bits * x^15 divided by x^15+x^14+x^10+x^8+x^7+x^4+x^3+1."""
    divisor = "1100010110011001"
    work = list(bits + "0" * 15)
    for i in range(len(bits)):
        if work[i] == "1":
            for j, d in enumerate(divisor):
                work[i + j] = "1" if work[i + j] != d else "0"
    return "".join(work[-15:])


def stuff(bits: str) -> str:
    out, i = bits, 0
    while (m := re.compile("00000|11111").search(out, i)) is not None:
        pos = m.end()
        out = out[:pos] + ("1" if out[pos - 1] == "0" else "0") + out[pos:]
        i = pos  # the stuff bit starts the next run
    return out


def test_eight_byte_frame_bit_count_example():
    msg = can.Message(arbitration_id=0x100, is_extended_id=False, data=bytes(8))
    # 98 bits SOF..CRC, long runs of zeros in the data give stuff bits
    assert frame_bit_count(msg) == expected_bits(msg) > 111


@given(st.booleans(), st.integers(0, 2**29 - 1), st.binary(max_size=8), st.booleans())
def test_bit_count_matches_independent_count(ext, frame_id, data, remote):
    frame_id = frame_id if ext else frame_id % 2048
    if remote:
        msg = can.Message(arbitration_id=frame_id, is_extended_id=ext, is_remote_frame=True, dlc=len(data))
    else:
        msg = can.Message(arbitration_id=frame_id, is_extended_id=ext, data=data)
    assert frame_bit_count(msg) == expected_bits(msg)


def test_frame_is_delayed_by_at_least_its_transmission_time():
    config = BusConfig(channel="test-bus-timing-delay", bus_timing=True)
    sender = open_bus("virtual", "rig", config)
    receiver = open_bus("virtual", "controller", BusConfig(channel="test-bus-timing-delay"))
    try:
        msg = can.Message(arbitration_id=0x100, is_extended_id=False, data=bytes.fromhex("fb ff ff 40 e2 01 00 3b"))
        assert isinstance(sender, TimedBus)
        assert transmission_time(msg, 500e3) == expected_bits(msg) / 500e3
        for _ in range(5):
            start = time.monotonic()
            sender.send(msg)
            assert receiver.recv(1.0) is not None
            assert time.monotonic() - start >= expected_bits(msg) / 500e3
    finally:
        sender.shutdown()
        receiver.shutdown()


def test_waiting_frames_are_sent_lowest_id_first():
    inner = can.Bus(interface="virtual", channel="test-bus-timing-order")
    receiver = can.Bus(interface="virtual", channel="test-bus-timing-order")
    sender = TimedBus(inner, bitrate=10_000)  # ~12 ms per frame: the others queue behind the first
    try:
        ids = [0x701, 0x200, 0x100, 0x080, 0x700, 0x100]
        for i, frame_id in enumerate(ids):
            sender.send(can.Message(arbitration_id=frame_id, is_extended_id=False, data=bytes([i])))
        got = [receiver.recv(1.0) for _ in ids]
        order = [(m.arbitration_id, m.data[0]) for m in got]
        queued = sorted((fid, i) for i, fid in enumerate(ids))
        first = (ids[0], 0)
        # The first frame may already be on the bus when the others arrive; after it,
        # arbitration by id (equal ids in the order sent).
        assert order in (queued, [first] + [q for q in queued if q != first])
    finally:
        sender.shutdown()
        receiver.shutdown()

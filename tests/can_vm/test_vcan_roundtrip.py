"""Frames round trip through python-can's ``socketcan`` interface on a real ``vcan0``.

Skipped unless the kernel has a ``vcan0`` interface up; ``scripts/socketcan_vm/run`` boots a VM
whose kernel has one and runs this folder inside it (see docs/socketcan_vm.md).
"""

from collections.abc import Iterator
from pathlib import Path

import can
import numpy as np
import pytest

VCAN0 = Path("/sys/class/net/vcan0")

pytestmark = pytest.mark.skipif(
    not VCAN0.exists(), reason="no vcan0 here: run scripts/socketcan_vm/run"
)

FRAME_COUNT = 1000
WINDOW_FRAMES = 25
RECEIVE_TIMEOUT_S = 5.0
STANDARD_ID_LIMIT = 0x7FF
EXTENDED_ID_LIMIT = 0x1FFFFFFF


@pytest.fixture
def bus_pair() -> Iterator[tuple[can.BusABC, can.BusABC]]:
    """Two independent socketcan buses on vcan0 (each sees the other's frames, not its own)."""
    with can.Bus(interface="socketcan", channel="vcan0") as near, can.Bus(
        interface="socketcan", channel="vcan0"
    ) as far:
        yield near, far


def random_frames(count: int, seed: int) -> list[can.Message]:
    """Frames with random identifiers (standard and extended), lengths 0..8 and payloads."""
    rng = np.random.default_rng(seed)
    frames = []
    for _ in range(count):
        extended = bool(rng.integers(2))
        limit = EXTENDED_ID_LIMIT if extended else STANDARD_ID_LIMIT
        length = int(rng.integers(0, 9))
        frames.append(
            can.Message(
                arbitration_id=int(rng.integers(0, limit + 1)),
                is_extended_id=extended,
                data=rng.integers(0, 256, size=length, dtype=np.uint8).tobytes(),
            )
        )
    return frames


def frame_key(frame: can.Message) -> tuple[int, bool, int, bytes]:
    """What must survive the bus: identifier, its format, the length and the payload."""
    return (frame.arbitration_id, frame.is_extended_id, frame.dlc, bytes(frame.data))


def pass_window(sender: can.BusABC, receiver: can.BusABC, frames: list[can.Message]) -> list:
    """Send ``frames`` on one bus and return what the other bus receives, in arrival order."""
    for frame in frames:
        sender.send(frame)
    received = []
    for _ in frames:
        frame = receiver.recv(timeout=RECEIVE_TIMEOUT_S)
        assert frame is not None, f"frame {len(received)} of a window of {len(frames)} never arrived"
        received.append(frame)
    return received


def test_thousand_frames_round_trip_both_directions_in_order(bus_pair):
    near, far = bus_pair
    outbound = random_frames(FRAME_COUNT, seed=1997)
    at_far, back_at_near = [], []
    for start in range(0, FRAME_COUNT, WINDOW_FRAMES):
        window = outbound[start : start + WINDOW_FRAMES]
        arrived = pass_window(near, far, window)
        at_far += arrived
        echoes = [
            can.Message(
                arbitration_id=f.arbitration_id, is_extended_id=f.is_extended_id, data=f.data
            )
            for f in arrived
        ]
        back_at_near += pass_window(far, near, echoes)

    assert [frame_key(f) for f in at_far] == [frame_key(f) for f in outbound]
    assert [frame_key(f) for f in back_at_near] == [frame_key(f) for f in outbound]
    assert all(f.channel == "vcan0" for f in at_far + back_at_near)
    assert near.recv(timeout=0.2) is None, "the near bus received a frame nobody sent to it"
    assert far.recv(timeout=0.2) is None, "the far bus received a frame nobody sent to it"

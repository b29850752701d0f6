"""Transports: slcan (pty adapter vs python-can's slcan), virtual, the remote hub, bus timing."""

import random
import threading
import time

import can
import pytest

from afc_hil.can.transports import TRANSPORTS, BusConfig, RemoteHub, open_bus
from afc_hil.can.transports.slcan_adapter import SlcanPtyAdapter

N_FRAMES = 1000


def random_frames(seed: int, n: int = N_FRAMES) -> list[can.Message]:
    """Standard and extended data frames of every length, and some remote frames."""
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        ext = rng.random() < 0.3
        frame_id = rng.randrange(1 << (29 if ext else 11))
        dlc = rng.randrange(9)
        if rng.random() < 0.05:
            out.append(can.Message(arbitration_id=frame_id, is_extended_id=ext, is_remote_frame=True, dlc=dlc))
        else:
            out.append(can.Message(arbitration_id=frame_id, is_extended_id=ext, data=rng.randbytes(dlc)))
    return out


def same_frame(a: can.Message, b: can.Message) -> bool:
    return (a.arbitration_id, a.is_extended_id, a.is_remote_frame, a.dlc, bytes(a.data)) == (
        b.arbitration_id, b.is_extended_id, b.is_remote_frame, b.dlc, bytes(b.data))


def receive(bus: can.BusABC, n: int) -> list[can.Message]:
    got = []
    while len(got) < n:
        msg = bus.recv(2.0)
        if msg is None:
            break
        got.append(msg)
    return got


@pytest.fixture
def slcan_pair(tmp_path):
    link = str(tmp_path / "rig-slcan")
    rig = open_bus("slcan", "rig", BusConfig(channel=link))
    controller = open_bus("slcan", "controller", BusConfig(channel=link))
    rig.wait_open(2.0)
    yield rig, controller
    controller.shutdown()
    rig.shutdown()


def test_slcan_rig_to_controller_1000_frames(slcan_pair):
    rig, controller = slcan_pair
    assert rig.bitrate == 500_000 and rig.is_open
    frames = random_frames(1)
    stop = threading.Event()

    def rig_side():  # sends a burst, then keeps polling as a rig's loop does
        for msg in frames:
            rig.send(msg)
        while not stop.is_set():
            rig.recv(0.005)

    thread = threading.Thread(target=rig_side)
    thread.start()
    got = receive(controller, N_FRAMES)
    stop.set()
    thread.join()
    assert len(got) == N_FRAMES and all(same_frame(a, b) for a, b in zip(frames, got))
    assert rig.tx_dropped == 0


def test_slcan_controller_to_rig_1000_frames(slcan_pair):
    rig, controller = slcan_pair
    frames = random_frames(2)
    thread = threading.Thread(target=lambda: [controller.send(m) for m in frames])
    thread.start()
    got = receive(rig, N_FRAMES)
    thread.join()
    assert len(got) == N_FRAMES and all(same_frame(a, b) for a, b in zip(frames, got))


def test_slcan_adapter_answers_commands_as_an_adapter(slcan_pair):
    rig, controller = slcan_pair
    stop = threading.Event()
    thread = threading.Thread(target=lambda: [rig.recv(0.005) for _ in iter(stop.is_set, True)])
    thread.start()
    try:
        assert controller.get_version(2.0) == (10, 13)
        assert controller.get_serial_number(2.0) == "AFC1"
    finally:
        stop.set()
        thread.join()


def test_slcan_adapter_protocol_errors_and_closed_channel():
    adapter = SlcanPtyAdapter()
    try:
        handle = adapter._handle
        assert handle("t1000") == b"\a"  # channel closed: frames refused
        assert handle("S9x") == b"\a" and handle("S4") == b"\r" and adapter.bitrate == 125_000
        assert handle("O") == b"\r" and handle("O") == b"\a" and handle("S6") == b"\a"
        assert handle("t12321122") == b"z\r" and handle("T1234567F0") == b"Z\r"
        assert handle("t1231") == b"\a"  # DLC 1 without its data byte
        assert handle("t8000") == b"\a"  # 0x800 is not an 11-bit id
        assert handle("?") == b"\a" and handle("C") == b"\r" and handle("C") == b"\a"
        adapter.send(can.Message(arbitration_id=1, is_extended_id=False, data=b"\1"))
        assert adapter.tx_dropped == 1  # no host has the channel open
    finally:
        adapter.shutdown()


def test_virtual_through_the_registry_both_directions():
    config = BusConfig(channel="test-virtual-roundtrip")
    rig, controller = TRANSPORTS.get("virtual")("rig", config), open_bus("virtual", "controller", config)
    try:
        for sender, receiver, seed in ((rig, controller, 3), (controller, rig, 4)):
            frames = random_frames(seed)
            for msg in frames:
                sender.send(msg)
            got = receive(receiver, N_FRAMES)
            assert len(got) == N_FRAMES and all(same_frame(a, b) for a, b in zip(frames, got))
            assert sender.recv(0.01) is None  # not its own frames
    finally:
        rig.shutdown()
        controller.shutdown()


def test_registry_names_and_bad_role():
    assert TRANSPORTS.names() == ["remote", "slcan", "socketcan", "virtual"]
    with pytest.raises(ValueError, match="unknown CAN node role 'plc'"):
        open_bus("virtual", "plc")
    with pytest.raises(KeyError, match="unknown CAN transport 'usb'"):
        open_bus("usb", "rig")


def test_remote_hub_three_nodes():
    with RemoteHub() as hub:
        assert hub.url.startswith("ws://127.0.0.1:")
        nodes = [open_bus("remote", "rig", BusConfig(channel=hub.url)) for _ in range(3)]
        try:
            frames = random_frames(5, 200)
            for msg in frames:
                nodes[0].send(msg)
            for other in nodes[1:]:
                got = receive(other, len(frames))
                assert len(got) == len(frames) and all(same_frame(a, b) for a, b in zip(frames, got))
            assert nodes[0].recv(0.1) is None
        finally:
            for node in nodes:
                node.shutdown()

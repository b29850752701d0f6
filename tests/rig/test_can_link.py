"""The rig's CAN link applies only frames that pass every check (over python-can's virtual bus)."""

from __future__ import annotations

import uuid

import can
import pytest

from afc_hil.can.transports import BusConfig
from afc_hil.rig.can_link import CanLinks, float_words, words_float

PLANT = "RotaryPendulum"


@pytest.fixture
def link_pair():
    config = BusConfig(channel=f"test-{uuid.uuid4().hex}")
    links = CanLinks("virtual")
    rig, controller = links.rig(PLANT, config), links.controller(PLANT, config)
    raw = can.Bus(interface="virtual", channel=config.channel)
    yield rig, controller, raw
    for end in (rig, controller):
        end.close()
    raw.shutdown()


def _good_command(controller, raw_bus, rig) -> None:
    rig.send_measurement(0, (10, -20))
    assert controller.receive_measurement(1.0) == (0, (10, -20))


def test_a_valid_command_is_taken(link_pair) -> None:
    rig, controller, raw = link_pair
    _good_command(controller, raw, rig)
    controller.send_command(0, 40000, False)
    got = rig.wait_command(1.0)
    assert [(c.tick, c.value, c.rearm) for c in got] == [(0, 40000, False)]


@pytest.mark.parametrize("mangle", ["crc", "length", "id", "repeat"])
def test_malformed_commands_are_rejected_counted_and_never_applied(link_pair, mangle: str) -> None:
    rig, controller, raw = link_pair
    _good_command(controller, raw, rig)
    good = controller.codec.encode("Command", dict(dac_code=123, tick=0, rearm=0))
    assert rig.codec.decode(good)[0] == "Command"  # the reference frame itself is valid
    data = bytearray(good.data)
    if mangle == "crc":
        data[-1] ^= 0x01
        frame = can.Message(arbitration_id=good.arbitration_id, data=bytes(data), is_extended_id=False)
    elif mangle == "length":
        frame = can.Message(arbitration_id=good.arbitration_id, data=bytes(data[:-1]), is_extended_id=False)
    elif mangle == "id":
        frame = can.Message(arbitration_id=0x7FF, data=bytes(data), is_extended_id=False)
    else:  # the same alive counter again: a replayed frame
        frame = good
    before = rig.rejected
    raw.send(frame)
    assert rig.wait_command(0.5) == []
    assert rig.rejected == before + 1


def test_after_lost_sensors_frames_the_command_s_alive_is_still_its_tick_mod_16(link_pair) -> None:
    """The controller answers only the Sensors frames it got; its Command's alive counter is the
    codec's tick mod 16, not a count of the commands sent, so the rig takes every answer."""
    rig, controller, raw = link_pair
    taken, alive = [], []
    for k in range(40):
        if k % 5 in (1, 2):  # two Sensors frames of every five lost on the bus
            rig.codec.encode("Sensors", {name: 0 for name in rig.readings})
            continue
        rig.send_measurement(k, (k, -k))
        got_k, _ = controller.receive_measurement(1.0)
        controller.send_command(got_k, 1000 + k, False)
        alive.append((got_k % 16, controller.frames[-1][3]))
        taken += [(c.tick, c.value) for c in rig.wait_command(1.0)]
    assert taken == [(k, 1000 + k) for k in range(40) if k % 5 not in (1, 2)]
    assert all(int(data[6:8], 16) & 0x0F == tick for tick, data in alive)  # byte 3's low nibble
    assert rig.rejected == 0


def test_floats_cross_as_two_words_bit_for_bit() -> None:
    for value in (3.141592653589793, -0.0, 5e-324, 1.7976931348623157e308):
        assert words_float(*float_words(value)) == value

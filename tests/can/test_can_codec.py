"""PlantCodec: round trips, the fast path against cantools, and each kind of rejected frame."""

import copy
import functools

import can
import cantools
import pytest
from can_strategies import PLANTS, signal_values
from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.can.codec import PlantCodec, SignalSetError
from afc_hil.can.crc import frame_crc
from afc_hil.can.dbc import dbc_path
from afc_hil.can.errors import FrameError, OutOfRangeError
from afc_hil.can.layout import LayoutError

APP_SIGNALS = {"alive", "crc"}


def cantools_frame(db, name, values):
    """The frame cantools itself encodes for ``values`` (alive included), CRC filled in."""
    msg = db.get_message_by_name(name)
    data = msg.encode({**values, "crc": 0}, strict=True)
    return msg.encode({**values, "crc": frame_crc(data[:-1])}, strict=True)


@functools.cache
def stateless_codec(plant):
    """A codec used only for its layouts and database (no alive state involved)."""
    return PlantCodec(dbc_path(plant))


@pytest.mark.parametrize("plant", PLANTS)
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_fast_path_equals_cantools_encode_and_decode(plant, data):
    codec = stateless_codec(plant)
    for message in codec.database.messages:
        values = data.draw(signal_values(message))
        expected = cantools_frame(codec.database, message.name, values)
        assert codec.layouts[message.name].pack(values) == expected
        decoded = codec.database.decode_message(message.frame_id, expected, decode_choices=False)
        assert codec.layouts[message.name].unpack(expected) == {k: v for k, v in decoded.items() if k != "crc"}


@pytest.mark.parametrize("plant", PLANTS)
@settings(max_examples=8, deadline=None)
@given(data=st.data())
def test_round_trip_between_the_nodes(plant, data):
    """Each node encodes what it sends; the other decodes it to the same values, alive counting up
    (a Command's: its tick mod 16, whatever tick the first one answers)."""
    nodes = {"RIG": PlantCodec(dbc_path(plant), "RIG"), "CONTROLLER": PlantCodec(dbc_path(plant), "CONTROLLER")}
    other = {"RIG": "CONTROLLER", "CONTROLLER": "RIG"}
    for message in nodes["RIG"].database.messages:
        sender = message.senders[0]
        for alive in range(18):
            values = data.draw(signal_values(message, skip=APP_SIGNALS))
            if "tick" in values:  # a controller answers each tick once: its tick moves on by 1
                values["tick"] = values["tick"] if alive == 0 else (tick + 1) % 256
                tick = values["tick"]
            msg = nodes[sender].encode(message.name, values)
            name, got = nodes[other[sender]].decode(msg)
            expected_alive = values["tick"] % 16 if "tick" in values else alive % 16
            assert (name, got) == (message.name, {**values, "alive": expected_alive})
            assert len(msg.data) == message.length and not msg.is_extended_id
    assert nodes["RIG"].rejected_total == nodes["CONTROLLER"].rejected_total == 0


@pytest.fixture
def pendulum():
    return PlantCodec(dbc_path("RotaryPendulum"), "RIG"), PlantCodec(dbc_path("RotaryPendulum"), "CONTROLLER")


def sensors(rig, pend=100, base=-200):
    return rig.encode("Sensors", {"pend_angle_counts": pend, "base_angle_counts": base})


def expect_rejected(codec, msg, reason):
    before = codec.rejected[reason]
    with pytest.raises(FrameError) as info:
        codec.decode(msg)
    assert info.value.reason == reason
    assert codec.rejected[reason] == before + 1
    return info.value


def test_bad_crc(pendulum):
    rig, ctl = pendulum
    msg = sensors(rig)
    msg.data[-1] ^= 0x01
    err = expect_rejected(ctl, msg, "bad_crc")
    assert "Sensors" in str(err) and "CRC" in str(err)


def test_flipped_payload_bit_is_bad_crc(pendulum):
    rig, ctl = pendulum
    msg = sensors(rig)
    msg.data[2] ^= 0x40
    expect_rejected(ctl, msg, "bad_crc")


def test_wrong_length(pendulum):
    rig, ctl = pendulum
    msg = sensors(rig)
    short = can.Message(arbitration_id=0x100, is_extended_id=False, data=msg.data[:7])
    err = expect_rejected(ctl, short, "bad_length")
    assert "7 data bytes" in str(err) and "8" in str(err)
    remote = can.Message(arbitration_id=0x100, is_extended_id=False, is_remote_frame=True, dlc=8)
    expect_rejected(ctl, remote, "bad_length")


def test_unknown_id_and_frames_not_for_this_node(pendulum):
    rig, ctl = pendulum
    expect_rejected(ctl, can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\0"), "unknown_id")
    expect_rejected(ctl, can.Message(arbitration_id=0x100, is_extended_id=True, data=sensors(rig).data), "unknown_id")
    command = ctl.encode("Command", {"dac_code": 1, "tick": 0, "rearm": 0})
    expect_rejected(ctl, command, "unknown_id")  # the controller does not receive its own Command
    assert rig.decode(command)[0] == "Command"


def test_repeated_and_stale_alive_and_resync(pendulum):
    rig, ctl = pendulum
    first = sensors(rig)
    assert ctl.decode(first)[1]["alive"] == 0
    expect_rejected(ctl, first, "repeated_alive")
    skipped = [sensors(rig) for _ in range(3)][-1]  # alive 3: 1 and 2 lost, within the window
    assert ctl.decode(skipped)[1]["alive"] == 3  # the loss costs only the lost frames
    assert ctl.decode(sensors(rig))[1]["alive"] == 4
    far = [sensors(rig) for _ in range(4)][-1]  # alive 8: 4 lost, beyond the window of 3
    err = expect_rejected(ctl, far, "stale_alive")
    assert "expected 5..7" in str(err)
    ctl.resync()
    old = rig.layouts["Sensors"].pack({"pend_angle_counts": 0, "base_angle_counts": 0, "alive": 9})
    assert ctl.decode(can.Message(arbitration_id=0x100, is_extended_id=False, data=old))[1]["alive"] == 9
    assert ctl.rejected["repeated_alive"] == 1 and ctl.rejected["stale_alive"] >= 1


def test_a_break_beyond_the_window_costs_the_pair_that_confirms_the_new_reference(pendulum):
    rig, ctl = pendulum
    ctl.decode(sensors(rig))  # alive 0
    for _ in range(6):
        sensors(rig)  # 1..6 lost
    expect_rejected(ctl, sensors(rig), "stale_alive")  # 7: a candidate
    err = expect_rejected(ctl, sensors(rig), "stale_alive")  # 8: in sequence, the new reference
    assert "new reference" in str(err)
    assert ctl.decode(sensors(rig))[1]["alive"] == 9
    assert ctl.rejected == {"stale_alive": 2}


def foreign(rig, alive: int) -> can.Message:
    """A well-formed Sensors frame (right CRC) with a counter of the sender's choosing."""
    data = rig.layouts["Sensors"].pack({"pend_angle_counts": 7, "base_angle_counts": 7, "alive": alive})
    return can.Message(arbitration_id=0x100, is_extended_id=False, data=data)


def test_a_foreign_pair_in_sequence_never_gets_in_and_the_real_sender_keeps_its_place(pendulum):
    rig, ctl = pendulum
    assert ctl.decode(sensors(rig))[1]["alive"] == 0
    expect_rejected(ctl, foreign(rig, 9), "stale_alive")
    err = expect_rejected(ctl, foreign(rig, 10), "stale_alive")  # the pair: adopted, but not accepted
    assert "new reference, beside the accepted one" in str(err)
    # the accepted reference is kept beside the adopted one: the real sender's next frame gets in
    assert ctl.decode(sensors(rig))[1]["alive"] == 1
    expect_rejected(ctl, foreign(rig, 11), "stale_alive")  # and the adopted one is gone with it
    assert ctl.decode(sensors(rig))[1]["alive"] == 2


def test_a_foreign_frame_between_real_ones_is_rejected_and_costs_them_nothing(pendulum):
    rig, ctl = pendulum
    assert ctl.decode(sensors(rig))[1]["alive"] == 0
    for alive in range(1, 40):
        expect_rejected(ctl, foreign(rig, (alive + 7) % 16), "stale_alive")
        assert ctl.decode(sensors(rig))[1]["alive"] == alive % 16


def test_repeats_and_frames_behind_are_rejected_and_keep_the_reference(pendulum):
    rig, ctl = pendulum
    frames = [sensors(rig) for _ in range(5)]  # alive 0..4
    for msg in frames[:3]:
        ctl.decode(msg)
    expect_rejected(ctl, frames[2], "repeated_alive")
    expect_rejected(ctl, frames[0], "stale_alive")  # behind by 2
    assert ctl.decode(frames[3])[1]["alive"] == 3


def test_alive_wraps_after_15():
    rig, ctl = PlantCodec(dbc_path("BallBeam"), "RIG"), PlantCodec(dbc_path("BallBeam"), "CONTROLLER")
    seen = [ctl.decode(rig.encode("Sensors", {"ball_diode": 5}))[1]["alive"] for _ in range(40)]
    assert seen == [k % 16 for k in range(40)]


@pytest.mark.parametrize(
    ("plant", "frame", "values", "bad"),
    [
        ("BallBeam", "Sensors", {"ball_diode": 32}, "ball_diode = 32"),
        ("TankProcess", "Sensors", {"volume_code": 4096}, "volume_code = 4096"),
        ("TankProcess", "Command", {"dac_code": 65536, "tick": 0, "rearm": 0}, "dac_code = 65536"),
        ("TankProcess", "Command", {"dac_code": -1, "tick": 0, "rearm": 0}, "dac_code = -1"),
        ("CartPole", "Sensors", {"pole_angle_counts": 2**23}, "pole_angle_counts = 8388608"),
        ("RotaryPendulum", "Status", {"mode": 4, "watchdog": 0, "fault": 0, "overruns": 0, "rejected_frames": 0}, "mode = 4"),
        ("RotaryPendulum", "Command", {"tick": 256, "dac_code": 0, "rearm": 0}, "tick = 256"),
        ("RotaryPendulum", "Command", {"dac_code": 1.5, "tick": 0, "rearm": 0}, "not an integer"),
    ],
)
def test_out_of_range_on_encode_is_refused_and_counted(plant, frame, values, bad):
    codec = PlantCodec(dbc_path(plant))
    with pytest.raises(OutOfRangeError, match=bad) as info:
        codec.encode(frame, values)
    assert info.value.reason == "out_of_range" and codec.refused["out_of_range"] == 1
    values = {**values, next(iter(values)): 0}
    assert codec.decode(codec.encode(frame, values))[1]["alive"] == 0  # the refused call used no alive value


def test_out_of_range_on_decode(pendulum):
    """A frame with a valid CRC but a signal outside its DBC min/max (cantools would decode it)."""
    db = cantools.database.load_file(dbc_path("BallBeam"))
    ctl = PlantCodec(dbc_path("BallBeam"), "CONTROLLER")
    data = db.get_message_by_name("Sensors").encode({"ball_diode": 40, "alive": 0, "crc": 0}, strict=False)
    data = data[:-1] + bytes([frame_crc(data[:-1])])
    assert db.decode_message(0x100, data)["ball_diode"] == 40
    err = expect_rejected(ctl, can.Message(arbitration_id=0x100, is_extended_id=False, data=data), "out_of_range")
    assert "ball_diode = 40 outside [0, 31]" in str(err)
    status = PlantCodec(dbc_path("BallBeam")).layouts["Status"]
    unused = bytearray(status.pack({"mode": 0, "watchdog": 0, "fault": 0, "overruns": 0, "rejected_frames": 0, "alive": 1}))
    unused[6] |= 0x80  # a bit of the alive byte no signal covers
    unused[-1] = frame_crc(unused[:-1])
    expect_rejected(ctl, can.Message(arbitration_id=0x200, is_extended_id=False, data=unused), "out_of_range")


def test_encode_names_missing_and_unknown_signals(pendulum):
    rig, ctl = pendulum
    with pytest.raises(SignalSetError, match="missing signals: base_angle_counts; unknown signals: pend"):
        rig.encode("Sensors", {"pend_angle_counts": 1, "pend": 2})
    with pytest.raises(FrameError, match="alive"):
        rig.encode("Sensors", {"pend_angle_counts": 1, "base_angle_counts": 2, "alive": 3})
    with pytest.raises(FrameError, match="no such frame sent by RIG"):
        rig.encode("Command", {"dac_code": 1, "tick": 0, "rearm": 0})
    with pytest.raises(ValueError, match="node 'PLC'"):
        PlantCodec(dbc_path("RotaryPendulum"), "PLC")


def test_numpy_integers_are_accepted():
    np = pytest.importorskip("numpy")
    rig, ctl = PlantCodec(dbc_path("CartPole"), "RIG"), PlantCodec(dbc_path("CartPole"), "CONTROLLER")
    assert ctl.decode(rig.encode("Sensors", {"pole_angle_counts": np.int64(-4096)}))[1]["pole_angle_counts"] == -4096


def command(ctl: PlantCodec, tick: int) -> can.Message:
    return ctl.encode("Command", {"dac_code": 1000 + tick, "tick": tick, "rearm": 0})


def forged_command(ctl: PlantCodec, tick: int, alive: int, dac_code: int = 9) -> can.Message:
    """A well-formed Command (right CRC) with a tick and an alive counter of the sender's choosing."""
    return can.Message(arbitration_id=0x080, is_extended_id=False, data=ctl.layouts["Command"].pack(
        {"dac_code": dac_code, "tick": tick, "rearm": 0, "alive": alive}))


def test_a_command_s_alive_is_its_tick_mod_16_and_a_frame_that_breaks_it_changes_nothing(pendulum):
    rig, ctl = pendulum
    assert rig.decode(command(ctl, 0))[1]["tick"] == 0
    genuine = command(ctl, 1)
    state = copy.deepcopy(rig.alive_check.tracks)
    err = expect_rejected(rig, forged_command(ctl, 1, 3), "alive_not_tick")  # the current tick, another counter
    assert "alive counter 3 is not tick 1 mod 16 (1)" in str(err)
    expect_rejected(rig, forged_command(ctl, 2, 3), "alive_not_tick")  # the next tick, the counter of the one after
    assert rig.alive_check.tracks == state  # neither became a candidate
    assert rig.decode(genuine)[1]["dac_code"] == 1001
    # the sender binds it, not the caller: answers to ticks 2 and 5 (a Sensors frame lost between)
    assert [command(ctl, t).data[3] & 0x0F for t in (2, 5, 37, 255)] == [2, 5, 5, 15]


def test_lost_commands_and_lost_sensors_frames_cost_only_themselves(pendulum):
    rig, ctl = pendulum
    assert rig.decode(command(ctl, 0))[1]["alive"] == 0
    command(ctl, 1)  # lost on the bus
    assert rig.decode(command(ctl, 2))[1]["alive"] == 2  # 1 lost: tick and alive both moved on by 2
    command(ctl, 3), command(ctl, 4)  # 2 lost
    assert rig.decode(command(ctl, 5))[1]["alive"] == 5
    # Sensors frames 6 and 8 lost: the controller answered neither, its ticks move on by 2
    assert [rig.decode(command(ctl, t))[1]["tick"] for t in (7, 9, 10)] == [7, 9, 10]
    assert rig.rejected_total == 0
    err = expect_rejected(rig, command(ctl, 14), "stale_alive")  # 3 lost: beyond the watchdog's limit
    assert "tick 14, expected 11..13" in str(err)


def test_a_command_replayed_from_sixteen_ticks_ago_carries_another_tick():
    rig, ctl = PlantCodec(dbc_path("RotaryPendulum"), "RIG"), PlantCodec(dbc_path("RotaryPendulum"), "CONTROLLER")
    sent = [command(ctl, k) for k in range(17)]
    for msg in sent[:16]:
        rig.decode(msg)
    # alive (k mod 16) of tick 0's command is tick 16's; the 8-bit tick tells them apart
    assert sent[0].data[3] & 0x0F == sent[16].data[3] & 0x0F
    expect_rejected(rig, sent[0], "stale_alive")  # its tick is 15 behind: no step of a live sender
    assert rig.decode(sent[16])[1]["tick"] == 16


def test_a_tick_that_cannot_carry_the_alive_counter_is_refused_at_load(tmp_path):
    """The alive is tick mod 16: a tick of fewer than 4 bits would break the binding at its wrap."""
    text = dbc_path("RotaryPendulum").read_text().replace(" SG_ tick : 16|8@1+ (1,0) [0|255]", " SG_ tick : 16|3@1+ (1,0) [0|7]")
    assert "16|3@1+" in text
    (tmp_path / "short_tick.dbc").write_text(text)
    with pytest.raises(LayoutError, match="frame Command: its tick must be an unsigned signal of 4 or more bits"):
        PlantCodec(tmp_path / "short_tick.dbc")

"""The plant DBCs: the frames, ids, nodes and signal properties the bus contract names."""

import cantools
import pytest

from afc_hil.can.dbc import dbc_path
from can_strategies import PLANTS

SENSORS = {
    "RotaryPendulum": {"pend_angle_counts": (-(2**23), 2**23 - 1), "base_angle_counts": (-(2**23), 2**23 - 1)},
    "CartPole": {"pole_angle_counts": (-(2**23), 2**23 - 1)},
    "BallBeam": {"ball_diode": (0, 31)},
    "TankProcess": {"volume_code": (0, 4095)},
}
FRAMES = {"Command": (0x080, "CONTROLLER"), "Sensors": (0x100, "RIG"), "Status": (0x200, "RIG"),
          "RigHeartbeat": (0x700, "RIG"), "ControllerHeartbeat": (0x701, "CONTROLLER")}


@pytest.mark.parametrize("plant", PLANTS)
def test_frames_ids_and_senders(plant):
    db = cantools.database.load_file(dbc_path(plant), strict=True)
    assert {n.name for n in db.nodes} == {"RIG", "CONTROLLER"}
    for name, (frame_id, sender) in FRAMES.items():
        msg = db.get_message_by_name(name)
        assert (msg.frame_id, msg.senders, msg.is_extended_frame) == (frame_id, [sender], False)


@pytest.mark.parametrize("plant", PLANTS)
def test_every_signal_has_unit_min_max_and_alive_crc_place(plant):
    db = cantools.database.load_file(dbc_path(plant))
    for msg in db.messages:
        for s in msg.signals:
            assert s.unit and s.minimum is not None and s.maximum is not None, (msg.name, s.name)
        assert msg.get_signal_by_name("crc").start == 8 * (msg.length - 1)
        alive = msg.get_signal_by_name("alive")
        assert (alive.start, alive.length) == (8 * (msg.length - 2), 4)


@pytest.mark.parametrize("plant", PLANTS)
def test_sensor_signals_are_the_instruments_raw_readings(plant):
    sensors = cantools.database.load_file(dbc_path(plant)).get_message_by_name("Sensors")
    got = {s.name: (s.minimum, s.maximum) for s in sensors.signals if s.name not in ("alive", "crc")}
    assert got == SENSORS[plant]


def test_command_and_status_signals():
    db = cantools.database.load_file(dbc_path("RotaryPendulum"))
    command = {s.name: (s.length, s.minimum, s.maximum) for s in db.get_message_by_name("Command").signals}
    assert command["dac_code"] == (16, 0, 65535) and command["rearm"] == (1, 0, 1)
    assert command["tick"] == (8, 0, 255)  # the full byte: a command from 16 ticks ago does not match
    status = db.get_message_by_name("Status")
    assert status.get_signal_by_name("mode").choices == {0: "run", 1: "safe", 2: "halted", 3: "waiting"}
    assert status.get_signal_by_name("watchdog").choices == {0: "armed", 1: "tripped"}
    assert {s.name: s.length for s in status.signals}["overruns"] == 16

"""The tank's Modbus TCP link over real sockets on 127.0.0.1 (port 0: a free port each time).

The rig end and the controller end run in one process, the controller on a thread; the rig
waits for each tick's command before the next measurement, so no test depends on timing
(the timeouts only stop a broken link from hanging the suite).
"""

from __future__ import annotations

import math
import socket
import struct
import threading
import time
from pathlib import Path

import pytest
from pymodbus.client import ModbusTcpClient

from afc_hil.rig.link import LINKS, MODE_SAFE, LinkError, RigStatus
from afc_hil.rig.modbus_link import ModbusControllerLink, ModbusRigLink
from afc_hil.rig.modbus_registers import InputMap, calibration_from_words, calibration_words, unwrap_tick

#: Hang guard for one blocking call, never an assertion on time.
PATIENCE_S = 10.0
ILLEGAL_ADDRESS, ILLEGAL_VALUE = 2, 3


@pytest.fixture
def rig():
    link = ModbusRigLink(port=0)
    yield link
    link.close()


@pytest.fixture
def raw_client(rig):
    client = ModbusTcpClient("127.0.0.1", port=rig.port, timeout=PATIENCE_S, retries=0)
    assert client.connect()
    yield client
    client.close()


def wait_for_command(rig: ModbusRigLink, tick: int):
    """The rig's side of lockstep: poll until the command for ``tick`` arrives."""
    give_up = time.monotonic() + PATIENCE_S
    while time.monotonic() < give_up:
        got = [c for c in rig.poll_commands() if c.tick == tick]
        if got:
            return got[0]
        time.sleep(0.0005)
    raise AssertionError(f"no command for tick {tick}")


def pump_code(reading: int) -> int:
    """A controller law that depends on the reading, so that the command proves it arrived."""
    return (4095 - reading) % 4096


def run_controller(port: int, n_ticks: int, seen: list) -> None:
    with ModbusControllerLink(port=port) as ctl:
        for _ in range(n_ticks):
            received = ctl.receive_measurement(PATIENCE_S)
            if received is None:
                return
            k, (code,) = received
            seen.append((k, code))
            ctl.send_command(k, pump_code(code), rearm=k % 7 == 0)


def test_measurement_and_command_round_trip_across_the_16_bit_wrap(rig):
    ticks = range(65530, 65730)
    seen: list = []
    controller = threading.Thread(target=run_controller, args=(rig.port, len(ticks), seen))
    controller.start()
    commands = []
    for k in ticks:
        rig.send_measurement(k, ((k * 37) % 4096,))
        commands.append(wait_for_command(rig, k % 65536))
    controller.join(PATIENCE_S)

    assert seen == [(k, (k * 37) % 4096) for k in ticks]
    assert [c.tick for c in commands] == [k % 65536 for k in ticks]
    assert [c.value for c in commands] == [pump_code((k * 37) % 4096) for k in ticks]
    assert [c.rearm for c in commands] == [k % 7 == 0 for k in ticks]
    assert all(b.received_ns > a.received_ns for a, b in zip(commands, commands[1:]))
    assert rig.rejected == 0


def test_no_measurement_before_the_first_and_none_until_the_tick_moves(rig):
    with ModbusControllerLink(port=rig.port) as ctl:
        assert ctl.receive_measurement(0.01) is None
        rig.send_measurement(0, (123,))
        assert ctl.receive_measurement(PATIENCE_S) == (0, (123,))
        rig.send_measurement(0, (124,))  # same tick again: not a new measurement
        assert ctl.receive_measurement(0.01) is None
        rig.send_measurement(1, (125,))
        assert ctl.receive_measurement(PATIENCE_S) == (1, (125,))


REFUSED_WRITES = [
    ("code 4096 for 12 bits", lambda c: c.write_registers(0, [4096, 8, 0]), ILLEGAL_VALUE),
    ("code 65535", lambda c: c.write_registers(0, [65535, 8, 0]), ILLEGAL_VALUE),
    ("re-arm 2", lambda c: c.write_registers(0, [100, 8, 2]), ILLEGAL_VALUE),
    ("undefined register 3", lambda c: c.write_registers(3, [1]), ILLEGAL_ADDRESS),
    ("undefined register 1000", lambda c: c.write_registers(1000, [1, 2, 3]), ILLEGAL_ADDRESS),
    ("registers 0..3", lambda c: c.write_registers(0, [1, 2, 0, 4]), ILLEGAL_ADDRESS),
    ("part of the block", lambda c: c.write_registers(1, [9, 0]), ILLEGAL_ADDRESS),
    ("single-register write", lambda c: c.write_register(0, 5), ILLEGAL_ADDRESS),
    ("coil write", lambda c: c.write_coil(0, True), ILLEGAL_ADDRESS),
]


def test_out_of_range_writes_get_an_exception_response_and_no_effect(rig, raw_client):
    assert not raw_client.write_registers(0, [100, 7, 1]).isError()
    [accepted] = rig.poll_commands()
    assert (accepted.value, accepted.tick, accepted.rearm) == (100, 7, True)

    for n, (what, write, code) in enumerate(REFUSED_WRITES, start=1):
        response = write(raw_client)
        assert response.isError(), what
        assert response.exception_code == code, what
        assert rig.poll_commands() == [], what
        assert raw_client.read_holding_registers(0, count=3).registers == [100, 7, 1], what
        assert rig.rejected == n, what

    # the rig reports its count in the status registers, as any client reads them
    rig.send_status(RigStatus(mode=MODE_SAFE, watchdog_tripped=True, fault=3, overruns=70000, rejected=rig.rejected))
    rig.send_measurement(5, (7,))
    registers = raw_client.read_input_registers(0, count=9).registers
    assert registers == [7, 5, MODE_SAFE, 1, 3, 65535, len(REFUSED_WRITES), 1, 0]


def test_a_command_the_rig_refuses_is_counted_by_the_controller(rig):
    with ModbusControllerLink(port=rig.port, dac_bits=16) as wide, ModbusControllerLink(port=rig.port) as ctl:
        wide.send_command(3, 5000, rearm=False)
        assert (wide.rejected, wide.last_refusal, rig.rejected) == (1, ILLEGAL_VALUE, 1)
        assert rig.poll_commands() == []
        with pytest.raises(ValueError, match="4096 exceeds the DAC's 4095"):
            ctl.send_command(3, 4096, rearm=False)
        ctl.send_command(3, 4095, rearm=False)
        assert [(c.tick, c.value) for c in rig.poll_commands()] == [(3, 4095)]


def listeners(port: int, table: Path) -> list[str]:
    """Local addresses (hex, as the kernel lists them) of sockets listening on ``port``."""
    if not table.exists():
        return []
    rows = [line.split() for line in table.read_text().splitlines()[1:]]
    return [r[1].split(":")[0] for r in rows if int(r[1].split(":")[1], 16) == port and r[3] == "0A"]


def test_the_server_socket_is_bound_to_127_0_0_1_only(rig):
    assert (rig.host, rig.port) != ("127.0.0.1", 0)
    assert rig.host == "127.0.0.1"
    if not Path("/proc/net/tcp").exists():
        pytest.skip("no /proc/net/tcp to inspect")
    assert listeners(rig.port, Path("/proc/net/tcp")) == ["0100007F"]
    assert listeners(rig.port, Path("/proc/net/tcp6")) == []


@pytest.mark.parametrize("host", ["0.0.0.0", "", "192.168.1.10", "localhost"])
def test_a_host_other_than_loopback_is_refused(host):
    with pytest.raises(ValueError, match="loopback"):
        ModbusRigLink(host=host, port=0)
    with pytest.raises(ValueError, match="loopback"):
        ModbusControllerLink(host=host, port=502)


def test_a_port_in_use_is_a_link_error_naming_host_port_and_cause():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(LinkError) as error:
            ModbusRigLink(port=port)
    message = str(error.value)
    assert f"127.0.0.1:{port}" in message and "in use" in message and "\n" not in message


def test_no_server_is_a_link_error_naming_host_port_and_cause():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with pytest.raises(LinkError) as error:
        ModbusControllerLink(port=port)
    message = str(error.value)
    assert f"127.0.0.1:{port}" in message and "refused" in message and "\n" not in message


def test_a_closed_rig_is_a_link_error_on_the_controller():
    link = ModbusRigLink(port=0)
    with ModbusControllerLink(port=link.port) as ctl:
        link.send_measurement(0, (1,))
        assert ctl.receive_measurement(PATIENCE_S) == (0, (1,))
        link.close()
        with pytest.raises(LinkError, match=f"127.0.0.1:{link.port}"):
            ctl.receive_measurement(PATIENCE_S)


def bits(values) -> list[bytes]:
    return [struct.pack(">d", v) for v in values]


def test_calibration_round_trip_is_bit_exact():
    floats = (math.pi, -0.0, 5e-324, -1.7976931348623157e308)
    calibration = (floats, (), (math.e,))
    with ModbusRigLink(port=0, n_sensors=3) as link, ModbusControllerLink(port=link.port, n_sensors=3) as ctl:
        with pytest.raises(LinkError, match="no calibration"):
            ctl.receive_calibration(3, 0.01)
        link.send_calibration(calibration)
        received = ctl.receive_calibration(3, PATIENCE_S)
        assert [bits(s) for s in received] == [bits(s) for s in calibration]
        # the readings of three sensors come through the shifted map as well
        link.send_measurement(9, (1, 2, 3))
        assert ctl.receive_measurement(PATIENCE_S) == (9, (1, 2, 3))


def test_nan_and_infinity_keep_their_bits():
    nan = struct.unpack(">d", bytes.fromhex("7ff8000000000123"))[0]
    words = calibration_words(((nan, math.inf),), 1)
    assert bits(calibration_from_words(words, 1)[0]) == bits((nan, math.inf))


def test_bad_rig_input_is_a_one_line_value_error(rig):
    with pytest.raises(ValueError, match="2 readings for 1 sensors"):
        rig.send_measurement(0, (1, 2))
    with pytest.raises(ValueError, match="reading 0 must be an int in 0..65535"):
        rig.send_measurement(0, (0.5,))
    with pytest.raises(ValueError, match="at most 4 fit"):
        rig.send_calibration(((1.0,) * 5,))
    with pytest.raises(ValueError, match="dac_bits must be 1..16"):
        ModbusRigLink(port=0, dac_bits=17)


def test_unwrap_is_monotonic_across_several_wraps():
    k = None
    for true_k in range(0, 3 * 65536, 4099):
        k = unwrap_tick(k, true_k % 65536)
        assert k == true_k


def test_the_tank_map_is_the_documented_table():
    m = InputMap(1)
    assert (m.tick, m.mode, m.watchdog, m.fault, m.overruns, m.rejected) == (1, 2, 3, 4, 5, 6)
    assert (m.measurement_valid, m.calibration_valid, m.calibration_counts, m.calibration_floats, m.size) == (
        7, 8, 9, 10, 26,
    )


def test_modbus_is_registered_as_a_link():
    transport = LINKS.get("modbus")
    assert transport.rig is ModbusRigLink and transport.controller is ModbusControllerLink


def test_what_the_nodes_use_beyond_the_protocols(rig):
    """wait_peer, wait_command, take_frames, status and tick_modulus, as the rig and controller
    nodes call them on any link."""
    assert rig.tick_modulus == ModbusControllerLink.tick_modulus == 65536
    with pytest.raises(LinkError, match="no controller connected"):
        rig.wait_peer(0.01)
    with ModbusControllerLink(port=rig.port, dac_bits=16) as ctl:
        rig.wait_peer(PATIENCE_S)
        assert rig.peers == 1 and ctl.status == {}
        rig.send_status(RigStatus(mode=MODE_SAFE, watchdog_tripped=True, fault=0, overruns=2, rejected=0))
        rig.send_measurement(70000, (321,))
        assert rig.wait_command(0.01) == []
        k, readings = ctl.receive_measurement(PATIENCE_S)
        assert ctl.status == dict(mode=MODE_SAFE, watchdog=1, fault=0, overruns=2, rejected_frames=0)
        answer = threading.Thread(target=ctl.send_command, args=(k, 17, True))
        answer.start()
        [command] = rig.wait_command(PATIENCE_S)
        answer.join()
        assert (command.tick, command.value, command.rearm) == (70000 % 65536, 17, True)
        ctl.send_command(k, 5000, False)  # refused by the 12-bit rig

        rig_frames = [(d, a, data, what) for _, d, a, data, what in rig.take_frames()]
        ctl_frames = [(d, a, data, what) for _, d, a, data, what in ctl.take_frames()]
    assert rig_frames == [
        ("tx", 2, "00010001000000020000", "Status"),
        ("tx", 0, "01411170", "Measurement"),
        ("rx", 0, "001111700001", "Command"),
        ("rx", 0, "138811700000", "rejected: illegal_value"),
    ]
    assert ctl_frames == [
        ("rx", 0, "0141117000010001000000020000" + "0001", "Measurement"),
        ("tx", 0, "001111700001", "Command"),
        ("tx", 0, "138811700000", "rejected: illegal_value"),
    ]
    assert rig.take_frames() == []

"""The tick cut at the bus: the rig's side and the controller's side joined by a direct call
give the rows of the tick in one function, bit for bit; what crosses is plain values (ints for
digital stages), with the encoder's start reading handed over once and a DAC split in two."""

from __future__ import annotations

import math

import pytest

from afc_hil.loop.controller_side import ControllerSide
from afc_hil.loop.master import run_loop
from afc_hil.loop.rig import RigSide
from plant_emulators.instruments.converters import Dac, quantize

from tick_wiring import Rows, bits, chain, direct_rows, experiment_loop, pendulum_mixed, single_function_rows

CASES = [  # every plant, both conditions, a disturbance at tick 0 (bolts) and the tank's pump
    ("p97_rip_iafc_known.toml", "implementation", "nominal", 3.0),
    ("p97_rip_iafc_known.toml", "implementation", "bolts", 3.0),
    ("p97_rip_lqr.toml", "ideal", "nominal", 0.3),
    ("p97_tank_iafc.toml", "implementation", "pump", 40.0),
    ("p97_ballbeam_dafc.toml", "implementation", "nominal", 3.0),
    ("h13_cartpole_dfls.toml", "implementation", "nominal", 3.0),
]


@pytest.mark.parametrize("file, conditions, disturbance, duration", CASES)
def test_direct_call_gives_the_single_function_rows_bit_for_bit(file, conditions, disturbance, duration):
    split = direct_rows(experiment_loop(file, conditions, disturbance, duration))
    whole = single_function_rows(experiment_loop(file, conditions, disturbance, duration))
    assert len(split) == len(whole) > 10
    assert bits(split) == bits(whole)


def test_front_converter_tail_chains_and_a_dac_give_the_single_function_rows():
    split = direct_rows(pendulum_mixed())
    whole = single_function_rows(pendulum_mixed())
    assert bits(split) == bits(whole)
    sensors = [rows[1][0] for _, rows in split]
    assert len(set(sensors)) > 20  # the tail's noise is there (not a quantized grid only)


def _sides(loop):
    rig, ctrl = RigSide.of(loop), ControllerSide.of(loop)
    rig.reset()
    ctrl.reset()
    return rig, ctrl


@pytest.mark.parametrize("file, conditions, kinds", [
    ("p97_rip_iafc_known.toml", "implementation", (int, int)),  # encoder counts
    ("p97_ballbeam_dafc.toml", "implementation", (int,)),  # photodiode index
    ("p97_tank_iafc.toml", "implementation", (int,)),  # ADC code
    ("p97_rip_lqr.toml", "ideal", (float, float, float, float)),  # exact: the plant's float value
])
def test_raw_readings_are_ints_for_digital_stages_and_floats_for_exact_sensors(file, conditions, kinds):
    loop = experiment_loop(file, conditions, duration=1.0)
    dac_first = bool(loop.actuator.instruments) and isinstance(loop.actuator.instruments[0], Dac)
    rig, ctrl = _sides(loop)
    for k in range(5):
        readings = rig.measure(k)
        assert tuple(type(r) for r in readings) == kinds
        if k == 0:
            ctrl.calibrate(rig.calibration())
        command, _ = ctrl.control(k, readings)
        assert type(command) is (int if dac_first else float)
        rig.apply(k, command)
        rig.step()


def test_adc_code_converts_to_the_level_the_controller_sees():
    loop = experiment_loop("p97_tank_iafc.toml", "implementation", duration=5.0)
    rig, ctrl = _sides(loop)
    code = rig.measure(0)[0]
    ctrl.calibrate(rig.calibration())
    _, (values, *_rest) = ctrl.control(0, (code,))
    assert 0 <= code <= 4095
    assert values[0] == 0.0 + code * (10.0 / 4095)  # lo + c·q, 12 bits on 0..10 gal


def test_encoder_start_reading_is_handed_over_once_at_tick_0():
    loop = experiment_loop("p97_rip_iafc_known.toml", "implementation", duration=1.0)
    loop.x0 = {**loop.x0, "pend_angle": 3.0, "base_angle": 0.25}
    rig, ctrl = _sides(loop)
    readings = rig.measure(0)
    calibration = rig.calibration()
    assert calibration == ((3.0,), (0.25,))  # y0 = the true angle at the first sample
    assert all(type(v) is float for c in calibration for v in c)
    with pytest.raises(RuntimeError, match="calibrat"):
        ctrl.control(0, readings)  # no conversion before the hand-over
    ctrl.calibrate(((3.0 + 0.5,), (0.25,)))  # a wrong start: every value shifts by exactly it
    _, (shifted, *_r) = ctrl.control(0, readings)
    ctrl.reset()
    ctrl.calibrate(calibration)
    _, (values, *_r) = ctrl.control(0, readings)
    step = 2 * math.pi / 4096
    assert values == (3.0 + readings[0] * step, 0.25 + readings[1] * step)
    assert shifted[0] == 3.5 + readings[0] * step and shifted[1] == values[1]


def test_calibration_of_a_sensor_without_a_converter_is_refused():
    rig, ctrl = _sides(experiment_loop("p97_rip_lqr.toml", "ideal", duration=0.1))
    rig.measure(0)
    assert rig.calibration() == ((), (), (), ())
    with pytest.raises(Exception, match="no converter"):
        ctrl.calibrate(((1.0,), (), (), ()))


def test_a_dac_first_in_the_actuator_chain_sends_its_code_and_the_rig_converts_it():
    loop = experiment_loop("p97_rip_iafc_known.toml", "implementation", duration=2.0)
    loop.actuator = chain({"kind": "dac", "bits": 8, "lo": -5.0, "hi": 5.0})
    rig, ctrl = _sides(loop)
    q = 10.0 / 255
    for k in range(200):
        readings = rig.measure(k)
        if k == 0:
            ctrl.calibrate(rig.calibration())
        code, (_, _, u, _, _) = ctrl.control(k, readings)
        assert type(code) is int and 0 <= code <= 255
        assert code == min(max(math.floor((u + 5.0) / q + 0.5), 0), 255)  # the nearest level, independently
        u_applied = rig.apply(k, code)
        assert u_applied == quantize(u, -5.0, 5.0, 8) == -5.0 + code * q
        rig.step()
    assert ctrl.safe_command == 128  # 0 V's code: what the watchdog will apply


def test_without_a_dac_the_float_command_crosses():
    loop = experiment_loop("p97_rip_iafc_known.toml", "implementation", duration=1.0)
    loop.actuator = chain({"kind": "saturation", "lo": -5.0, "hi": 5.0})
    rig, ctrl = _sides(loop)
    readings = rig.measure(0)
    ctrl.calibrate(rig.calibration())
    command, (_, _, u, _, _) = ctrl.control(0, readings)
    assert command == u and type(command) is float
    assert rig.apply(0, 7.5) == 5.0  # the rig's ±5 V amplifier acts on what crossed
    assert ctrl.safe_command == 0.0


def test_the_measurement_message_carries_the_calibration_at_tick_0_only():
    rig, ctrl = _sides(experiment_loop("p97_rip_iafc_known.toml", "implementation", duration=1.0))
    first = rig.measurement(0)
    assert first.k == 0 and first.calibration == rig.calibration()
    command, _ = ctrl.receive(first)
    assert command.k == 0
    rig.apply(0, command.value)
    rig.step()
    assert rig.measurement(1).calibration is None


def test_rows_reach_observers_in_channel_order_and_every_observer_finishes():
    loop = experiment_loop("p97_ballbeam_dafc.toml", "implementation", duration=0.5)
    a, b = Rows(), Rows()
    run_loop(loop, [a, b], {})
    assert list(a.fields) == ["/plant/state", "/sensors", "/reference", "/control", "/controller/diagnostics"]
    assert a.ticks == b.ticks and len(a.ticks) == 50
    assert (a.finished, b.finished) == (1, 1)

"""Process faults: their specs, the encoder's lost count, the CAN rejoin protocol on the links
(a controller joining a running rig takes the rig's tick; a rig that restarts is rejoined with
its new counters and calibration), the metrics of a safe state after a restart; and the lines
that refuse what cannot run."""

from __future__ import annotations

import math

import can
import numpy as np
import pytest

from afc_hil.cli import main
from afc_hil.faults import FaultError, make_fault, parse_fault_option
from afc_hil.faults.spec import faults_from_json, faults_json
from afc_hil.review.fault_metrics import fault_metrics
from afc_hil.rig.can_link import JOIN_RETRY_FRAMES, CanControllerLink, CanRigLink
from afc_hil.rig.link import MODE_REBOOTING, MODE_RUN, MODE_SAFE, MODE_WAITING, RigStatus
from afc_hil.rig.restarts import RestartPlan
from afc_hil.sessions.data import SessionData
from plant_emulators.instruments.encoder import OpticalEncoder

PLANT, DT = "RotaryPendulum", 0.01
EXPERIMENT = "experiments/p97_rip_lqr.toml"
CALIBRATION = ((math.pi,), (0.25,))
STATUS = RigStatus(MODE_SAFE, True, 0, 0, 0)


def test_a_process_fault_lasts_its_down_time_and_names_its_node():
    f = parse_fault_option("controller_restart:controller:start_s=2,down_s=0.3")
    assert (f.start_s, f.duration_s, f.end_s, dict(f.params)) == (2.0, 0.3, 2.3, {"down_s": 0.3})
    assert make_fault("rig_restart", "rig", 1.0, 0.2).params["down_s"] == 0.2  # duration_s gives it
    assert make_fault("rig_restart", "rig", 1.0).params == {"down_s": 0.5, "encoder_counts": "lost"}
    assert faults_from_json(faults_json([f])) == (f,)
    for text, says in (("controller_restart:rig", "target must be 'controller'"),
                       ("rig_restart:rig:duration_s=1,down_s=2", "differ"),
                       ("rig_restart:rig:encoder_counts=some", "encoder_counts must be one of lost, kept"),
                       ("controller_restart:controller:down_s=-1", "down_s must be > 0")):
        with pytest.raises(FaultError, match=says):
            parse_fault_option(text)


def test_restart_windows_are_the_faults_ticks_and_may_not_overlap():
    plan = RestartPlan.of([make_fault("controller_restart", "controller", 1.0, params={"down_s": 0.25}),
                           make_fault("rig_restart", "rig", 0.5, params={"down_s": 0.1})], DT)
    assert [(w.first, w.end) for w in plan.controller] == [(100, 125)] and plan.exit_ticks() == (100,)
    assert [(w.first, w.end, w.counts_lost) for w in plan.rig] == [(50, 60, True)]
    assert plan.controller_down(124) and not plan.controller_down(125) and plan.controller_back(125)
    assert plan.rig_down(59) is not None and plan.rig_down(60) is None and plan.rig_back(60) is not None
    with pytest.raises(FaultError, match="overlap"):
        RestartPlan.of([make_fault("rig_restart", "rig", 1.0), make_fault("rig_restart", "rig", 1.2)], DT)


def test_an_encoder_power_cycled_counts_from_zero_at_the_same_edges():
    step = 2 * math.pi / 4096
    enc = OpticalEncoder(counts_per_rev=4096, start_reading=math.pi, initial_phase=0.5)
    enc.reset(np.random.default_rng(0))
    assert enc.read(1.0, 0.0) == 0 and enc.read(1.0 + 10.3 * step, 0.01) == 10
    enc.power_cycle()
    # zero where the disc stands (10.3 counts on); the next edges are where they were: 10.5, 9.5
    assert [enc.read(1.0 + x * step, 0.02) for x in (10.3, 10.6, 11.4, 9.6, 9.4)] == [0, 1, 1, 0, -1]
    assert enc.calibration() == (math.pi,)  # the rig reports the start value it always has


def _links(request):
    channel = f"proc-{request.node.name}"
    return CanRigLink(PLANT, can.Bus(interface="virtual", channel=channel)), \
        CanControllerLink(PLANT, can.Bus(interface="virtual", channel=channel))


def _tick(rig, k, join=False):
    if join:
        rig.send_join(k, CALIBRATION, STATUS)
    rig.send_measurement(k, (k, -k))


def test_a_controller_started_mid_run_takes_the_rigs_tick_from_the_join(request):
    rig, ctl = _links(request)
    for k in range(100, 100 + JOIN_RETRY_FRAMES):  # the rig runs on, the controller not joined yet
        _tick(rig, k)
    _tick(rig, 116, join=True)  # the rig's answer to a boot-up
    assert ctl.receive_calibration(2, 1.0) == CALIBRATION
    bootups = [f for f in ctl.take_frames() if f[1] == "tx" and f[4] == "ControllerHeartbeat"]
    assert len(bootups) == 2  # at its start, and again after 16 Sensors frames without a Join
    rig.wait_command(0.05)
    assert rig.join_due()  # the boot-ups reached the rig
    k, readings = ctl.receive_measurement(1.0)
    assert (k, readings) == (116, (116, -116))  # the Join's k, not the alive counter's 0
    assert ctl.status["watchdog"] == 1  # the Join's Status came before: it knows the rig is tripped
    ctl.send_command(k, 1234, True)
    (command,) = rig.wait_command(1.0)
    assert (command.tick, command.value, command.rearm) == (116 % 256, 1234, True) and not rig.join_due()
    for k in (117, 118):
        _tick(rig, k)
        assert ctl.receive_measurement(1.0)[0] == k


def test_a_sensors_frame_that_overtakes_the_calibration_is_answered_once_it_is_complete(request):
    rig, ctl = _links(request)
    rig.send_join(0, CALIBRATION, STATUS)
    rig.send_measurement(0, (0, 0))
    assert ctl.receive_calibration(2, 1.0) == CALIBRATION and ctl.receive_measurement(1.0)[0] == 0
    rig.bus.send(rig.codec.encode("Join", {"k": 7}))
    rig.send_measurement(7, (1, 2))  # before the calibration: bus timing sends frames in id order
    rig.send_calibration(CALIBRATION)
    assert ctl.receive_measurement(1.0) == (7, (1, 2))
    assert ctl.take_calibration() == CALIBRATION and ctl.take_calibration() is None


def test_after_a_rig_power_cycle_the_controller_rejoins_with_the_new_counters(request):
    rig, ctl = _links(request)
    _tick(rig, 0, join=True)
    assert ctl.receive_calibration(2, 1.0) == CALIBRATION
    for k in range(0, 40):  # counters far from 0 on both sides
        if k:
            _tick(rig, k)
        assert ctl.receive_measurement(1.0)[0] == k
        ctl.send_command(k, k, False)
        assert [c.tick for c in rig.wait_command(1.0)] == [k]
    rig.prepare_power_cycles(1)
    rig.power_cycle(60)  # the interface rebooted: alive counters from 0, no references
    new = ((0.5,), (0.0,))
    rig.send_join(60, new, STATUS)
    rig.send_measurement(60, (3, 4))
    assert ctl.receive_measurement(1.0) == (60, (3, 4))  # k from the Join, frames with counters from 0 accepted
    assert ctl.take_calibration() == new and ctl.joins == 2
    ctl.send_command(60, 99, False)
    assert [(c.tick, c.value) for c in rig.wait_command(1.0)] == [(60, 99)]  # the rig's fresh codec takes it
    assert rig.rejected == 0 and ctl.rejected == 0


def _actuator(modes, arrived, tripped):
    n = len(modes)
    return {"t": np.arange(n) * DT, "mode": np.asarray(modes, float), "command_arrived": np.asarray(arrived, float),
            "watchdog_tripped": np.asarray(tripped, float), "u_applied": np.zeros(n), "command": np.zeros(n)}


def test_safe_state_counts_a_reboot_and_the_waiting_after_it_but_not_the_wait_before_arming():
    W, R, B, S = MODE_WAITING, MODE_RUN, MODE_REBOOTING, MODE_SAFE
    modes = [W, W, R, R, B, B, B, W, R, R, S, S]
    arrived = [0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0]
    tripped = [0] * 10 + [1, 1]
    faults = faults_json([make_fault("rig_restart", "rig", 4 * DT, 3 * DT)])
    data = SessionData(channels={"/rig/actuator": _actuator(modes, arrived, tripped),
                                 "/reference": {"t": np.arange(12) * DT, "error": np.zeros(12)}},
                       metadata={"period_s": str(DT), "faults": faults})
    m = fault_metrics(data)
    assert m["safe_state_s"] == pytest.approx(6 * DT)  # 3 rebooting, 1 waiting again, 2 tripped
    assert m["time_to_detect_s"] == pytest.approx(0.0)  # the reboot is its own safe state, at once
    assert m["rejoin_time_s"] == pytest.approx(DT)  # back at tick 7, a command applied at tick 8


def test_what_cannot_run_is_refused_in_one_line(tmp_path, capsys):
    cases = [
        (["run", EXPERIMENT, "--backend", "python", "--duration", "1", "--fault", "rig_restart:rig:start_s=0.5"],
         "act on the bus or a node"),
        (["hil", EXPERIMENT, "--lockstep", "--transport", "virtual", "--duration", "1",
          "--fault", "controller_restart:controller:start_s=0.8,down_s=0.5"], "reaches the run's end"),
        (["hil", EXPERIMENT, "--duration", "1", "--fault", "rig_restart:rig:start_s=0.2,down_s=2.5"],
         "must be < 2 s"),
        (["rig", EXPERIMENT, "--session", str(tmp_path / "rig.mcap"),
          "--fault", "controller_restart:controller:start_s=0.5"], "restarted by 'afc-hil hil'"),
    ]
    for argv, says in cases:
        out = ["--out", str(tmp_path / "out")] if argv[0] in ("run", "hil") else []
        assert main([*argv, *out]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and says in err[0], (argv, err)


def test_an_experiment_files_faults_tables_give_the_same_process_faults(tmp_path):
    from afc_hil.experiment.loading import load_experiment

    path = tmp_path / "restart.toml"
    path.write_text(load_experiment(EXPERIMENT).text + '''
[[faults]]
kind = "controller_restart"
target = "controller"
start_s = 4.0
down_s = 0.3

[[faults]]
kind = "rig_restart"
target = "rig"
start_s = 6.0
duration_s = 0.2
encoder_counts = "kept"
''')
    exp = load_experiment(path)
    assert exp.faults == (parse_fault_option("controller_restart:controller:start_s=4,down_s=0.3"),
                          parse_fault_option("rig_restart:rig:start_s=6,down_s=0.2,encoder_counts=kept"))
    assert [(w.first, w.end) for w in RestartPlan.of(exp.faults, DT).rig] == [(600, 620)]

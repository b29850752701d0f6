"""Process faults on ``afc-hil hil``: the controller killed and restarted, the rig's electronics
rebooted (docs/faults.md, "Process"; docs/rig.md, "Rejoining").

Lockstep over ``virtual`` (both nodes threads of this process; the same ticks in every run):
the rig goes safe on the third tick of a controller restart, the new controller answers the
window's end tick, its commands are applied again only under ``--rearm``; a rig restart keeps
the plant moving with the amplifier off and, with the counts lost, the controller reads the
pendulum as hanging where it stands. Real time over slcan (two processes): the hil parent
SIGKILLs the controller, starts a new one, which rejoins; the rig is safe within 3 ticks of the
kill and applies the new controller's commands again.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hil_helpers import EXPERIMENTS, run_hil_subprocess
from afc_hil.cli import main
from afc_hil.rig.link import MODE_REBOOTING, MODE_RUN, MODE_SAFE
from afc_hil.sessions.mcap_log import read_session

EXPERIMENT = EXPERIMENTS / "p97_rip_lqr.toml"
DT = 0.01
KILL, DOWN = 4.0, 0.3  # lockstep: the window is ticks 400 ..< 430, after the catch
K_KILL, K_BACK, N = 400, 430, 500


def hil_lockstep(out: Path, *args: str) -> tuple[dict, object]:
    assert main(["hil", str(EXPERIMENT), "--lockstep", "--transport", "virtual", "--duration", "5",
                 "--out", str(out), *args]) == 0
    return json.loads((out / "metrics.json").read_text()), read_session(out / "session.mcap")


def ticks_of(channel) -> np.ndarray:
    return np.rint(channel["t"] / DT).astype(int)


def restart(out: Path, *args: str):
    return hil_lockstep(out, "--fault", f"controller_restart:controller:start_s={KILL},down_s={DOWN}", *args)


def test_a_killed_controller_leaves_the_rig_safe_and_without_rearm_the_new_one_is_not_applied(tmp_path, capsys):
    metrics, data = restart(tmp_path / "hil")
    rig = data.channel("/rig/actuator")
    assert np.array_equal(ticks_of(rig), np.arange(N))
    arrived, tripped, mode = rig["command_arrived"] > 0, rig["watchdog_tripped"] > 0, rig["mode"].astype(int)
    assert arrived[:K_KILL].all() and not arrived[K_KILL:K_BACK].any()  # the old one dies at its tick
    assert np.flatnonzero(tripped)[0] == K_KILL + 2  # safe on the third tick without a command
    assert arrived[K_BACK:].all() and (mode[K_BACK:] == MODE_SAFE).all()  # the new one answers; not re-armed
    assert (rig["command"][K_KILL + 2:] == rig["command"][K_KILL + 2]).all()  # the safe code, held
    faults = data.channel("/faults")
    assert list(faults["event"]) == ["start", "end"] and np.allclose(faults["t"], [K_KILL * DT, K_BACK * DT])
    assert metrics["time_to_detect_s"] == pytest.approx(0.02) and metrics["rejoin_time_s"] is None
    assert metrics["safe_state_s"] == pytest.approx((N - K_KILL - 2) * DT)
    assert (tmp_path / "hil" / "nodes" / "controller.1.mcap").exists()
    summaries = json.loads(data.metadata["node_summaries"])
    assert summaries["controller_instances"] == 2 and summaries["controller"]["joins"] == 1


def test_with_rearm_the_rejoined_controller_is_applied_from_the_windows_end_in_every_run(tmp_path, capsys):
    runs = [restart(tmp_path / f"hil{i}", "--rearm") for i in range(2)]
    (metrics, data), (_, again) = runs
    rig = data.channel("/rig/actuator")
    applied = (rig["mode"].astype(int) == MODE_RUN) & (rig["command_arrived"] > 0)
    assert applied[:K_KILL].all() and not applied[K_KILL:K_BACK].any() and applied[K_BACK:].all()
    new = read_session(tmp_path / "hil0" / "nodes" / "controller.1.mcap")
    assert ticks_of(new.channel("/controller/control"))[0] == K_BACK  # its first answer: the window's end tick
    assert int(applied[K_BACK:].sum()) == len(new.channel("/controller/control")["t"]) == N - K_BACK
    assert metrics["rejoin_time_s"] == 0.0 and metrics["safe_state_s"] == pytest.approx((K_BACK - K_KILL - 2) * DT)
    # the standard channels have no rows where no controller answered; the plant's are in /rig/plant_state
    state, plant = data.channel("/plant/state"), data.channel("/rig/plant_state")
    assert np.array_equal(ticks_of(state), np.r_[0:K_KILL, K_BACK:N]) and len(plant["t"]) == N
    assert np.array_equal(plant["pend_angle"][ticks_of(state)], state["pend_angle"])
    for channel in ("/rig/actuator", "/rig/plant_state", "/sensors"):  # lockstep: the same numbers twice
        for name, values in data.channel(channel).items():
            assert np.array_equal(values, again.channel(channel)[name], equal_nan=True), (channel, name)


@pytest.mark.parametrize("counts", ["lost", "kept"])
def test_a_rig_restart_moves_the_plant_on_with_the_amplifier_off(tmp_path, capsys, counts):
    metrics, data = hil_lockstep(tmp_path / "hil", "--fault",
                                 f"rig_restart:rig:start_s={KILL},down_s={DOWN},encoder_counts={counts}")
    rig, plant = data.channel("/rig/actuator"), data.channel("/rig/plant_state")
    mode = rig["mode"].astype(int)
    assert (mode[K_KILL:K_BACK] == MODE_REBOOTING).all() and (mode[K_BACK:] == MODE_RUN).all()
    assert len(set(rig["command"][K_KILL:K_BACK])) == 1 and not (rig["command_arrived"][K_KILL:K_BACK] > 0).any()
    assert np.ptp(plant["pend_angle"][K_KILL:K_BACK]) > 0  # the physics went on
    tx = data.channel("/can/tx")
    joins = ticks_of({"t": tx["t"][(tx["node"] == "rig") & (tx["decode"] == "Join")]})
    assert list(joins) == [0, K_BACK]  # the Join at power-on and when the rig is back
    sensors = data.channel("/sensors")
    k_sensors = ticks_of(sensors)
    assert K_BACK - 1 not in k_sensors and k_sensors[K_KILL] == K_BACK  # no frame while rebooting
    first_after = np.flatnonzero(k_sensors == K_BACK)[0]
    read, true = sensors["pend_angle"][first_after], plant["pend_angle"][K_BACK]
    step = 2 * math.pi / 4096
    if counts == "lost":  # the counter restarts at the start value (the hanging pendulum's) where it stands
        assert read == pytest.approx(sensors["pend_angle"][0], abs=step) and abs(read - true) > 1.0
    else:
        assert read == pytest.approx(true, abs=step)
    assert metrics["safe_state_s"] == pytest.approx((K_BACK - K_KILL) * DT)
    assert metrics["time_to_detect_s"] == 0.0 and metrics["rejoin_time_s"] == 0.0
    summaries = json.loads(data.metadata["node_summaries"])
    assert summaries["rig"]["rig_restarts"] == 1 and summaries["controller"]["joins"] == 2


def test_in_real_time_the_killed_controller_is_restarted_and_rejoins_over_slcan(tmp_path):
    out = tmp_path / "hil"
    done = run_hil_subprocess(EXPERIMENT, out, "--duration", "12", "--rearm", "--max-overruns", "10000",
                              "--fault", "controller_restart:controller:start_s=3,down_s=0.5")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    data = read_session(out / "session.mcap")
    faults = data.channel("/faults")
    assert list(faults["event"]) == ["start", "end"]
    k_kill, k_started = np.rint(faults["t"] / DT).astype(int)
    assert k_kill >= 300 and k_started >= k_kill + 50  # measured: the kill at 3 s, the new start 0.5 s later
    rig = data.channel("/rig/actuator")
    at = {k: i for i, k in enumerate(ticks_of(rig))}
    tripped = rig["watchdog_tripped"] > 0
    first_trip = min(k for k, i in at.items() if tripped[i] and k >= k_kill - 3)
    assert first_trip <= k_kill + 3  # safe within 3 ticks of the kill
    applied = (rig["mode"].astype(int) == MODE_RUN) & (rig["command_arrived"] > 0) & (ticks_of(rig) >= k_started)
    new_commands = read_session(out / "nodes" / "controller.1.mcap").channel("/can/tx")
    sent = int((new_commands["decode"] == "Command").sum())
    assert 0 < int(applied.sum()) <= sent  # the new controller's commands are applied again
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["time_to_detect_s"] <= 0.04 and metrics["safe_state_s"] > 0.5
    assert metrics["rejoin_time_s"] is not None and metrics["rejoin_time_s"] >= 0
    assert "recovery_time_s" in metrics
    summaries = json.loads(data.metadata["node_summaries"])
    assert summaries["controller_instances"] == 2 and summaries["controller_restarts"][0]["killed_s"] >= 3.0


def test_over_modbus_the_restarted_controller_reads_the_registers_and_is_applied_again(tmp_path, capsys):
    # no Join over Modbus: the rig's registers always hold the calibration and the tick (k mod 2**16)
    out = tmp_path / "hil"
    assert main(["hil", str(EXPERIMENTS / "p97_tank_iafc.toml"), "--transport", "modbus", "--lockstep", "--duration", "30",
                 "--rearm", "--out", str(out), "--fault", "controller_restart:controller:start_s=10,down_s=2"]) == 0
    rig = read_session(out / "session.mcap").channel("/rig/actuator")
    applied = (rig["mode"].astype(int) == MODE_RUN) & (rig["command_arrived"] > 0)
    k_kill, k_back = 40, 48  # 0.25 s ticks
    assert applied[:k_kill].all() and not applied[k_kill:k_back].any() and applied[k_back:].all()
    assert np.flatnonzero(rig["watchdog_tripped"] > 0)[0] == k_kill + 2
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["rejoin_time_s"] == 0.0 and metrics["time_to_detect_s"] == pytest.approx(0.5)

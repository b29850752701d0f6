"""The rig arms its watchdog at the controller's first valid command: a controller slow to set up
leaves the rig waiting (safe, its own mode, not a trip), never tripped; the nodes say ready only
once set up; a trip after arming is counted, in the summary, the warning and the metrics; no
first command within the start timeout is an error naming the controller; all_finite is about
the loop's signals, not a timing channel's "no command" marker.

Both nodes run as threads of this process in real time on python-can's virtual bus (the slow
setup is a ``started`` hook that sleeps, as a slow session open or real-time setup would)."""

from __future__ import annotations

import json
import threading
import time
import uuid
from pathlib import Path

import numpy as np
import pytest
from hil_helpers import EXPERIMENTS, run_hil_subprocess

from afc_hil.commands.rig import safe_state_warning
from afc_hil.review.metrics import all_finite
from afc_hil.rig.controller_node import ControllerConfig
from afc_hil.rig.link import MODE_RUN, MODE_WAITING, LinkError
from afc_hil.realtime.gc_control import gc_state_restored
from afc_hil.rig.nodes import LinkSpec, NodeHooks, run_controller, run_rig
from afc_hil.rig.rig_node import RigConfig
from afc_hil.rig.setup import RunSpec
from afc_hil.sessions.data import SessionData
from afc_hil.sessions.mcap_log import read_session

EXPERIMENT = EXPERIMENTS / "p97_rip_iafc_known.toml"
#: A watchdog limit far above a loaded machine's jitter (threads share the GIL here), far below
#: the ticks a controller late by the slow setup would miss.
WATCHDOG = 15
SLOW_SETUP_S = 1.0


def run_both(tmp_path: Path, rig_config: RigConfig, controller_started=lambda node: None,
             t0_waits_for_controller: bool = True, duration: float = 1.0, start_controller: bool = True):
    """Both nodes in real time (threads, virtual bus); the rig starts 0.5 s after the controller
    says ready (as afc-hil hil does), or at once when ``t0_waits_for_controller`` is False."""
    spec = RunSpec(EXPERIMENT, duration_s=duration)
    link = LinkSpec("virtual", f"afc-hil-test-{uuid.uuid4().hex}")
    rig_ready, ctl_ready = threading.Event(), threading.Event()
    results, errors = {}, {}

    def t0() -> int:
        if t0_waits_for_controller:
            assert ctl_ready.wait(60)
        return time.monotonic_ns() + 500_000_000

    def node(side, fn, config, hooks):
        try:
            results[side] = fn(spec, link, config, tmp_path / f"{side}.mcap", hooks)
        except Exception as exc:  # noqa: BLE001 - reported by the test
            errors[side] = exc
            rig_ready.set()

    rig_hooks = NodeHooks(ready=lambda address: rig_ready.set(), t0=t0, live_port=None)
    ctl_hooks = NodeHooks(ready=lambda address: ctl_ready.set(), started=controller_started, live_port=None)
    threads = [threading.Thread(target=node, args=("rig", run_rig, rig_config, rig_hooks), daemon=True)]
    with gc_state_restored():  # the real-time rig freezes this process's heap and turns collection off
        threads[0].start()
        assert rig_ready.wait(60)
        if start_controller:
            threads.append(threading.Thread(target=node, daemon=True,
                                            args=("controller", run_controller, ControllerConfig(realtime=False), ctl_hooks)))
            threads[1].start()
        for t in threads:
            t.join(120)
    return results, errors


def rig_config(**kw) -> RigConfig:
    return RigConfig(lockstep=False, watchdog_ticks=WATCHDOG, max_consecutive_overruns=10_000, cpu=None, **kw)


def test_a_controller_slow_to_set_up_says_ready_late_and_the_rig_arms_at_its_first_command(tmp_path):
    results, errors = run_both(tmp_path, rig_config(), controller_started=lambda node: time.sleep(SLOW_SETUP_S))
    assert not errors, errors
    rig = results["rig"]
    # ready came after the setup, so the rig's start found it answering: armed at once, never safe
    assert rig["armed_at_tick"] is not None and rig["armed_at_tick"] < WATCHDOG
    assert (rig["watchdog_trips"], rig["safe_ticks_after_arming"], rig["first_trip_tick"]) == (0, 0, None)
    assert safe_state_warning(rig) is None
    actuator = read_session(tmp_path / "rig.mcap").channel("/rig/actuator")
    assert not actuator["watchdog_tripped"].any()


def test_before_the_first_command_the_rig_waits_safe_in_its_own_mode_and_does_not_trip(tmp_path):
    # the rig starts without waiting for the controller, which sets up for 1 s: ~100 ticks waiting
    results, errors = run_both(tmp_path, rig_config(), controller_started=lambda node: time.sleep(SLOW_SETUP_S),
                               t0_waits_for_controller=False, duration=2.0)
    assert not errors, errors
    rig = results["rig"]
    armed = rig["armed_at_tick"]
    assert armed is not None and armed > 3 * WATCHDOG  # it waited far longer than the watchdog's limit
    assert rig["watchdog_trips"] == 0 and rig["safe_ticks_after_arming"] == 0
    actuator = read_session(tmp_path / "rig.mcap").channel("/rig/actuator")
    mode = actuator["mode"].astype(int)
    assert (mode[:armed] == MODE_WAITING).all() and mode[armed] == MODE_RUN
    assert not actuator["watchdog_tripped"].any() and not actuator["command_arrived"][:armed].any()


def test_no_first_command_within_the_start_timeout_is_an_error_naming_the_controller(tmp_path):
    results, errors = run_both(tmp_path, rig_config(start_timeout_s=0.3), start_controller=False, duration=5.0,
                               t0_waits_for_controller=False)
    assert isinstance(errors.get("rig"), LinkError), (results, errors)
    assert "controller node" in str(errors["rig"]) and "within 0.3 s" in str(errors["rig"])
    actuator = read_session(tmp_path / "rig.mcap").channel("/rig/actuator")
    assert len(actuator["t"]) == 30 and (actuator["mode"].astype(int) == MODE_WAITING).all()


def test_a_run_shorter_than_the_start_timeout_without_any_command_is_an_error_too(tmp_path):
    results, errors = run_both(tmp_path, rig_config(start_timeout_s=60), start_controller=False, duration=0.2,
                               t0_waits_for_controller=False)
    assert isinstance(errors.get("rig"), LinkError) and "in the whole run (20 ticks)" in str(errors["rig"])


def test_a_trip_after_arming_is_counted_and_warned(tmp_path):
    stopper = []

    def stop_later(node) -> None:  # the controller stops answering 0.5 s into the run
        stopper.append(threading.Timer(0.5 + 0.5, node.stop))
        stopper[0].start()

    results, errors = run_both(tmp_path, rig_config(), controller_started=stop_later, duration=2.0)
    assert not errors, errors
    rig = results["rig"]
    assert rig["watchdog_trips"] == 1 and rig["first_trip_tick"] > rig["armed_at_tick"]
    actuator = read_session(tmp_path / "rig.mcap").channel("/rig/actuator")
    tripped = actuator["watchdog_tripped"].astype(bool)
    assert rig["safe_ticks_after_arming"] == int(tripped.sum()) > 0
    assert rig["first_trip_tick"] == int(np.argmax(tripped))
    warning = safe_state_warning(rig)
    assert warning.startswith("warning: the rig was in the safe state for ")
    assert f"{rig['safe_ticks_after_arming']} of {rig['ticks']} ticks" in warning
    assert f"first trip at tick {rig['first_trip_tick']}" in warning


def test_hil_warns_and_its_metrics_carry_the_safe_state_after_a_trip(tmp_path):
    out = tmp_path / "hil"
    done = run_hil_subprocess(EXPERIMENT, out, "--duration", "1.5", "--max-overruns", "10000",
                              "--fault", "bus_stop:controller:start_s=0.5,duration_s=0.3")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    metrics = json.loads((out / "metrics.json").read_text())
    summary = json.loads(read_session(out / "session.mcap").metadata["node_summaries"])["rig"]
    assert metrics["safe_state_s"] == pytest.approx(summary["safe_s_after_arming"]) and metrics["safe_state_s"] > 0
    assert "warning: the rig was in the safe state" in done.stdout


def test_hil_without_a_trip_has_no_warning_and_safe_state_zero(tmp_path):
    out = tmp_path / "hil"
    done = run_hil_subprocess(EXPERIMENT, out, "--duration", "1", "--max-overruns", "10000", "--watchdog-ticks", "10")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["safe_state_s"] == 0.0 and "warning" not in done.stdout
    assert metrics["all_finite"] == 1


def test_all_finite_skips_the_timing_channels_no_command_marker():
    t = np.arange(3) * 0.01
    channels = {"/reference": {"t": t, "error": np.zeros(3)},
                "/timing": {"t": t, "command_latency_us": np.array([120.0, np.nan, 130.0])}}
    assert all_finite(SessionData(metadata={}, channels=channels)) == 1.0
    channels["/reference"]["error"] = np.array([0.0, np.nan, 0.0])
    assert all_finite(SessionData(metadata={}, channels=channels)) == 0.0

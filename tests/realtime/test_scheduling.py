"""realtime_setup: what it obtains, and its fallbacks (never an exception for a missing feature)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from afc_hil.realtime import realtime_setup
from afc_hil.realtime.scheduling import POLICY_NAMES


def refuse(*args, **kwargs):
    raise PermissionError(1, "Operation not permitted")


@pytest.fixture
def pins(monkeypatch):
    """Record the pinning asked for instead of pinning the test process."""
    asked: list[set[int]] = []
    monkeypatch.setattr(os, "sched_setaffinity", lambda pid, cpus: asked.append(set(cpus)))
    return asked


def test_fifo_refused_falls_back_and_says_so(monkeypatch, pins):
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    report = realtime_setup(lock_memory=False, freeze_gc=False)
    before = POLICY_NAMES[os.sched_getscheduler(0)]
    assert not report.fifo and report.policy == before
    assert f"SCHED_FIFO not permitted (PermissionError): running under {before}" in report.fallback
    assert "jitter" in report.fallback and report.fallback in report.summary()


def test_two_cores_or_more_pin_to_the_last_allowed(pins):
    allowed = sorted(os.sched_getaffinity(0))
    if len(allowed) < 2:
        pytest.skip("one core: nothing to pin")
    os_setscheduler = os.sched_setscheduler
    try:
        os.sched_setscheduler = refuse  # keep the test process under its own policy
        realtime_setup(lock_memory=False, freeze_gc=False)
    finally:
        os.sched_setscheduler = os_setscheduler
    assert pins == [{allowed[-1]}]


def test_a_core_that_does_not_exist_is_not_pinned_and_said(monkeypatch, pins):
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    missing = os.cpu_count()
    report = realtime_setup(cpu=missing, lock_memory=False, freeze_gc=False)
    assert pins == [] and f"core {missing} does not exist" in report.fallback


def test_a_failing_pin_is_said(monkeypatch):
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    monkeypatch.setattr(os, "sched_setaffinity", refuse)
    report = realtime_setup(cpu=min(os.sched_getaffinity(0)), lock_memory=False, freeze_gc=False)
    assert "failed (PermissionError" in report.fallback and "not pinned" in report.fallback


def test_no_scheduler_api_at_all_is_said(monkeypatch, pins):
    monkeypatch.delattr(os, "sched_setscheduler")
    report = realtime_setup(lock_memory=False, freeze_gc=False)
    assert not report.fifo and "SCHED_FIFO not available on this platform" in report.fallback


@pytest.mark.parametrize("kwargs, what", [({"priority": 0}, "priority"), ({"priority": 100}, "priority"),
                                          ({"cpu": -1}, "cpu"), ({"cpu": "1"}, "cpu")])
def test_bad_arguments_are_named(kwargs, what):
    with pytest.raises(ValueError, match=what):
        realtime_setup(**kwargs)


CHILD = """
import json, os, subprocess, sys
from afc_hil.realtime import realtime_setup
r = realtime_setup()
forked = subprocess.run([sys.executable, "-c", "import os; print(os.sched_getscheduler(0))"],
                        capture_output=True, text=True, check=True).stdout
print(json.dumps({"policy": r.policy, "priority": r.priority, "cpus": list(r.cpu_affinity),
                  "kernel_policy": os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK,
                  "kernel_cpus": sorted(os.sched_getaffinity(0)), "frozen": r.gc_frozen_objects,
                  "locked": r.memory_locked, "fallback": r.fallback, "forked_policy": int(forked)}))
"""


def test_the_report_is_what_the_kernel_says_in_a_real_process():
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert got["policy"] == POLICY_NAMES[got["kernel_policy"]] and got["cpus"] == got["kernel_cpus"]
    assert got["frozen"] > 0
    if got["policy"] == "SCHED_FIFO":
        assert got["priority"] == 50 and "SCHED_FIFO" not in got["fallback"]
        assert got["forked_policy"] == os.SCHED_OTHER  # reset on fork: the writer is not real-time
    else:
        assert "SCHED_FIFO not permitted" in got["fallback"]
    if len(os.sched_getaffinity(0)) >= 2 and "not pinned" not in got["fallback"]:
        assert len(got["cpus"]) == 1


def test_fifo_not_asked_is_said(pins):
    report = realtime_setup(fifo=False, pin=False, lock_memory=False, freeze_gc=False)
    assert not report.fifo and "SCHED_FIFO not requested: running under" in report.fallback
    assert pins == []


HELPER = """
import json, os, threading
from afc_hil.realtime import helper_thread_setup, realtime_setup
tick = realtime_setup(freeze_gc=False)
out = {}
def helper():
    other = min(set(range(os.cpu_count())) - set(tick.cpu_affinity) or {0})
    h = helper_thread_setup(tick, cpu=other)
    out.update(policy=h.policy, priority=h.priority, cpus=list(h.cpu_affinity), other=other)
t = threading.Thread(target=helper); t.start(); t.join()
out.update(tick_policy=tick.policy, tick_priority=tick.priority,
           tick_now=os.sched_getparam(0).sched_priority)
print(json.dumps(out))
"""


def test_a_helper_thread_runs_one_priority_below_the_tick():
    got = json.loads(subprocess.run([sys.executable, "-c", HELPER], capture_output=True, text=True,
                                    check=True).stdout)
    assert got["policy"] == got["tick_policy"]
    assert got["tick_now"] == got["tick_priority"]  # the helper's setup did not touch the tick's thread
    assert got["cpus"] == [got["other"]]  # moved off the tick's core it had inherited
    if got["tick_policy"] == "SCHED_FIFO":
        assert got["priority"] == got["tick_priority"] - 1

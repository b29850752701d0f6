"""Garbage collection kept to idle time."""

from __future__ import annotations

import gc

import pytest

from afc_hil.realtime import (Pacer, PacerConfig, SimulatedClock, automatic_gc_disabled,
                              collect_if_idle, freeze_heap)


@pytest.fixture
def collections():
    """The generations collected while the test runs (gc.callbacks)."""
    seen: list[int] = []

    def note(phase, info):
        if phase == "start":
            seen.append(info["generation"])

    gc.callbacks.append(note)
    yield seen
    gc.callbacks.remove(note)


def pacer_after_tick(work_ns: int) -> Pacer:
    clock = SimulatedClock()
    pacer = Pacer(PacerConfig(period_s=0.01, spin_margin_s=0.0), clock=clock)
    pacer.start(t0_ns=0)
    pacer.wait(0)
    clock.advance(work_ns)
    pacer.finish(0)
    return pacer


def test_collects_generation_0_when_the_budget_fits(collections):
    with automatic_gc_disabled():
        assert collect_if_idle(pacer_after_tick(1_000_000), budget_s=0.002)  # ~9 ms left
    assert collections == [0]


def test_does_not_collect_when_the_next_deadline_is_too_near(collections):
    with automatic_gc_disabled():
        assert not collect_if_idle(pacer_after_tick(9_000_000), budget_s=0.002)  # ~1 ms left
    assert collections == []


def test_automatic_gc_disabled_restores_the_previous_state():
    assert gc.isenabled()
    with automatic_gc_disabled():
        assert not gc.isenabled()
    assert gc.isenabled()


def test_freeze_heap_moves_start_up_objects_to_the_permanent_generation():
    try:
        frozen = freeze_heap(disable=False)
        assert frozen == gc.get_freeze_count() > 0 and gc.isenabled()
    finally:
        gc.unfreeze()


def test_the_collectors_state_is_restored_after_a_block_that_froze_and_disabled_it():
    from afc_hil.realtime.gc_control import gc_state_restored

    assert gc.isenabled() and gc.get_freeze_count() == 0
    with gc_state_restored():
        freeze_heap()  # as a real-time node in a thread of this process does
        assert not gc.isenabled() and gc.get_freeze_count() > 0
    assert gc.isenabled() and gc.get_freeze_count() == 0
    gc.disable()
    try:
        with gc_state_restored():
            gc.enable()
        assert not gc.isenabled()  # as it was
    finally:
        gc.enable()

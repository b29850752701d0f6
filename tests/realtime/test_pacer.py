"""The pacer on a simulated clock: deadlines, sleep-then-spin, overruns, missed ticks, halts."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from afc_hil.realtime import DropNewestQueue, Pacer, PacerConfig, SimulatedClock

PERIOD_NS = 10_000_000  # 100 Hz
T0 = 123_456_789


def make_pacer(grace: int = 0, n: int = 3, margin_s: float = 0.0005, period_s: float = 0.01,
               oversleep_ns: int = 0) -> tuple[Pacer, SimulatedClock]:
    clock = SimulatedClock(start_ns=T0 - 1_000_000, read_cost_ns=100, oversleep_ns=oversleep_ns)
    pacer = Pacer(PacerConfig(period_s=period_s, spin_margin_s=margin_s, grace_ticks=grace,
                              max_consecutive_overruns=n), clock=clock)
    pacer.start(t0_ns=T0)
    return pacer, clock


def tick(pacer: Pacer, clock: SimulatedClock, k: int, work_ns: int):
    pacer.wait(k)
    clock.advance(work_ns)
    return pacer.finish(k)


def run_pattern(pacer: Pacer, clock: SimulatedClock, overrun: list[bool], start: int = 0) -> None:
    for i, late in enumerate(overrun):
        tick(pacer, clock, start + i, PERIOD_NS + 1 if late else PERIOD_NS // 2)


def test_deadlines_are_t0_plus_k_periods_exactly_up_to_a_million_ticks():
    pacer, _ = make_pacer()
    ks = np.arange(10**6 + 1, dtype=np.int64)
    deadlines = np.array([pacer.deadline_ns(int(k)) for k in ks], dtype=np.int64)
    assert np.array_equal(deadlines, T0 + ks * PERIOD_NS)


def test_ticks_driven_to_a_million_wake_on_their_deadline():
    pacer, clock = make_pacer(margin_s=0.0)
    for k in range(0, 10**6 + 1, 1000):
        record = tick(pacer, clock, k, 50_000)
        assert record.scheduled_ns == T0 + k * PERIOD_NS
        assert 0 <= record.lateness_ns <= clock.read_cost_ns
    assert pacer.overruns == 0


def test_a_period_not_a_whole_number_of_ns_does_not_drift():
    pacer, _ = make_pacer(period_s=1 / 3)
    exact = Fraction(repr(1 / 3)) * 10**9
    for k in (1, 2, 3, 10**6, 10**9):
        assert 0 <= T0 + k * exact - pacer.deadline_ns(k) < 1


def test_wait_sleeps_to_the_margin_then_spins_to_the_deadline():
    pacer, clock = make_pacer(margin_s=0.0005)
    lateness = pacer.wait(0)
    # one sleep, ending 500 us before the deadline; then the spin reaches it
    assert clock.sleeps == [1_000_000 - 500_000]  # the clock stood 1 ms before the deadline
    assert 0 <= lateness <= clock.read_cost_ns


def test_a_sleep_overshooting_the_margin_reports_its_lateness():
    pacer, clock = make_pacer(margin_s=0.0005, oversleep_ns=800_000)
    lateness = pacer.wait(0)
    assert 300_000 <= lateness <= 300_000 + 2 * clock.read_cost_ns
    record = pacer.finish(0)
    assert record.lateness_ns == lateness and pacer.overruns == 0


def test_a_tick_that_runs_longer_than_its_period_is_an_overrun():
    pacer, clock = make_pacer()
    fine = tick(pacer, clock, 0, PERIOD_NS - 10_000)
    long = tick(pacer, clock, 1, PERIOD_NS + 1)
    assert (fine.overruns_so_far, long.overruns_so_far) == (0, 1)
    assert long.exec_ns > PERIOD_NS
    assert (pacer.overruns, pacer.missed) == (1, 0)


def test_lateness_plus_execution_past_the_next_deadline_is_an_overrun():
    pacer, clock = make_pacer(margin_s=0.0005, oversleep_ns=600_000)  # woken ~100 us late
    record = tick(pacer, clock, 0, PERIOD_NS - 50_000)  # ends ~50 us after the next deadline
    assert record.exec_ns < PERIOD_NS and record.overruns_so_far == 1


def test_a_tick_reached_more_than_a_period_late_is_missed_and_the_loop_catches_up():
    pacer, clock = make_pacer()
    tick(pacer, clock, 0, 2 * PERIOD_NS + 5)  # a stall: ticks 1 and 2 are reached late
    sleeps_before = len(clock.sleeps)
    late1 = tick(pacer, clock, 1, 1_000)
    late2 = tick(pacer, clock, 2, 1_000)
    on_time = tick(pacer, clock, 3, 1_000)
    assert len(clock.sleeps) == sleeps_before + 1  # ticks 1 and 2 ran at once, back to back
    assert late1.lateness_ns > PERIOD_NS and late2.lateness_ns <= PERIOD_NS
    assert pacer.missed == 1  # tick 1 (woken after tick 2's deadline)
    assert pacer.overruns == 2  # ticks 0 and 1; tick 2 ended before tick 3's deadline
    assert on_time.lateness_ns <= clock.read_cost_ns


def test_overruns_in_the_grace_period_are_counted_but_do_not_halt():
    pacer, clock = make_pacer(grace=10, n=3)
    run_pattern(pacer, clock, [True] * 10)
    assert pacer.overruns == 10 and pacer.halt is None
    run_pattern(pacer, clock, [True, True], start=10)  # the streak counts from tick 10
    assert pacer.halt is None
    run_pattern(pacer, clock, [True], start=12)
    assert pacer.halt is not None and pacer.halt.tick == 12


@pytest.mark.parametrize("pattern, halts", [
    ([True] * 3, True),
    ([True] * 2, False),
    ([True, False] * 3, False),  # three overruns, never two in a row
    ([True, True, False, True, True, False], False),
    ([False, True, True, False, True, True, True], True),
])
def test_halt_after_n_consecutive_overruns_only(pattern, halts):
    pacer, clock = make_pacer(grace=0, n=3)
    run_pattern(pacer, clock, pattern)
    assert pacer.overruns == sum(pattern)
    assert (pacer.halt is not None) == halts
    if halts:
        assert pacer.halt.tick == len(pattern) - 1 and pacer.halt.consecutive_overruns == 3
        assert "3 consecutive overruns" in pacer.halt.reason


def test_run_stops_on_the_halt_and_queues_every_record():
    pacer, clock = make_pacer(grace=2, n=2)
    records = DropNewestQueue(100)
    ran = pacer.run(lambda k: clock.advance(2 * PERIOD_NS), n_ticks=50, records=records)
    assert ran == 4  # ticks 0, 1 in grace; 2 and 3 halt
    rows = records.drain()
    assert [r.tick for r in rows] == [0, 1, 2, 3]
    assert [r.overruns_so_far for r in rows] == [1, 2, 3, 4]


def test_ticks_must_increase_and_pair_wait_with_finish():
    pacer, clock = make_pacer()
    tick(pacer, clock, 0, 1)
    with pytest.raises(ValueError, match="ticks must increase"):
        pacer.wait(0)
    pacer.wait(1)
    with pytest.raises(ValueError, match="finish"):
        pacer.finish(2)


def test_time_left_before_the_next_deadline():
    pacer, clock = make_pacer(margin_s=0.0)
    tick(pacer, clock, 0, 4_000_000)
    assert 6_000_000 - 5 * clock.read_cost_ns <= pacer.time_left_ns() <= 6_000_000


@pytest.mark.parametrize("kwargs, what", [
    ({"period_s": 0.0}, "period_s"),
    ({"period_s": float("nan")}, "period_s"),
    ({"period_s": 0.01, "spin_margin_s": 0.01}, "spin_margin_s"),
    ({"period_s": 0.01, "grace_ticks": -1}, "grace_ticks"),
    ({"period_s": 0.01, "max_consecutive_overruns": 0}, "max_consecutive_overruns"),
])
def test_bad_configuration_is_named(kwargs, what):
    with pytest.raises(ValueError, match=what):
        PacerConfig(**kwargs)


def test_waiting_before_start_is_an_error():
    pacer = Pacer(PacerConfig(period_s=0.01), clock=SimulatedClock())
    with pytest.raises(RuntimeError, match="start"):
        pacer.wait(0)

"""The alive rule (afc_hil/can/alive.py) case by case, on the alive counter of a frame without a
tick (mod 16) and on the tick of a Command (mod 256, its alive bound to tick mod 16); and the
property that a rejected frame never makes a later frame of the real sender be rejected."""

import copy

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.can.alive import AliveCheck, bound_alive
from afc_hil.can.errors import AliveNotTickError, FrameError, RepeatedAliveError, StaleAliveError

FRAME_ID = 0x080


class Receiver:
    """One frame id at an :class:`AliveCheck`: ``send(c)`` offers counter ``c`` (the alive value,
    or a Command's tick with its bound alive), returns the reason or None if accepted."""

    def __init__(self, modulus: int) -> None:
        self.modulus, self.check = modulus, AliveCheck()

    def send(self, counter: int, alive: int | None = None) -> str | None:
        counter %= self.modulus
        if self.modulus == 16:
            args = (counter if alive is None else alive, None)
        else:
            args = (bound_alive(counter) if alive is None else alive, (counter, self.modulus))
        try:
            self.check.check(FRAME_ID, args[0], "F", args[1])
        except FrameError as err:
            return err.reason
        return None

    def state(self):
        return copy.deepcopy(self.check.tracks)


@pytest.fixture(params=[16, 256], ids=["alive", "tick"])
def rx(request):
    return Receiver(request.param)


def test_the_first_frame_is_accepted_whatever_its_counter(rx):
    assert rx.send(11) is None and rx.send(12) is None


@pytest.mark.parametrize("step", [1, 2, 3])
def test_steps_of_one_to_three_are_accepted_and_become_the_reference(rx, step):
    assert rx.send(5) is None and rx.send(5 + step) is None
    assert rx.send(5 + step) == "repeated_alive"  # the reference moved there
    assert rx.send(5 + step + 1) is None


def test_a_repeat_is_rejected_and_changes_nothing(rx):
    rx.send(5)
    before = rx.state()
    assert rx.send(5) == "repeated_alive"
    assert rx.state() == before


@pytest.mark.parametrize("step", [4, 8, -1, -2])
def test_behind_or_beyond_the_window_is_stale_and_the_reference_is_kept(rx, step):
    rx.send(5)
    assert rx.send(5 + step) == "stale_alive"
    assert rx.check.tracks[FRAME_ID].last == 5 and rx.check.tracks[FRAME_ID].candidate == (5 + step) % rx.modulus
    assert rx.send(6) is None


def test_the_window_wraps_at_the_modulus(rx):
    top = rx.modulus - 1
    assert rx.send(top - 1) is None and rx.send(top + 2) is None  # top, 0 lost: step 3 over the wrap
    assert rx.send(top + 3) is None


def test_a_real_break_costs_the_confirming_pair_and_no_more(rx):
    rx.send(0)
    assert [rx.send(c) for c in (7, 8, 9, 10)] == ["stale_alive", "stale_alive", None, None]


def test_after_the_pair_the_first_frame_may_fit_the_adopted_reference_by_one_to_three(rx):
    rx.send(0)
    rx.send(7), rx.send(8)
    assert rx.send(11) is None  # 9, 10 lost after the pair
    assert rx.send(1) == "stale_alive"  # the old reference is gone once a frame was accepted


def test_a_repeat_of_the_adopted_frame_is_a_repeat(rx):
    rx.send(0)
    rx.send(7), rx.send(8)
    before = rx.state()
    assert rx.send(8) == "repeated_alive" and rx.state() == before


def test_a_foreign_pair_leaves_the_real_sender_its_place_and_is_dropped_by_its_next_frame(rx):
    rx.send(0)
    assert [rx.send(c) for c in (9, 10)] == ["stale_alive", "stale_alive"]  # adopted
    assert rx.send(1) is None  # the accepted reference was kept beside it
    assert rx.send(11) == "stale_alive" and rx.send(2) is None


def test_a_command_whose_alive_is_not_its_tick_mod_16_is_rejected_and_changes_nothing():
    rx = Receiver(256)
    rx.send(40)
    before = rx.state()
    for tick, alive in ((41, 10), (40, 9), (41, 0), (200, 3)):
        assert rx.send(tick, alive) == "alive_not_tick"
    assert rx.state() == before
    assert rx.send(41) is None  # and the next command is accepted: 41, alive 9
    with pytest.raises(AliveNotTickError, match="alive counter 4 is not tick 42 mod 16 \\(10\\)"):
        rx.check.check(FRAME_ID, 4, "Command", (42, 256))


def test_the_tick_tells_apart_what_the_alive_counter_cannot():
    """Ticks 16 apart have one alive value: on the tick, 16 ahead is out of the window."""
    rx = Receiver(256)
    rx.send(40)
    assert rx.send(57) == "stale_alive"  # alive 9 = 41's
    with pytest.raises(StaleAliveError, match="tick 24, expected 41..43"):
        rx.check.check(FRAME_ID, 8, "Command", (24, 256))
    with pytest.raises(RepeatedAliveError, match="tick 40 repeats"):
        rx.check.check(FRAME_ID, 8, "Command", (40, 256))


def frame_streams(modulus: int):
    """The real sender's counters (steps of 1..3: up to 2 frames lost) with well-formed foreign
    frames between them: runs of 1 to 3 counters in sequence from anywhere (for a Command with
    any alive too: None is the bound one), as the first counter and (step, foreign (counter,
    alive) pairs) slots."""
    alive = st.none() if modulus == 16 else st.one_of(st.none(), st.none(), st.integers(0, 15))
    run = st.tuples(st.integers(0, modulus - 1), st.integers(1, 3), alive).map(
        lambda r: [((r[0] + i) % modulus, r[2]) for i in range(r[1])])
    foreign = st.lists(run, max_size=3).map(lambda runs: [f for r in runs for f in r])
    slot = st.tuples(st.integers(1, 3), foreign)
    return st.tuples(st.integers(0, modulus - 1), st.lists(slot, min_size=1, max_size=60))


@pytest.mark.parametrize("modulus", [16, 256])
@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_a_rejected_frame_never_makes_a_later_frame_of_the_real_sender_be_rejected(modulus, data):
    """Whatever well-formed frames come between, the real sender's frames are all accepted while
    no foreign frame has been (one accepted is one that fits the real sender's place: it moves
    it, and is what a forger would need; none of the rejected ones may)."""
    start, slots = data.draw(frame_streams(modulus))
    rx = Receiver(modulus)
    assert rx.send(start) is None
    counter, foreign_accepted = start, False
    for step, foreign in slots:
        counter = (counter + step) % modulus
        split = data.draw(st.integers(0, len(foreign)))
        for c, alive in foreign[:split]:
            foreign_accepted |= rx.send(c, alive) is None
        verdict = rx.send(counter)
        if not foreign_accepted:
            assert verdict is None, (counter, rx.check.tracks)
        for c, alive in foreign[split:]:
            foreign_accepted |= rx.send(c, alive) is None

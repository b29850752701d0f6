"""The rig's watchdog: waiting (safe, not a trip) until the first command, then safe after exactly
``limit_ticks`` ticks without a command, out only on re-arm; the alive window it is tied to."""

import pytest

from afc_hil.can.alive import MAX_DELTA_ALIVE
from afc_hil.rig.watchdog import WATCHDOG_TICKS, Watchdog

SAFE = 32768  # a 16-bit DAC's code of 0 V


def test_holds_the_last_command_until_the_limit_then_goes_safe() -> None:
    wd = Watchdog(SAFE, limit_ticks=3)
    assert wd.decide(40000) == 40000
    assert [wd.decide(None), wd.decide(None)] == [40000, 40000]  # two missing: the DAC holds
    assert not wd.tripped
    assert wd.decide(None) == SAFE  # the third: safe
    assert wd.tripped and wd.trips == 1


def test_a_command_in_between_resets_the_count() -> None:
    wd = Watchdog(SAFE, limit_ticks=3)
    for command in (1, None, None, 2, None, None, 3):
        wd.decide(command)
    assert not wd.tripped and wd.missing == 0


def test_only_an_explicit_rearm_leaves_the_safe_state() -> None:
    wd = Watchdog(SAFE, limit_ticks=3)
    wd.decide(1)
    for _ in range(3):
        wd.decide(None)
    assert wd.decide(1234) == SAFE  # a valid command is not a re-arm
    assert wd.tripped
    assert wd.decide(1234, rearm=True) == 1234
    assert not wd.tripped


def test_limit_must_be_positive() -> None:
    with pytest.raises(ValueError, match="limit_ticks"):
        Watchdog(SAFE, limit_ticks=0)


def test_before_the_first_command_it_waits_safe_without_tripping_then_arms_at_it() -> None:
    wd = Watchdog(SAFE, limit_ticks=3)
    assert [wd.decide(None) for _ in range(45)] == [SAFE] * 45  # a slow controller: no trip
    assert not wd.armed and not wd.tripped and wd.trips == 0 and wd.safe
    assert wd.decide(40000) == 40000 and wd.armed and not wd.safe
    assert [wd.decide(None), wd.decide(None), wd.decide(None)] == [40000, 40000, SAFE]
    assert wd.trips == 1


def test_the_alive_window_is_the_watchdog_limit() -> None:
    # N < limit lost commands cost only themselves (docs/rig.md, "The alive counter")
    assert MAX_DELTA_ALIVE == WATCHDOG_TICKS

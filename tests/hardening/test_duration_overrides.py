"""Every duration override (a sweep's duration_s, reproduce's plan, hil's --duration) goes
through prepared_run, which caps it as ``afc-hil run --duration`` is capped: > 0, finite and at
most MAX_TICKS ticks, one line naming it, before any plant is made."""

from __future__ import annotations

import math

import pytest

from afc_hil.experiment.loading import MAX_TICKS, ExperimentError, load_experiment
from afc_hil.experiment.runner import prepared_run, run_experiment
from tests.sweeps.helpers import EXPERIMENTS


@pytest.mark.parametrize("duration, wrong", [(MAX_TICKS * 0.01 * 10, "a run keeps every tick in memory"),
                                             (0.0, "must be > 0 s and finite"), (math.inf, "must be > 0 s and finite"),
                                             (math.nan, "must be > 0 s and finite")])
def test_a_duration_override_beyond_what_a_run_holds_is_one_line(duration, wrong):
    exp = load_experiment(EXPERIMENTS / "p97_rip_lqr.toml")
    with pytest.raises(ExperimentError, match=rf"p97_rip_lqr.toml: duration .*{wrong}"):
        with prepared_run(exp, duration=duration):
            pass


def test_a_duration_override_within_the_cap_runs():
    data = run_experiment(load_experiment(EXPERIMENTS / "p97_rip_lqr.toml"), duration=0.05)
    assert len(data.channels["/control"]["t"]) == 5


def test_an_override_is_bounded_in_the_run_s_own_condition_only():
    """1e5 s is 1e7 ticks at the implementation's 10 ms (the most a run holds) but 1e8 at the
    ideal 1 ms: a run of the implementation is not refused for the ideal condition's period."""
    exp = load_experiment(EXPERIMENTS / "p97_rip_iafc.toml")
    duration = MAX_TICKS * 0.01
    with prepared_run(exp, conditions="implementation", duration=duration) as (loop, _):
        assert loop.n_ticks == MAX_TICKS
    with pytest.raises(ExperimentError, match=r"ticks of 0.001 s in 'ideal'"):
        with prepared_run(exp, conditions="ideal", duration=duration):
            pass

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

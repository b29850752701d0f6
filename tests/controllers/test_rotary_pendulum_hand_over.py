"""The hand-over a lab would use (issue 10): the supervisor catches only near upright, coming
up, with the base nearly at rest; the swing-up brings the base to rest while it pumps; every
run starts from its own seeded release; and on the rig the catch is gentle over the tip loads."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from afc_hil.controllers.base import CONTROLLERS, ConfigError, Reference
from afc_hil.controllers.rotary_pendulum.prior import PendulumPrior
from afc_hil.controllers.rotary_pendulum.supervisor import SupervisorParams
from afc_hil.controllers.rotary_pendulum.swing_up import SwingUpParams, energy_swing_up, swing_up_voltage
from afc_hil.experiment.conditions import Release

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _feed(controller, base_angles, pend_angles):
    for k, (q, p) in enumerate(zip(base_angles, pend_angles)):
        controller.update(k, k * 0.01, {"pend_angle": p, "base_angle": q}, Reference())


def test_no_catch_while_the_base_turns_fast_and_a_catch_once_it_is_nearly_at_rest():
    fast = CONTROLLERS.get("rip_lqr")(period=0.01)
    _feed(fast, [0.0, 0.05, 0.10], [0.35, 0.32, 0.29])  # coming up at 3 rad/s, base at 5 rad/s
    assert fast.phase == "swing_up" and math.isnan(fast.caught_at_s)
    slow = CONTROLLERS.get("rip_lqr")(period=0.01)
    _feed(slow, [0.0, 0.01, 0.02], [0.35, 0.32, 0.29])  # the same, base at 1 rad/s
    assert slow.phase == "balance" and slow.caught_at_s == pytest.approx(0.02)


def test_a_pendulum_leaving_upright_is_not_caught_unless_the_base_rate_is_unbounded():
    gate = SupervisorParams()
    leaving, coming = (0.2, 2.0, 0.0, 0.0), (0.2, -2.0, 0.0, 0.0)
    assert not gate.catch_gate(leaving) and gate.catch_gate(coming)
    papers = SupervisorParams(catch_base_rate_rad_s=math.inf)  # [P97]'s angle-only catch
    assert papers.catch_gate(leaving) and papers.catch_gate((0.2, 2.0, 0.0, 40.0))
    with pytest.raises(ConfigError, match="catch_base_rate_rad_s"):
        SupervisorParams(catch_base_rate_rad_s=0.0)


def test_energy_base_is_the_energy_law_minus_the_base_pd():
    prior, x = PendulumPrior(), (2.9, 0.4, 0.7, 1.3)
    law = SwingUpParams(law="energy_base", k_base_angle=0.2, u_max_energy_base_v=1000.0)
    energy = SwingUpParams(law="energy", u_max_v=1000.0)
    expected = energy_swing_up(energy, prior, x) - 0.2 * 0.7 - law.k_base_rate * 1.3
    assert swing_up_voltage(law, prior, x) == pytest.approx(expected)
    assert abs(swing_up_voltage(SwingUpParams(law="energy_base"), prior, (3.1, 0.0, 0.0, 50.0))) == 2.0  # clipped


def test_the_release_is_seeded_within_its_spread_and_differs_between_seeds():
    release = Release("pend_angle", "pend_rate", angle_spread=0.05, rate_spread=0.1)
    x0 = {"pend_angle": math.pi, "pend_rate": 0.0, "base_angle": 0.0}
    draws = [release.released(x0, seed) for seed in range(20)]
    assert release.released(x0, 3) == draws[3]
    assert all(abs(d["pend_angle"] - math.pi) <= 0.05 and abs(d["pend_rate"]) <= 0.1 for d in draws)
    assert len({d["pend_angle"] for d in draws}) == 20 and all(d["base_angle"] == 0.0 for d in draws)


@pytest.mark.parametrize("tip_mass", [0.0, 0.05, 0.1, 0.15])
def test_on_the_rig_the_catch_is_gentle_and_kept_over_the_tip_loads(tip_mass):
    from afc_hil.reproduction.sweep import Job, run_job

    job = Job(EXPERIMENTS / "p97_rip_lqr.toml", "implementation", "water", disturbance_params=(("tip_mass", tip_mass),))
    m = run_job(job).metrics
    # before issue 10 the base turned at up to 7.4 rad/s at the catch over these loads
    assert m["catch_time_s"] < 4.0
    assert abs(m["catch_base_rate_rad_s"]) < 3.2
    assert m["falls"] == 0 and m["balanced"]

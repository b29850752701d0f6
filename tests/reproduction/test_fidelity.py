"""Falls are counted and break "keeps balance"; each claim gets a verdict per protocol, with the
strength range over which it stays what it is and the spread of the catch (issue 10)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from afc_hil.reproduction.claims import Run, evaluate, keeps_balance_metrics, load_claims, rule
from afc_hil.reproduction.fidelity import catch_table, claim_fidelity
from afc_hil.reproduction.plan import SweepSpec
from afc_hil.reproduction.sweep import Job, replicate_seeds, run_job

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
IAFC, LQR = EXPERIMENTS / "p97_rip_iafc.toml", EXPERIMENTS / "p97_rip_lqr.toml"
#: A real run that falls after the catch and is balanced again at the end: IAFC started in balance,
#: bolts at 14 mm rms (3.5 times the default), seed 1 (found by searching the sweeps' cells).
FALLING = Job(IAFC, "implementation", "bolts", "balance_only", (("bolt_wobble_rms", 0.014),), seed=1)


@pytest.fixture(scope="module")
def falling_run():
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.experiment.runner import run_experiment
    from afc_hil.reproduction.sweep import with_disturbance_params, with_release, with_variant

    exp = load_experiment(FALLING.experiment)
    exp = with_release(with_disturbance_params(with_variant(exp, FALLING.variant), "bolts", FALLING.disturbance_params),
                       FALLING.variant)
    return run_experiment(exp, conditions="implementation", disturbance="bolts", seed=FALLING.seed)


def test_falls_counts_the_excursions_above_half_a_radian_after_the_catch_has_settled(falling_run):
    from afc_hil.review.metrics import compute_metrics

    m = compute_metrics(falling_run)
    state = falling_run.channel("/plant/state")
    angle = np.abs(np.remainder(state["pend_angle"] + np.pi, 2 * np.pi) - np.pi)[state["t"] >= m["window_start"] - 1e-12]
    above = angle > 0.5
    assert m["falls"] == np.count_nonzero(np.diff(above.astype(int)) == 1) + int(above[0]) >= 1
    assert m["max_abs_angle_after_catch"] == pytest.approx(float(angle.max())) and m["max_abs_angle_after_catch"] > 2.0


def test_a_run_with_a_fall_does_not_keep_balance_though_it_counts_as_balanced():
    m = run_job(FALLING).metrics
    assert m["falls"] >= 1 and m["balanced"]  # "balanced" reads the last 2 s: it misses the fall
    run = Run("rip_iafc", "implementation", "bolts")
    lines = rule("keeps_balance", run=str(run)).evaluate({run: m})
    assert lines[0].passed is False
    no_fall = [ln for ln in lines if "falls" in ln.text]
    assert no_fall and no_fall[0].passed is False
    assert keeps_balance_metrics(m) is False
    assert rule("fails", run=str(run)).evaluate({run: m})[0].passed is True


@pytest.fixture(scope="module")
def small_reproduction():
    """LQR with water: the main run and a 3-level tip-mass sweep, 2 seeds, both protocols."""
    jobs = []
    for variant in ("", "balance_only"):
        for i, seed in enumerate(replicate_seeds(1, 2)):
            jobs.append(Job(LQR, "implementation", "water", variant, seed=seed, replicate=i))
            jobs += [Job(LQR, "implementation", "water", variant, (("tip_mass", lv),), seed=seed, replicate=i)
                     for lv in (0.0, 0.1, 0.2)]
    return [run_job(j) for j in jobs]


@pytest.fixture
def claim(tmp_path):
    (tmp_path / "c.toml").write_text('[[claims]]\nid = "T-1"\npaper = "test"\ntext = "LQR keeps the water"\n'
                                     'rule = { rule = "keeps_balance", run = "rip_lqr/implementation/water" }\n')
    return load_claims(tmp_path)[0]


def test_each_protocol_gets_its_verdict_with_k_of_n(small_reproduction, claim):
    [fid] = claim_fidelity(small_reproduction, (claim,), sweeps=())
    assert [p.protocol for p in fid.protocols] == ["paper", "balance"] and fid.pendulum
    for p, variant in zip(fid.protocols, ("", "balance_only")):
        cells = [r.metrics for r in small_reproduction if r.job.variant == variant and not r.job.disturbance_params]
        kept = sum(keeps_balance_metrics(m) for m in cells)
        assert p.verdict.seed_count == f"{kept}/2"
        assert p.verdict.verdict == ("holds" if kept == 2 else "fails")


def test_the_range_is_the_levels_around_the_default_with_the_default_verdict(small_reproduction, claim):
    sweep = SweepSpec("RotaryPendulum", "water", "tip_mass", "kg", (0.0, 0.1, 0.2))
    [fid] = claim_fidelity(small_reproduction, (claim,), sweeps=(sweep,))
    assert {r.protocol for r in fid.ranges} == {"paper", "balance"}
    for rng in fid.ranges:
        variant = "" if rng.protocol == "paper" else "balance_only"
        for level, verdict, count in rng.per_level:
            cell = [r.metrics for r in small_reproduction if r.job.variant == variant
                    and dict(r.job.disturbance_params).get("tip_mass") == level]
            kept = sum(keeps_balance_metrics(m) for m in cell)
            assert count == f"{kept}/2" and verdict == ("holds" if kept == 2 else "fails")
        assert rng.default == 0.1
        same = [lv for lv, v, _ in rng.per_level if v == rng.verdict]
        if rng.lo is not None:
            assert rng.lo <= 0.1 <= rng.hi and {rng.lo, rng.hi} <= set(same)
            assert all(v == rng.verdict for lv, v, _ in rng.per_level if rng.lo <= lv <= rng.hi)


def test_the_catch_table_gives_the_spread_over_the_seeds(small_reproduction):
    table = {(s.protocol, s.level): s for s in catch_table(small_reproduction)}
    cell = table[("paper", 0.2)]
    runs = [r.metrics for r in small_reproduction if not r.job.variant and dict(r.job.disturbance_params).get("tip_mass") == 0.2]
    times = [m["catch_time_s"] for m in runs if not math.isnan(m["catch_time_s"])]
    assert cell.n == 2 and (cell.spread["catch_time_s"] == (min(times), max(times)) if times
                            else math.isnan(cell.spread["catch_time_s"][0]))
    assert table[("balance", None)].spread["catch_time_s"] == (0.0, 0.0)  # started in balance: caught at once

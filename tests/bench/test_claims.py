"""Claims' verdicts come from the metrics, by the rules in afc_hil.reproduction.claims."""

from __future__ import annotations

import math

import pytest

from afc_hil.reproduction.claims import BOLTS, CLAIMS, IDEAL, PUMP, WATER, Run, evaluate, evaluate_all, runs_needed

CLAIM = {c.id: c for c in CLAIMS}

GOOD_BALANCE = {"balanced": True, "saturated_fraction": 0.0, "base_drift": 0.1, "base_excursion_final": 0.05, "all_finite": 1.0, "falls": 0.0,
                "mean_u": 0.05, "base_rate_final": 0.01, "time_to_first_saturation": math.nan}


def lqr_results(bolts_balanced: bool, water_saturated: float) -> dict:
    return {
        Run("rip_lqr"): GOOD_BALANCE,
        Run("rip_lqr", disturbance=BOLTS): {**GOOD_BALANCE, "balanced": bolts_balanced},
        Run("rip_lqr", disturbance=WATER): {**GOOD_BALANCE, "saturated_fraction": water_saturated},
    }


def test_claim_1_holds_only_when_lqr_fails_with_both_disturbances():
    assert evaluate(CLAIM["P97-1"], lqr_results(False, 0.2)).verdict == "holds"
    # a faithful rig: the LQR survives the bolts (models.md A.12) -> the claim fails
    verdict = evaluate(CLAIM["P97-1"], lqr_results(True, 0.2))
    assert verdict.verdict == "fails"
    assert any(ln.text.strip() == "balanced[rip_lqr/implementation/bolts] = yes (want no)" and ln.passed is False
               for ln in verdict.lines)
    # saturation of 5 % exactly is not "fails"; 6 % is
    assert evaluate(CLAIM["P97-1"], lqr_results(False, 0.05)).verdict == "fails"
    assert evaluate(CLAIM["P97-1"], lqr_results(False, 0.06)).verdict == "holds"


def test_missing_run_is_not_measured_not_passed():
    results = lqr_results(False, 0.2)
    del results[Run("rip_lqr", disturbance=WATER)]
    verdict = evaluate(CLAIM["P97-1"], results)
    assert verdict.verdict == "not measured" and "rip_lqr/implementation/water" in verdict.reason


def test_claim_3_limit_within_6s_treats_never_as_failure():
    base = {Run("rip_afl"): GOOD_BALANCE}
    hit = {**base, Run("rip_afl", disturbance=BOLTS): {**GOOD_BALANCE, "time_to_first_saturation": 4.2}}
    late = {**base, Run("rip_afl", disturbance=BOLTS): {**GOOD_BALANCE, "time_to_first_saturation": 7.5}}
    never = {**base, Run("rip_afl", disturbance=BOLTS): GOOD_BALANCE}
    assert [evaluate(CLAIM["P97-3"], r).verdict for r in (hit, late, never)] == ["holds", "fails", "fails"]


def _pendulum_all(robust: set[str]) -> dict:
    results = {}
    for c in ("rip_lqr", "rip_fl", "rip_afl", "rip_iafc", "rip_iafc_known", "rip_dafc_fl", "rip_dafc_lqr"):
        for d in ("nominal", BOLTS, WATER):
            ok = c in robust or d == "nominal"
            results[Run(c, disturbance=d)] = {**GOOD_BALANCE, "balanced": ok}
    return results


def test_claim_7_needs_dafc_lqr_to_be_the_only_robust_bounded_design():
    assert evaluate(CLAIM["P97-7"], _pendulum_all({"rip_dafc_lqr"})).verdict == "holds"
    # the LQR is as robust on the bench: "the only design" fails
    verdict = evaluate(CLAIM["P97-7"], _pendulum_all({"rip_dafc_lqr", "rip_lqr"}))
    assert verdict.verdict == "fails"
    assert any(ln.text.startswith("  not (rip_lqr also has all of it)") and ln.passed is False for ln in verdict.lines)


def _tank(fl_nom, fl_pump, iafc_nom, iafc_pump, beta_err):
    return {Run("tank_fl"): {"iae": fl_nom, "overshoot": 0.0}, Run("tank_fl", disturbance=PUMP): {"iae": fl_pump, "overshoot": 0.0},
            Run("tank_iafc"): {"iae": iafc_nom}, Run("tank_iafc", disturbance=PUMP): {"iae": iafc_pump,
                                                                                  "beta_hat_relative_error": beta_err}}


def test_claim_8_with_the_feasibility_numbers_of_models_md_b5():
    # B.5, implementation: FL 212.3 nominal / 61.9 pump, IAFC 52.9 / 44.0, beta_hat on its floor (50 % off)
    assert evaluate(CLAIM["P97-8"], _tank(212.3, 61.9, 52.9, 44.0, 0.5)).verdict == "holds"
    # IAFC 5 % better than FL nominally is not "better" (10 % rule)
    assert evaluate(CLAIM["P97-8"], _tank(212.3, 61.9, 202.0, 44.0, 0.5)).verdict == "fails"
    # parameters that converged break the last part
    assert evaluate(CLAIM["P97-8"], _tank(212.3, 61.9, 52.9, 44.0, 0.02)).verdict == "fails"


def _ball(fc_impl_overshoot):
    # models.md C.7: FC ideal IAE 16.9, settles 1.2 s; with the offset FC IAE 33.4, never settles, e_ss 1.4;
    # DAFC IAE 22.1, settles in ~3 s, e_ss 0.6, the same overshoot 22 %
    return {
        Run("ballbeam_fuzzy", IDEAL): {"iae": 16.9, "overshoot": 0.0, "settling_time": 1.2, "steady_state_error": 0.0},
        Run("ballbeam_fuzzy"): {"iae": 33.4, "overshoot": fc_impl_overshoot, "settling_time": math.nan,
                                "steady_state_error": 1.4},
        Run("ballbeam_dafc"): {"iae": 22.1, "overshoot": 0.22, "settling_time": 3.0, "steady_state_error": 0.6},
    }


def test_claim_9_fails_on_overshoot_as_models_md_c7_predicts():
    verdict = evaluate(CLAIM["P97-9"], _ball(0.22))
    assert verdict.verdict == "fails"
    failed = [ln.text for ln in verdict.lines[1:] if ln.passed is False]
    assert len(failed) == 1 and failed[0].strip().startswith("overshoot[ballbeam_dafc")
    assert evaluate(CLAIM["P97-9"], _ball(0.30)).verdict == "holds"


def test_h13_rule_reads_tracking_and_estimation():
    good = {"all_finite": 1.0, "max_abs_pole_angle": 0.5, "max_abs_error_after_10s": 0.02, "estimation_error_max": 0.005}
    assert evaluate(CLAIM["H13"], {Run("cartpole_dfls", IDEAL): good}).verdict == "holds"
    # D.7: the velocity estimation error stays at 0.02-0.1 rad/s
    bad = {**good, "estimation_error_max": 0.05}
    assert evaluate(CLAIM["H13"], {Run("cartpole_dfls", IDEAL): bad}).verdict == "fails"
    assert evaluate(CLAIM["H13-printed"], {Run("cartpole_dfls", IDEAL): good}).verdict == "not measured"


def test_every_claim_names_its_runs():
    runs = runs_needed()
    assert Run("cartpole_dfls", IDEAL, variant="printed") in runs
    assert {r.controller for r in runs} >= {"rip_dafc_lqr", "tank_iafc", "ballbeam_dafc"}
    assert all(v.verdict == "not measured" for v in evaluate_all({}))


def _fl(peak_from_catch: float) -> dict:
    nominal = {**GOOD_BALANCE, "base_rate_final": 1.2, "mean_u": -0.3}
    # the window (from 1 s after the catch) sees 0.6 V; the catch transient is what [P97] calls the peak
    ideal = {**GOOD_BALANCE, "max_abs_u": 0.6, "max_abs_u_balance": peak_from_catch}
    return {Run("rip_fl"): nominal, Run("rip_fl", IDEAL): ideal}


def test_claim_2_reads_the_input_peak_from_the_catch_on():
    assert evaluate(CLAIM["P97-2"], _fl(6.0)).verdict == "holds"
    verdict = evaluate(CLAIM["P97-2"], _fl(4.9))
    assert verdict.verdict == "fails"
    assert verdict.lines[-1].text.strip() == "max_abs_u_balance[rip_fl/ideal/nominal] = 4.9 (want above 5)"


def test_ratio_lines_say_the_rule_in_words():
    verdict = evaluate(CLAIM["P97-8"], _tank(212.3, 61.9, 52.9, 44.0, 0.5))
    texts = [ln.text.strip() for ln in verdict.lines]
    assert "iae[tank_iafc/implementation/pump] = 44 (want at most 1.3 × iae[tank_fl/implementation/pump] = " \
           "1.3 × 61.9 = 80.47)" in texts


def test_failed_checks_skip_what_a_not_wants_to_fail():
    from afc_hil.reproduction.report import failed_checks

    verdict = evaluate(CLAIM["P97-7"], _pendulum_all({"rip_dafc_lqr", "rip_lqr"}))
    # only "rip_lqr also has all of it" is wrong; the other designs' inner failures are what the claim wants
    assert failed_checks(verdict) == ["not (rip_lqr also has all of it)"]


def test_rig_volts_per_base_rate_is_the_steady_torque_balance():
    # (N K_t/R_m)(k_a u - N K_b w) = b0 w with A.12's constants: N 6, K_t = K_b 0.045, R_m 2, k_a 2.4, b0 2e-3
    from afc_hil.reproduction.report import rig_volts_per_base_rate

    motor_gain, emf = 6 * 0.045 / 2.0, 6 * 0.045
    assert rig_volts_per_base_rate() == pytest.approx((2e-3 / motor_gain + emf) / 2.4, rel=1e-12)


def test_a_claim_on_repeated_runs_holds_only_under_every_seed_and_says_how_many():
    # the LQR loses the bolts under one seed of three (the paper's outcome), keeps the water under all
    bolts = [{**GOOD_BALANCE, "balanced": b} for b in (True, False, True)]
    water = [{**GOOD_BALANCE, "saturated_fraction": 0.2}] * 3
    results = {Run("rip_lqr"): GOOD_BALANCE, Run("rip_lqr", disturbance=BOLTS): bolts,
               Run("rip_lqr", disturbance=WATER): water}
    verdict = evaluate(CLAIM["P97-1"], results)
    assert (verdict.verdict, verdict.seeds, verdict.seeds_holding, verdict.seed_count) == ("fails", 3, 1, "1/3")
    texts = [ln.text.strip() for ln in verdict.lines]
    assert "balanced[rip_lqr/implementation/bolts] = yes, no, yes (want no) [1/3 seeds]" in texts
    assert "saturated_fraction[rip_lqr/implementation/water] = 0.2 (want above 0.05) [3/3 seeds]" in texts
    # the single-seed nominal run stands for every seed and prints no count
    assert "balanced[rip_lqr/implementation/nominal] = yes (want yes)" in texts
    every = {**results, Run("rip_lqr", disturbance=BOLTS): [{**GOOD_BALANCE, "balanced": False}] * 3}
    assert evaluate(CLAIM["P97-1"], every).seed_count == "3/3" and evaluate(CLAIM["P97-1"], every).verdict == "holds"


def test_seeds_are_paired_by_index_through_not():
    # DAFC-LQR robust under every seed; the LQR under seeds 1 and 2 only: "the only design" holds under seed 3
    results = _pendulum_all({"rip_dafc_lqr"})
    results[Run("rip_lqr", disturbance=BOLTS)] = [{**GOOD_BALANCE, "balanced": b} for b in (True, True, False)]
    results[Run("rip_lqr", disturbance=WATER)] = [GOOD_BALANCE] * 3
    verdict = evaluate(CLAIM["P97-7"], results)
    assert (verdict.verdict, verdict.seed_count) == ("fails", "1/3")
    assert any(ln.text.startswith("  not (rip_lqr also has all of it) [1/3 seeds]") for ln in verdict.lines)


def test_runs_with_different_seed_counts_are_not_compared():
    results = lqr_results(False, 0.2)
    results[Run("rip_lqr", disturbance=BOLTS)] = [results[Run("rip_lqr", disturbance=BOLTS)]] * 2
    results[Run("rip_lqr", disturbance=WATER)] = [results[Run("rip_lqr", disturbance=WATER)]] * 3
    verdict = evaluate(CLAIM["P97-1"], results)
    assert verdict.verdict == "not measured" and "different numbers of seeds" in verdict.reason
    assert evaluate(CLAIM["P97-1"], {**results, Run("rip_lqr", disturbance=BOLTS): []}).verdict == "not measured"


def test_replicate_seeds_are_the_files_then_derived_deterministically():
    from afc_hil.reproduction.sweep import replicate_seeds

    seeds = replicate_seeds(1, 3)
    assert seeds[0] == 1 and len(set(seeds)) == 3 and seeds == replicate_seeds(1, 3)
    assert all(0 <= s < 2**31 for s in seeds) and replicate_seeds(2, 3)[1:] != seeds[1:]
    assert replicate_seeds(1, 5)[:3] == seeds  # more seeds extend, never reshuffle
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        replicate_seeds(-1, 3)

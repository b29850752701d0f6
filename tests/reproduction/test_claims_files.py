"""The claims, their rules, the variants and the plan's tables are data files read by one
engine: the project's files give the claims' check trees, a user's claims file about a
user's experiment is evaluated the same way, and a malformed file is one line naming the
file and the key."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from afc_hil.reproduction.claims import (CLAIMS, AllOf, AnyOf, Not, Ratio, Run, Threshold, claims_for, evaluate,
                                         load_claims, rule)
from afc_hil.reproduction.data_files import PROJECT_CLAIMS_DIR, ClaimsFileError, read_claims_data

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
BOLTS, WATER = "bolts", "water"


def test_the_project_claims_are_read_from_the_claims_folder_beside_the_experiments():
    assert PROJECT_CLAIMS_DIR == EXPERIMENTS / "claims"
    assert [c.id for c in CLAIMS] == [f"P97-{i}" for i in range(1, 10)] + ["H13", "H13-printed"]
    assert {Path(c.source).name for c in CLAIMS} == {"papers.toml"}


def test_p97_1_is_the_tree_the_rules_describe():
    lqr, bolts, water = Run("rip_lqr"), Run("rip_lqr", disturbance=BOLTS), Run("rip_lqr", disturbance=WATER)

    def fails(run):  # a fall after the catch fails too (issue 10: "balanced" reads the last 2 s only)
        return AnyOf((Threshold(run, "balanced", "==", False), Threshold(run, "saturated_fraction", ">", 0.05),
                      Not(Threshold(run, "falls", "==", 0.0), f"a fall [{run}]")),
                     f"fails [{run}]")

    expected = AllOf((Threshold(lqr, "balanced", "==", True), Threshold(lqr, "base_excursion_final", "<", 0.5),
                      Threshold(lqr, "all_finite", "==", 1.0), fails(bolts), fails(water)))
    assert next(c for c in CLAIMS if c.id == "P97-1").rule == expected


def test_p97_7_says_no_other_design_has_the_property_and_p97_9_reads_ratios():
    p97_7 = next(c for c in CLAIMS if c.id == "P97-7").rule
    assert p97_7.parts[0].label == "LQR-like and robust [rip_dafc_lqr]"
    assert [type(p) for p in p97_7.parts[1:]] == [Not] * 6
    assert p97_7.parts[1].label == "rip_lqr also has all of it"
    assert p97_7.parts[1].part == rule("lqr_like_and_robust", controller="rip_lqr")
    p97_9 = next(c for c in CLAIMS if c.id == "P97-9").rule
    assert p97_9.parts[0] == Threshold(Run("ballbeam_fuzzy", "ideal"), "settling_time", "<", math.inf)
    assert p97_9.parts[2] == Ratio(Run("ballbeam_dafc"), Run("ballbeam_fuzzy"), "settling_time", "<=", 0.9)


def test_the_h13_rule_holds_on_a_tracking_run_and_names_its_checks():
    run = Run("cartpole_dfls", "ideal")
    good = {"all_finite": 1.0, "max_abs_pole_angle": 0.3, "max_abs_error_after_10s": 0.01, "estimation_error_max": 0.001}
    h13 = next(c for c in CLAIMS if c.id == "H13")
    verdict = evaluate(h13, {run: good})
    assert verdict.verdict == "holds"
    assert verdict.lines[0].text == "bounded, tracks, estimates converge [cartpole_dfls/ideal/nominal]"
    assert evaluate(h13, {run: {**good, "estimation_error_max": 0.05}}).verdict == "fails"


def _user_folder(tmp_path: Path) -> Path:
    """A user's experiments folder: the project's tank file under a name of its own, and a claims file."""
    shutil.copy(EXPERIMENTS / "p97_tank_iafc.toml", tmp_path / "my_tank.toml")
    (tmp_path / "claims").mkdir()
    (tmp_path / "claims" / "mine.toml").write_text('''
[rules.tracks_within]
doc = "my own rule: the IAE below a bound"
params = ["run"]
label = "tracks within [{run}]"
all_of = [ { metric = "iae", op = "<", value = 1e9, run = "{run}" }, { rule = "no_saturation", run = "{run}" } ]

[[claims]]
id = "MY-1"
paper = "mine"
text = "My tank run tracks, without saturating for long."
rule = { rule = "tracks_within", run = "tank_iafc/implementation/nominal" }

[[claims]]
id = "MY-2"
paper = "mine"
text = "My tank run has no error at all (it cannot hold)."
[claims.rule]
all_of = [ { metric = "iae", op = "<", value = 0.0, run = "tank_iafc/implementation/nominal", source = "[mine]" } ]
''')
    return tmp_path


def test_a_user_claims_file_about_a_user_experiment_is_evaluated_on_its_run(tmp_path):
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.experiment.runner import run_experiment
    from afc_hil.review.metrics import compute_metrics

    folder = _user_folder(tmp_path)
    claims = claims_for(folder)
    assert [c.id for c in claims] == ["MY-1", "MY-2"]  # the user's own claims only
    metrics = compute_metrics(run_experiment(load_experiment(folder / "my_tank.toml"), "implementation", "nominal",
                                             duration=20.0))
    results = {Run("tank_iafc"): metrics}
    mine = evaluate(claims[0], results)
    assert mine.verdict == ("holds" if metrics["saturated_fraction"] <= 0.01 else "fails")
    assert mine.lines[0].text == "tracks within [tank_iafc/implementation/nominal]"
    assert mine.lines[1].text.strip() == f"iae[tank_iafc/implementation/nominal] = {metrics['iae']:.4g} (want below 1e+09)"
    impossible = evaluate(claims[1], results)
    assert impossible.verdict == "fails" and impossible.lines[1].passed is False
    assert evaluate(claims[1], {}).verdict == "not measured"


def test_an_experiments_folder_without_claims_gets_the_projects(tmp_path):
    assert claims_for(tmp_path) == CLAIMS


def _bad(tmp_path: Path, text: str, name: str = "bad.toml") -> str:
    folder = tmp_path / "claims"
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(text)
    with pytest.raises(ClaimsFileError) as info:
        load_claims(folder)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(folder / name))
    return message


_CLAIM = '[[claims]]\nid = "X"\npaper = "mine"\ntext = "t"\n'


@pytest.mark.parametrize("body, key, problem", [
    ('rule = { all_of = [ { rule = "balanced", run = "a" }, { rule = "balancd", run = "a" } ] }',
     "claims[0].rule.all_of[1]", "unknown rule 'balancd'"),
    ('rule = { metric = "iae", op = "=<", value = 1.0, run = "a" }', "claims[0].rule.op", "unknown operator '=<'"),
    ('rule = { metric = "iae", op = "<", value = "small", run = "a" }', "claims[0].rule.value", "must be"),
    ('rule = { metric = "iae", op = "<", value = 1.0, run = "a/b/c/d/e" }', "claims[0].rule.run", "a run is"),
    ('rule = { rule = "keeps_balance" }', "claims[0].rule", "takes the parameters ['run']"),
    ('rule = { metric = "iae", op = "<", run = "a" }', "claims[0].rule", "needs 'value'"),
    ('rule = { not = { rule = "balanced", run = "a" }, lable = "x" }', "claims[0].rule", "unknown key 'lable'"),
])
def test_a_malformed_claim_is_one_line_naming_the_file_and_the_key(tmp_path, body, key, problem):
    message = _bad(tmp_path, _CLAIM + body + "\n")
    assert f": {key}: " in message and problem in message


def test_syntax_errors_unknown_sections_and_duplicates_are_one_line_too(tmp_path):
    assert ": (syntax): " in _bad(tmp_path, "[[claims]\nid = 1\n")
    assert ": claimz: unknown section" in _bad(tmp_path, "[[claimz]]\nid = 'x'\n")
    message = _bad(tmp_path, _CLAIM + 'rule = { rule = "balanced", run = "a" }\n' * 1
                   + _CLAIM + 'rule = { rule = "balanced", run = "a" }\n')
    assert ": claims[1].id: claim id 'X' given twice" in message
    assert ": rules.balanced: defined twice" in _bad(tmp_path, '[rules.balanced]\nmetric = "x"\nop = "<"\nvalue = 1\nrun = "{run}"\n')


def test_a_malformed_variant_or_sweep_names_its_key(tmp_path):
    from afc_hil.reproduction.plan import sweeps_of
    from afc_hil.reproduction.sweep import variants_of

    (tmp_path / "v.toml").write_text('[variants.rip_lqr.fast]\nlabel = "x"\ncontroler_params = { a = 1 }\n'
                                     '[[sweeps]]\nplant = "P"\ndisturbance = "d"\nparameter = "p"\nunit = "m"\nlevels = []\n')
    data = read_claims_data([tmp_path])
    with pytest.raises(ClaimsFileError, match=r"v\.toml: variants\.rip_lqr\.fast: unknown key 'controler_params'"):
        variants_of(data)
    with pytest.raises(ClaimsFileError, match=r"v\.toml: sweeps\[0\]\.levels: must be a non-empty array"):
        sweeps_of(data)


def test_the_projects_variants_and_tables_come_from_the_files():
    import tomllib

    from afc_hil.reproduction.plan import REPLICATED, REPLICATES, SWEEPS
    from afc_hil.reproduction.sweep import REPORT_VARIANTS, STATIC_TILT_RAD, VARIANTS

    plan = tomllib.loads((PROJECT_CLAIMS_DIR / "plan.toml").read_text())
    assert REPLICATES == plan["replication"]["seeds"]
    assert REPLICATED == {(r["plant"], r["conditions"], r["disturbance"]) for r in plan["replication"]["runs"]}
    assert [s.levels for s in SWEEPS] == [tuple(s["levels"]) for s in plan["sweeps"]]
    # variant sets are shared by include: the pendulum alternatives are the same objects' values everywhere
    assert VARIANTS["rip_lqr"]["static_tilt"] == VARIANTS["rip_dafc_lqr"]["static_tilt"]
    assert set(VARIANTS["rip_iafc_known"]) == {"static_tilt", "delay_1", "identified_prior", "balance_only"}
    # protocol (b) of every pendulum design: the same variant, started in balance near upright
    assert all(VARIANTS[c]["balance_only"] == VARIANTS["rip_lqr"]["balance_only"]
               for c in ("rip_fl", "rip_afl", "rip_iafc", "rip_iafc_known", "rip_dafc_fl", "rip_dafc_lqr"))
    assert VARIANTS["rip_lqr"]["balance_only"].initial["pend_angle"] == 0.0
    assert VARIANTS["rip_lqr"]["fast_q"].controller_params["q_diag"] == (100.0, 10.0, 0.5, 0.1)
    assert REPORT_VARIANTS["cartpole_dfls"] == ("printed",)
    assert STATIC_TILT_RAD == pytest.approx(0.03)

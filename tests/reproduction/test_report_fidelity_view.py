"""The report's columns and blocks of the fidelity engine's records (both protocols, the
strength ranges, the catch), rendered from the engine's own record types."""

from __future__ import annotations

import math

import pytest

fidelity = pytest.importorskip("afc_hil.reproduction.fidelity")

from afc_hil.reproduction.claims import evaluate, load_claims, parse_run  # noqa: E402
from afc_hil.reproduction.claims_view import claim_section, claims_table, verdict_cell  # noqa: E402
from afc_hil.reproduction.doc import Doc  # noqa: E402
from afc_hil.reproduction.fidelity_view import catch_rows, catch_section, table_header  # noqa: E402
from afc_hil.reproduction.why import WhyContext  # noqa: E402

CLAIM = ('[[claims]]\nid = "X-1"\npaper = "P97"\ntext = "small error"\n'
         'rule = { metric = "rmse", op = "<", value = 1.0, run = "rip_lqr/implementation/bolts" }\n')


@pytest.fixture
def records(tmp_path):
    (tmp_path / "c.toml").write_text(CLAIM)
    claim = load_claims(tmp_path)[0]
    run = parse_run("rip_lqr/implementation/bolts")
    paper = evaluate(claim, {run: ({"rmse": 0.5}, {"rmse": 0.5})})
    balance = evaluate(claim, {run: ({"rmse": 0.5}, {"rmse": 2.0})})
    span = fidelity.VerdictRange("paper", "bolt_wobble_rms", "m", 0.004, "holds", 0.004, 0.01,
                                 ((0.004, "holds", "2/2"), (0.01, "holds", "2/2"), (0.02, "fails", "0/2")))
    catch = fidelity.CatchStats("rip_lqr", "implementation", "bolts", "paper", "", None, 2,
                                {"catch_time_s": (2.5, 2.6), "catch_base_rate_rad_s": (-0.4, -0.3),
                                 "catch_pend_rate_rad_s": (2.2, 2.2), "falls": (0.0, 1.0)})
    f = fidelity.ClaimFidelity(claim, True, (fidelity.ProtocolVerdict("paper", "from hanging", paper),
                                             fidelity.ProtocolVerdict("balance", "balance only", balance)),
                               (span,), (catch,))
    return claim, paper, f, catch


def test_the_claims_table_has_a_column_per_further_protocol_and_the_ranges(records):
    claim, paper, f, _ = records
    doc = Doc()
    claims_table(doc, [paper], {claim.id: f})
    assert table_header({claim.id: f}) == ["balance only", "strength range (same verdict)"]
    row = next(line for line in doc.md[-1].splitlines() if line.startswith("| [X-1]"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2] == "✔ holds 2/2" and cells[3] == "◐ partly 1/2"
    assert cells[4] == "paper: holds over bolt_wobble_rms 0.004–0.01 m"
    assert 'class="verdict partly"' in doc.html[-1] and 'class="verdict holds"' in doc.html[-1]


def test_a_claims_section_gives_both_protocols_its_range_by_level_and_its_catch(records, tmp_path):
    claim, paper, f, _ = records
    doc = Doc()
    claim_section(doc, paper, {}, WhyContext({}, {}, {}), tmp_path, f)
    md = "\n".join(doc.md)
    assert "| balance only | ◐ partly 1/2 |" in md and "protocols give different verdicts" in md
    assert "0.004: holds 2/2, 0.01: holds 2/2, 0.02: fails 0/2" in md
    assert "holds for bolt_wobble_rms 0.004–0.01 m (default 0.004)" in md  # the range with its default
    assert "| paper | rip_lqr | implementation | bolts | default | 2 | 2.5–2.6 | −0.4 … −0.3 | 2.2 | 0–1 |" in md
    assert verdict_cell(f.protocols[1].verdict).css == "verdict partly"


def test_the_catch_of_every_cell_is_folded_and_unmeasured_metrics_show_a_dash(records):
    *_, catch = records
    unmeasured = fidelity.CatchStats("rip_fl", "implementation", "water", "balance", "tip_mass", 0.12, 1,
                                     {"catch_time_s": (math.nan, math.nan)})
    doc = Doc()
    catch_section(doc, [catch, unmeasured])
    assert any("<details><summary>The catch statistics of the 2 cells" in h for h in doc.html)
    assert catch_rows([unmeasured])[0][4:] == ["tip_mass = 0.12", "1", "—", "—", "—", "—"]
    empty = Doc()
    catch_section(empty, [])
    assert empty.md == [] and empty.html == []


def test_the_ranges_cell_names_each_protocols_verdict_once(records):
    from afc_hil.reproduction.fidelity_view import ranges_text

    claim, paper, f, _ = records
    tip = fidelity.VerdictRange("paper", "tip_mass", "kg", 0.1, "holds", 0.0, 0.15, ((0.0, "holds", "2/2"),))
    gone = fidelity.VerdictRange("balance", "tip_mass", "kg", 0.1, "fails", None, None, ())
    both = fidelity.ClaimFidelity(claim, True, f.protocols, (*f.ranges, tip, gone), ())
    assert ranges_text(both) == ("paper: holds over bolt_wobble_rms 0.004–0.01 m, tip_mass 0–0.15 kg; "
                                 "balance: tip_mass not measured")
    none = fidelity.ClaimFidelity(claim, True, f.protocols, (gone,), ())
    assert ranges_text(none) == "not measured" and ranges_text(None) == "—"

"""The claims as a reader meets them: the table at a glance, then one section per claim.

The table gives each claim's verdict coloured (:data:`VERDICT_LOOKS`: holds, partly, fails,
not measured) with its k/n, the paper's panels its runs stand for and, when the fidelity
engine's data is there (``afc_hil.reproduction.fidelity``, issue 10: each pendulum claim under
two protocols, the range of strengths over which its verdict stays, the catch statistics),
a column per protocol and the ranges (:mod:`afc_hil.reproduction.fidelity_view`). Each claim's
section shows the bench's figure of each run the claim reads, labelled with the paper's panel
it stands for (:mod:`afc_hil.reproduction.paper_panels`), the catch statistics, the rule trace
folded (``<details>``) and, for a failed claim with a finding, why it fails
(:func:`afc_hil.reproduction.why.why_section`).

"partly" is how the table shows a claim that fails but holds under some of its seeds (0 < k <
n): its verdict is "fails" (a claim holds only under every seed).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from afc_hil.reproduction import fidelity_view
from afc_hil.reproduction.claims import Run, Verdict, runs_needed
from afc_hil.reproduction.doc import Cell, Doc, slug
from afc_hil.reproduction.paper_panels import PAPER_PANELS, PaperPanel
from afc_hil.reproduction.plan import PROTOCOLS, Protocol, run_key
from afc_hil.reproduction.sections import check_lines
from afc_hil.reproduction.sweep import JobResult
from afc_hil.reproduction.why import WhyContext, why_section


@dataclass(frozen=True)
class VerdictLook:
    """How a kind of verdict looks: a symbol (in both renderings), a CSS class (its colour), a meaning."""

    symbol: str
    css: str
    meaning: str


#: The kinds of verdict the table tells apart, in the order of the legend.
VERDICT_LOOKS: Mapping[str, VerdictLook] = {
    "holds": VerdictLook("✔", "holds", "the bench agrees with the paper under every seed"),
    "partly": VerdictLook("◐", "partly", "fails, but holds under some of its seeds (k of n)"),
    "fails": VerdictLook("✘", "fails", "the bench contradicts the paper under every seed"),
    "not measured": VerdictLook("○", "not-measured", "a run or metric the rule reads is missing"),
}

#: Most figures shown open under a claim; the rest are folded.
OPEN_FIGURES = 6

#: Order of conditions and disturbances in a claim's figures.
_ORDER = {"ideal": 0, "implementation": 1, "nominal": 0, "bolts": 1, "water": 2, "pump": 3}


def verdict_kind(v: Verdict) -> str:
    """``holds``, ``partly`` (fails, holding under 0 < k < n seeds), ``fails`` or ``not measured``."""
    if v.verdict == "fails" and 0 < v.seeds_holding < v.seeds:
        return "partly"
    return v.verdict


def verdict_cell(v: Verdict, prefix: str = "") -> Cell:
    """The verdict as a coloured cell: ``✔ holds 5/5``, ``◐ partly 2/5``, ``○ not measured``."""
    kind = verdict_kind(v)
    look = VERDICT_LOOKS[kind]
    count = f" {v.seed_count}" if v.seeds else ""
    title = v.reason if kind == "not measured" else (
        f"verdict {v.verdict}: held under {v.seed_count} seeds" if v.seeds > 1 else f"verdict {v.verdict}")
    return Cell(f"{prefix}{look.symbol} {kind}{count}", f"verdict {look.css}", title=title)


def claim_anchor(claim_id: str) -> str:
    """The anchor of a claim's section (``claim-p97-1``)."""
    return slug(f"claim-{claim_id}")


def legend() -> str:
    return "Verdicts: " + "; ".join(f"{look.symbol} {kind}: {look.meaning}" for kind, look in VERDICT_LOOKS.items()) + "."


def ordered_runs(claim) -> list[Run]:
    """The runs a claim reads: by controller, then ideal before implementation, nominal first."""
    return sorted(runs_needed([claim]), key=lambda r: (r.controller, _ORDER.get(r.conditions, 9),
                                                        _ORDER.get(r.disturbance, 9), r.variant))


def panels_text(claim, panels: Mapping[Run, PaperPanel] = PAPER_PANELS) -> str:
    """The paper panels of a claim's runs, by paper: ``[P97] Fig. 6(c), 6(d)`` (— when none)."""
    by_paper: dict[str, list[str]] = {}
    for r in ordered_runs(claim):
        if r in panels and panels[r].figure:
            paper, _, figure = panels[r].figure.partition(" ")
            by_paper.setdefault(paper, [])
            if figure not in by_paper[paper]:
                by_paper[paper].append(figure)
    return "; ".join(f"{paper} {_figure_list(figures)}" for paper, figures in by_paper.items()) or "—"


def _figure_list(figures: Sequence[str]) -> str:
    """``Fig. 3(b), 3(c)``: the word ``Fig.`` once when every item has it."""
    figures = sorted(figures, key=_figure_order)
    if len(figures) > 1 and all(f.startswith("Fig. ") for f in figures):
        return "Fig. " + ", ".join(f.removeprefix("Fig. ") for f in figures)
    return ", ".join(figures)


def _figure_order(figure: str) -> tuple:
    """``Fig. 10(b)`` after ``Fig. 2(d)``: numbers compared as numbers."""
    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", figure))


# ----------------------------------------------------------------------------- the table


def claims_table(doc: Doc, verdicts: Sequence[Verdict], fidelity: Mapping[str, object] | None = None) -> None:
    """The claims at a glance: id (a link to its section), paper, verdict (the paper's protocol),
    [the other protocols' verdicts, the strength ranges: :mod:`afc_hil.reproduction.fidelity_view`],
    the paper panels its runs stand for, the statement."""
    fidelity = fidelity or {}
    header = ["claim", "paper", "verdict", *fidelity_view.table_header(fidelity), "paper figures", "statement"]
    rows = [[Cell(v.claim.id, href=f"#{claim_anchor(v.claim.id)}"), v.claim.paper, verdict_cell(v),
             *(fidelity_view.table_cells(fidelity.get(v.claim.id), fidelity, verdict_cell) if fidelity else ()),
             panels_text(v.claim), v.claim.text] for v in verdicts]
    doc.para(legend(), css="legend")
    doc.table(header, rows, css="claims")


# ----------------------------------------------------------------------------- one claim


def main_figures(results: Sequence[JobResult]) -> Mapping[Run, JobResult]:
    """The run of each claim run that drew the bench's figure (its file's seed, replicate 0)."""
    return {run_key(r): r for r in results
            if not r.error and not r.job.disturbance_params and r.job.replicate == 0
            and r.job.figure is not None and r.job.figure.exists()}


def _seeds_of(run: Run, main: Mapping) -> int:
    entry = main.get(run)
    return 1 if entry is None or isinstance(entry, Mapping) else len(entry)


def figure_caption(run: Run, result: JobResult, panels: Mapping[Run, PaperPanel], seeds: int,
                   protocol: Protocol | None = None) -> str:
    """``[P97] Fig. 6(c): <what it showed>. Bench: <run>, seed <s> (the file's[, the first of its n])``;
    under another ``protocol`` than the paper's, the panel is the one of the paper's run it redoes."""
    paper_run = Run(run.controller, run.conditions, run.disturbance, "") if protocol is not None else run
    panel = panels.get(paper_run)
    paper = panel.label if panel is not None else "(no panel of the papers is mapped to this run)"
    if protocol is not None:
        paper = f"{protocol.label} (not in the paper; the paper's run: {paper})"
    seed = "the file's seed" if result.job.seed is None else f"seed {result.job.seed} (the file's)"
    of = f", the first of its {seeds} seeds" if seeds > 1 else ""
    return f"{paper}. Bench: {run}, {seed}{of}."


def _gallery(doc: Doc, runs: Sequence[Run], figures: Mapping[Run, JobResult], main: Mapping, out_dir: Path,
             panels: Mapping[Run, PaperPanel], protocol: Protocol | None = None) -> None:
    with doc.gallery():
        for r in runs:
            doc.image(str(figures[r].job.figure.relative_to(out_dir)),
                      figure_caption(r, figures[r], panels, _seeds_of(r, main), protocol), alt=str(r))


def claim_figures(doc: Doc, claim, figures: Mapping[Run, JobResult], main: Mapping, out_dir: Path,
                  panels: Mapping[Run, PaperPanel] = PAPER_PANELS, protocols: Sequence[Protocol] = PROTOCOLS) -> None:
    """The bench's figure of each run the claim reads, labelled with the paper's panel; runs
    without a figure are named below; past :data:`OPEN_FIGURES` the rest are folded; the same
    runs under each other protocol (``protocols``, e.g. balance only) are folded, one block each."""
    runs = ordered_runs(claim)
    drawn = [r for r in runs if r in figures]
    missing = [r for r in runs if r not in figures]
    if drawn:
        _gallery(doc, drawn[:OPEN_FIGURES], figures, main, out_dir, panels)
    if len(drawn) > OPEN_FIGURES:
        with doc.folded(f"The figures of the other {len(drawn) - OPEN_FIGURES} runs {claim.id} reads"):
            _gallery(doc, drawn[OPEN_FIGURES:], figures, main, out_dir, panels)
    if missing:
        doc.para("No figure of: " + ", ".join(map(str, missing)) + " (not made, or stopped with an error).")
    for protocol in protocols:
        redone = [r for r in (Run(r.controller, r.conditions, r.disturbance, protocol.variant)
                              for r in runs if not r.variant) if r in figures]
        if redone:
            with doc.folded(f"The same runs under protocol {protocol.name} ({protocol.label}): "
                            f"{len(redone)} figures"):
                _gallery(doc, redone, figures, main, out_dir, panels, protocol)


def claim_section(doc: Doc, v: Verdict, figures: Mapping[Run, JobResult], ctx: WhyContext, out_dir: Path,
                  fidelity=None) -> None:
    """One claim: its verdict, statement, protocols, ranges and catch (``fidelity``: the engine's
    ``ClaimFidelity``, or None), its runs' figures, its folded rule trace, why it fails."""
    kind = verdict_kind(v)
    look = VERDICT_LOOKS[kind]
    doc.heading(f"{v.claim.id}: {look.symbol} {kind}" + (f" {v.seed_count}" if v.seeds else ""), 3,
                anchor=claim_anchor(v.claim.id), css=f"claim {look.css}")
    doc.para(f"[{v.claim.paper}] {v.claim.text}")
    if kind == "not measured":
        doc.para(f"Not measured: {v.reason}.")
    fidelity_view.claim_block(doc, fidelity, verdict_cell)
    claim_figures(doc, v.claim, figures, ctx.main, out_dir)
    lines = check_lines(v)
    if lines:
        with doc.folded(f"Rule trace of {v.claim.id} ({len(lines)} lines: [ok]/[NO] per check, its numbers, "
                        "k/n seeds)"):
            doc.pre(lines)
    why_section(doc, v, ctx, level=4)


def claim_sections(doc: Doc, verdicts: Sequence[Verdict], results: Sequence[JobResult], main: Mapping,
                   out_dir: Path, fidelity: Mapping[str, object] | None = None) -> None:
    """A section per claim (:func:`claim_section`), under one heading."""
    doc.heading("The claims one by one", 2)
    doc.para("Each claim: its verdict, the bench's figure of every run it reads (labelled with the paper's panel "
             "that run stands for: the papers' own figures are lost, their captions are not), its rule as "
             "evaluated (folded), and for a failed claim why it fails.")
    figures = main_figures(results)
    ctx = WhyContext.of(results, main)
    for v in verdicts:
        claim_section(doc, v, figures, ctx, out_dir, (fidelity or {}).get(v.claim.id))

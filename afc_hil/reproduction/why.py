"""The report's "Why <claim> fails", under each failed claim that has a :class:`~afc_hil
.reproduction.findings.Finding`: what the paper says, the failed checks, why, the targeted runs
tried (each variant labelled; the bench's repeated runs under each seed), and where the finding
names one, an alternative verdict with one run replaced by a variant's (its rule trace folded).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from afc_hil.reproduction.claims import Run, Verdict, evaluate
from afc_hil.reproduction.doc import Doc
from afc_hil.reproduction.findings import DERIVED_COLUMNS, FINDINGS, Finding, Probe, rig_volts_per_base_rate
from afc_hil.reproduction.plan import by_seed
from afc_hil.reproduction.sections import check_lines, verdict_text
from afc_hil.review.outputs import format_metric
from afc_hil.reproduction.sweep import VARIANTS, JobResult


def _probe_rows(probe: Probe, groups: Mapping[tuple, Sequence[JobResult]]) -> list[list[str]]:
    """One row per variant, disturbance and seed (the bench's repeated runs under each seed)."""
    rows = []
    for v in probe.variants:
        for d in probe.disturbances:
            for r in groups.get((probe.experiment, probe.conditions, d, v), ()):
                if r.error:
                    continue
                m = r.metrics
                cells = [format_metric(DERIVED_COLUMNS[c](m) if c in DERIVED_COLUMNS else m.get(c, math.nan))
                         for c in probe.columns]
                rows.append([v or "(bench)", d, "file's" if r.job.seed is None else str(r.job.seed), *cells])
    return rows


def failed_checks(verdict: Verdict) -> list[str]:
    """The failed checks of a verdict's top two levels, without what lies under a ``not (...)``
    (there a failed inner check is what the claim wants)."""
    out, under_not = [], None
    for ln in verdict.lines[1:]:
        depth = (len(ln.text) - len(ln.text.lstrip(" "))) // 2
        if under_not is not None and depth > under_not:
            continue
        under_not = depth if ln.text.strip().startswith("not (") else None
        if ln.passed is False and depth <= 2:
            out.append(ln.text.strip())
    return out


@dataclass(frozen=True)
class WhyContext:
    """What the "why" sections read: the runs by seed group, controller ids by experiment stem,
    and the claims' metrics by run (:func:`afc_hil.reproduction.plan.main_results`)."""

    groups: Mapping[tuple, Sequence[JobResult]]
    controllers: Mapping[str, str]
    main: Mapping

    @classmethod
    def of(cls, results: Sequence[JobResult], main: Mapping) -> "WhyContext":
        return cls(by_seed(results), {r.job.experiment.stem: r.controller for r in results if r.controller}, main)


def finding_of(verdict: Verdict) -> Finding | None:
    """The :class:`Finding` of a failed claim (None: the claim holds, or no finding explains it)."""
    if verdict.verdict != "fails":
        return None
    return next((f for f in FINDINGS if f.claim == verdict.claim.id), None)


def why_section(doc: Doc, verdict: Verdict, ctx: WhyContext, level: int = 4) -> None:
    """"Why <claim> fails" (a heading of ``level``), if the claim fails and has a finding: what the
    paper says, the failed checks, why, the runs tried, and an alternative verdict (folded)."""
    f = finding_of(verdict)
    if f is None:
        return
    c = rig_volts_per_base_rate()
    doc.heading(f"Why {f.claim} fails", level)
    doc.para(f"What the paper says: {f.paper}")
    doc.para("What the bench measures (the failed checks): " + "; ".join(failed_checks(verdict)))
    doc.para("Why: " + f.why.format(c=c, w=6.0 / c, lim=0.2 / c))
    tables = [(probe, rows) for probe in f.probes if (rows := _probe_rows(probe, ctx.groups))]
    labels = sorted({(ctx.controllers[p.experiment], v) for p in f.probes for v in p.variants
                     if v and p.experiment in ctx.controllers and v in VARIANTS.get(ctx.controllers[p.experiment], {})})
    if tables or labels:
        with doc.folded(f"The targeted runs tried ({sum(len(rows) for _, rows in tables)} rows; each variant "
                        "labelled)"):
            for probe, rows in tables:
                doc.para(f"Tried: {probe.experiment}, {probe.conditions}.")
                doc.table(["variant", "disturbance", "seed", *probe.columns], rows)
            if labels:
                doc.pre([f"{v} ({cid}): {VARIANTS[cid][v].label}" for cid, v in labels])
    if f.substitute:
        _alternative_verdict(doc, verdict, f.substitute, ctx.main)


def _alternative_verdict(doc: Doc, verdict: Verdict, substitute: tuple[str, str], main) -> None:
    controller, variant = substitute
    swapped = dict(main)
    for run in list(main):
        alt = Run(run.controller, run.conditions, run.disturbance, variant)
        if run.controller == controller and not run.variant and alt in main:
            swapped[run] = main[alt]
    alt_verdict = evaluate(verdict.claim, swapped)
    doc.para(f"Alternative verdict (labelled, not the bench's): with {controller} run as variant {variant!r}, "
             f"{verdict.claim.id} {verdict_text(alt_verdict)}.")
    with doc.folded(f"Rule trace of the alternative verdict ({variant})"):
        doc.pre(check_lines(alt_verdict) or [alt_verdict.reason])

"""The report's "Why the failed claims fail": for each failed claim with a :class:`~afc_hil
.reproduction.findings.Finding`, what the paper says, the failed checks, why, the targeted runs
tried (each variant labelled; the bench's repeated runs under each seed), and where the finding
names one, an alternative verdict with one run replaced by a variant's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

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


def _finding_section(doc: Doc, f: Finding, verdict: Verdict, groups, controllers, main) -> None:
    c = rig_volts_per_base_rate()
    doc.heading(f"Why {f.claim} fails", 3)
    doc.para(f"What the paper says: {f.paper}")
    doc.para("What the bench measures (the failed checks): " + "; ".join(failed_checks(verdict)))
    doc.para("Why: " + f.why.format(c=c, w=6.0 / c, lim=0.2 / c))
    for probe in f.probes:
        rows = _probe_rows(probe, groups)
        if rows:
            doc.para(f"Tried: {probe.experiment}, {probe.conditions}.")
            doc.table(["variant", "disturbance", "seed", *probe.columns], rows)
    labels = sorted({(controllers[p.experiment], v) for p in f.probes for v in p.variants
                     if v and p.experiment in controllers and v in VARIANTS.get(controllers[p.experiment], {})})
    if labels:
        doc.pre([f"{v} ({cid}): {VARIANTS[cid][v].label}" for cid, v in labels])
    if f.substitute:
        _alternative_verdict(doc, verdict, f.substitute, main)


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
    doc.pre(check_lines(alt_verdict) or [alt_verdict.reason])


def findings_section(doc: Doc, results: Sequence[JobResult], verdicts: Sequence[Verdict], main) -> None:
    """"Why the failed claims fail": a section per failed claim that has a :class:`Finding`."""
    groups = by_seed(results)
    controllers = {r.job.experiment.stem: r.controller for r in results if r.controller}
    failed = {v.claim.id: v for v in verdicts if v.verdict == "fails"}
    if not failed:
        return
    doc.heading("Why the failed claims fail", 2)
    doc.para("For each failed claim: what the paper says, what the bench measures, why, and the targeted "
             "experiments tried (variants are labelled alternatives, never the bench's settings; "
             "docs/reproduction.md has the discussion).")
    for f in FINDINGS:
        if f.claim in failed:
            _finding_section(doc, f, failed[f.claim], groups, controllers, main)

"""The reproduction report: every design of the experiment files in both conditions, each
disturbance where its condition has it, the claims' verdicts, and the disturbance sweeps.

``reproduce(out_dir, progress)`` plans the runs (:func:`plan`), runs them in parallel
(:func:`afc_hil.bench.sweep.run_jobs`), and writes ``report.md`` and ``report.html`` (the
same content) with the figures under ``figures/`` and every run's metrics in
``metrics.json``. docs/review.md describes the report.
"""

from __future__ import annotations

import html
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from afc_hil import __version__
from afc_hil.registry import Registry

from .claims import BOLTS, IMPL, WATER, Run, Verdict, evaluate_all
from .metrics import metrics_json
from .session_outputs import format_metric
from .sweep import REPORT_VARIANTS, Job, JobResult, run_jobs

#: Where the project's experiment files live.
EXPERIMENTS_DIR = Path(__file__).resolve().parents[2] / "experiments"


@dataclass(frozen=True)
class SweepSpec:
    """A sweep of one disturbance parameter over levels, for one plant's designs."""

    plant: str
    disturbance: str
    parameter: str
    unit: str
    levels: tuple[float, ...]


#: The sweeps: how strong must the bolts' rattle or the tip load be before a design fails
#: (models.md A.11–A.12 found the LQR more robust than [P97] did). Levels start at the
#: variables table's defaults (bolt_wobble_rms 4 mm, tip_mass 0.1 kg) [proposed]; the tip
#: mass stops at 0.2 kg, where the swing-up catches late and every design loses it, and from
#: 0.4 kg it never catches.
SWEEPS: tuple[SweepSpec, ...] = (
    SweepSpec("RotaryPendulum", BOLTS, "bolt_wobble_rms", "m", (0.004, 0.01, 0.02, 0.04)),
    SweepSpec("RotaryPendulum", WATER, "tip_mass", "kg", (0.1, 0.12, 0.15, 0.2)),
)

#: Columns of the per-plant comparison table, by plant; others get ``DEFAULT_COLUMNS``.
REPORT_COLUMNS: Registry = Registry("report columns")
DEFAULT_COLUMNS = ("iae", "rms_error", "max_abs_error", "settling_time", "overshoot", "steady_state_error",
                   "control_energy", "max_abs_u", "mean_u", "saturated_fraction")
REPORT_COLUMNS.register("RotaryPendulum")(("caught_at", "balanced", "base_drift", "base_excursion_final", "base_rate_final", "iae",
                                           "max_abs_error", "max_abs_u", "mean_u", "saturated_fraction",
                                           "time_to_first_saturation"))
REPORT_COLUMNS.register("CartPole")(("all_finite", "max_abs_error_after_10s", "rms_error_after_10s",
                                     "estimation_error_e1", "estimation_error_e2", "max_abs_u", "max_abs_pole_angle"))
REPORT_COLUMNS.register("TankProcess")(DEFAULT_COLUMNS + ("input_total_variation", "beta_hat_relative_error"))


# ----------------------------------------------------------------------------- planning


def plan(experiments: Sequence[Path], out_dir: Path) -> list[Job]:
    """Every run of the report: each file × its conditions × the disturbances allowed there,
    the controller variants (ideal conditions), and the sweeps."""
    from .experiment import load_experiment

    jobs: list[Job] = []
    for path in experiments:
        exp = load_experiment(path)
        for cond in exp.conditions_available:
            for dist in exp.disturbances_for(cond):
                jobs.append(Job(path, cond, dist, figure=out_dir / "figures" / f"{exp.name}-{cond}-{dist}.png"))
        for variant in REPORT_VARIANTS.get(exp.controller_id, ()):
            cond = exp.conditions_available[0]
            jobs.append(Job(path, cond, "nominal", variant, figure=out_dir / "figures" / f"{exp.name}-{cond}-{variant}.png"))
        for sweep in SWEEPS:
            if sweep.plant == exp.plant and sweep.disturbance in exp.disturbances_for(IMPL):
                jobs += [Job(path, IMPL, sweep.disturbance, disturbance_params=((sweep.parameter, level),))
                         for level in sweep.levels]
    return jobs


def _run_key(r: JobResult) -> Run:
    return Run(r.controller, r.job.conditions, r.job.disturbance, r.job.variant)


def main_results(results: Sequence[JobResult]) -> dict[Run, Mapping[str, float]]:
    """Metrics of the non-sweep runs, by :class:`Run` (what the claims read)."""
    return {_run_key(r): r.metrics for r in results if not r.job.disturbance_params and not r.error}


# ----------------------------------------------------------------------------- the document


class Doc:
    """The report as blocks, rendered to Markdown and HTML from the same content."""

    def __init__(self) -> None:
        self.md: list[str] = []
        self.html: list[str] = []

    def heading(self, text: str, level: int = 2) -> None:
        self.md.append(f"{'#' * level} {text}\n")
        self.html.append(f"<h{level}>{html.escape(text)}</h{level}>")

    def para(self, text: str) -> None:
        self.md.append(text + "\n")
        self.html.append(f"<p>{html.escape(text)}</p>")

    def pre(self, lines: Sequence[str]) -> None:
        self.md.append("```\n" + "\n".join(lines) + "\n```\n")
        self.html.append("<pre>" + html.escape("\n".join(lines)) + "</pre>")

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
        cell = lambda s: str(s).replace("|", "\\|").replace("\n", " ")  # noqa: E731
        self.md.append("| " + " | ".join(map(cell, header)) + " |\n|" + "---|" * len(header) + "\n"
                       + "".join("| " + " | ".join(map(cell, r)) + " |\n" for r in rows))
        head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
        self.html.append(f"<table><tr>{head}</tr>{body}</table>")

    def image(self, path: str, caption: str) -> None:
        self.md.append(f"![{caption}]({path})\n\n*{caption}*\n")
        self.html.append(f'<figure><img src="{html.escape(path)}" width="640"><figcaption>'
                         f"{html.escape(caption)}</figcaption></figure>")

    def write(self, out_dir: Path) -> tuple[Path, Path]:
        md, page = out_dir / "report.md", out_dir / "report.html"
        md.write_text("\n".join(self.md))
        style = "body{font-family:sans-serif;max-width:1100px;margin:auto} table{border-collapse:collapse;font-size:12px}" \
                "td,th{border:1px solid #ccc;padding:2px 6px} pre{background:#f6f6f6;padding:6px;font-size:12px}"
        page.write_text(f"<!doctype html><html><head><meta charset='utf-8'><title>afc-hil reproduction</title>"
                        f"<style>{style}</style></head><body>" + "\n".join(self.html) + "</body></html>\n")
        return md, page


def _panel_figure(path: Path, conditions: str, disturbance: str, variant: str) -> str:
    from .experiment import load_experiment

    exp = load_experiment(path)
    for panel in exp.panels:
        if (panel.conditions, panel.disturbance) == (conditions, disturbance) and not variant:
            return panel.figure
    return f"{exp.paper_figure} (no panel of this run)" if exp.paper_figure else "none"


def _plant_sections(doc: Doc, results: Sequence[JobResult], out_dir: Path) -> None:
    main = [r for r in results if not r.job.disturbance_params]
    for plant in sorted({r.plant for r in main if r.plant}):
        runs = [r for r in main if r.plant == plant]
        columns = REPORT_COLUMNS.get(plant) if plant in REPORT_COLUMNS else DEFAULT_COLUMNS
        doc.heading(f"{plant}", 2)
        rows = [[r.controller, r.job.conditions, r.job.disturbance + (f" ({r.job.variant})" if r.job.variant else ""),
                 _panel_figure(r.job.experiment, r.job.conditions, r.job.disturbance, r.job.variant),
                 *(format_metric(r.metrics.get(c, math.nan)) for c in columns)] for r in runs]
        doc.table(["controller", "conditions", "disturbance", "paper figure", *columns], rows)
        for r in runs:
            if r.job.figure is not None and r.job.figure.exists():
                fig = _panel_figure(r.job.experiment, r.job.conditions, r.job.disturbance, r.job.variant)
                doc.image(str(r.job.figure.relative_to(out_dir)),
                          f"{r.controller}, {r.job.conditions}, {r.job.disturbance} {r.job.variant}: reproduces {fig}")


def _errors_section(doc: Doc, results: Sequence[JobResult]) -> None:
    failed = [r for r in results if r.error]
    if failed:
        doc.heading("Runs that stopped with an error", 2)
        doc.table(["experiment", "conditions", "disturbance", "overrides", "error"],
                  [[r.job.experiment.name, r.job.conditions, r.job.disturbance, str(dict(r.job.disturbance_params)),
                    r.error] for r in failed])


def _claims_section(doc: Doc, verdicts: Sequence[Verdict]) -> None:
    doc.heading("Claims of the papers", 2)
    doc.para("Each verdict is computed from the measured metrics by the rule shown (afc_hil/bench/claims.py, "
             "docs/review.md). A failed claim means the bench contradicts the paper at these settings.")
    doc.table(["claim", "paper", "verdict", "statement"],
              [[v.claim.id, v.claim.paper, v.verdict, v.claim.text] for v in verdicts])
    for v in verdicts:
        doc.heading(f"{v.claim.id}: {v.verdict}", 3)
        doc.pre([f"[{'ok' if ln.passed else 'NO'}] {ln.text}" for ln in v.lines] or [f"not measured: {v.reason}"])


def _fails(m: Mapping[str, float]) -> bool:
    return not m.get("balanced", False) or m.get("saturated_fraction", 0.0) > 0.05


def _sweep_status(m: Mapping[str, float]) -> str:
    """"not caught" (the swing-up never handed over), "fails" or "keeps balance"."""
    if math.isnan(m.get("caught_at", math.nan)):
        return "not caught"
    return "fails" if _fails(m) else "keeps balance"


def _sweep_section(doc: Doc, results: Sequence[JobResult]) -> None:
    for sweep in SWEEPS:
        runs = [r for r in results if dict(r.job.disturbance_params).get(sweep.parameter) is not None
                and r.job.disturbance == sweep.disturbance and not r.error]
        if not runs:
            continue
        doc.heading(f"Sweep: {sweep.disturbance}, {sweep.parameter} ({sweep.unit})", 2)
        controllers = sorted({r.controller for r in runs})
        cell = {(r.controller, dict(r.job.disturbance_params)[sweep.parameter]): r.metrics for r in runs}
        rows, lines = [], []
        for c in controllers:
            rows.append([c] + [_sweep_status(cell[(c, x)]) if (c, x) in cell else "—" for x in sweep.levels])
            failing = [x for x in sweep.levels if (c, x) in cell and _fails(cell[(c, x)])]
            lines.append(f"{c}: " + (f"first fails at {sweep.parameter} = {failing[0]:g} {sweep.unit}" if failing
                                     else f"keeps balance up to {max(sweep.levels):g} {sweep.unit}"))
        doc.table(["controller", *(f"{x:g}" for x in sweep.levels)], rows)
        doc.pre(lines)
        doc.para("Time (s) of the first tick at the ±5 V limit, from 1 s after the catch (— never):")
        doc.table(["controller", *(f"{x:g}" for x in sweep.levels)],
                  [[c] + [format_metric(cell[(c, x)].get("time_to_first_saturation", math.nan)) if (c, x) in cell
                          else "—" for x in sweep.levels] for c in controllers])


def _lqr_statement(doc: Doc, main: Mapping[Run, Mapping[str, float]]) -> None:
    runs = [Run("rip_lqr", IMPL, d) for d in (BOLTS, WATER)]
    if not all(r in main for r in runs):
        return
    survived = [r.disturbance for r in runs if not _fails(main[r])]
    if survived:
        doc.para(f"The bench agrees with models.md A.11–A.12, not with [P97]: on the faithful rig the LQR keeps "
                 f"balance with {' and '.join(survived)} at the default strengths. The sweeps below show where each "
                 f"controller does fail.")
    else:
        doc.para("Here the LQR fails with bolts and with water, as [P97] found (models.md A.11–A.12 expected it "
                 "to survive at the default strengths).")


# ----------------------------------------------------------------------------- findings


@dataclass(frozen=True)
class Probe:
    """A targeted experiment: one file's runs under variants (``""``: the bench's settings)."""

    experiment: str
    conditions: str
    disturbances: tuple[str, ...]
    variants: tuple[str, ...]
    columns: tuple[str, ...]


@dataclass(frozen=True)
class Finding:
    """Why a claim fails, and the targeted experiments that show it (docs/reproduction.md).

    ``substitute`` names an alternative verdict: the claim's rule evaluated with one run
    replaced by a variant's, ``(controller, variant)``.
    """

    claim: str
    paper: str
    why: str
    probes: tuple[Probe, ...]
    substitute: tuple[str, str] | None = None


def rig_volts_per_base_rate() -> float:
    """Steady input per unit base rate on the rig, from the variables table's defaults (V·s/rad).

    With the pendulum upright and the base turning at a constant ω, the motor torque
    (N K_t / R_m)(k_a u − N K_b ω) balances the viscous b0 ω (models.md A.12), so
    u = (b0 R_m / (N K_t) + N K_b) ω / k_a.
    """
    from plant_emulators.variables import plant_spec

    p = plant_spec("RotaryPendulum").parameter_defaults
    return (p["b0"] * p["R_m"] / (p["N"] * p["K_t"]) + p["N"] * p["K_b"]) / p["k_a"]


def _u_per_rate(m: Mapping[str, float]) -> float:
    rate = m.get("base_rate_final", math.nan)
    return m.get("mean_u_final", math.nan) / rate if rate and abs(rate) > 0.05 else math.nan


#: Columns computed from a run's metrics (name -> function of the metrics).
DERIVED_COLUMNS: Mapping[str, Callable[[Mapping[str, float]], float]] = {"u_per_base_rate": _u_per_rate}

_PEND = ("balanced", "saturated_fraction", "max_abs_u", "base_excursion_final", "mean_u", "time_to_first_saturation")
_RATE = ("balanced", "mean_u_final", "base_rate_final", "u_per_base_rate")
_BALL = ("overshoot_step1", "overshoot_step2", "settling_time_step1", "settling_time_step2", "steady_state_error",
         "iae", "input_total_variation")
_ND = ("nominal", BOLTS, WATER)

FINDINGS: tuple[Finding, ...] = (
    Finding("P97-1", "The LQR balances the nominal pendulum but fails with the bolts and with the water.",
            "The bench agrees with models.md A.11-A.12, not with [P97]: on the faithful rig a tip load lowers the "
            "input gain while the LQR's margin covers it, the slosh mode lies inside its bandwidth and the rattle's "
            "torque is small against the motor's; the LQR fails only at the sweeps' stronger disturbances, where the "
            "adaptive designs fail too (sweeps above). A.12's cheap conjectures, run as labelled alternatives, do not "
            "produce the paper's pattern either: a faster hand-tuned LQR saturates nominally first, a static tilt of "
            "the equilibrium only shifts the LQR's base, one sample of delay leaves the LQR balancing. Where the "
            "paper and the bench part is the model (a rig faithful to physics at plausible constants), not the "
            "LQR's implementation.",
            (Probe("p97_rip_lqr", IMPL, _ND, ("", "fast_q", "faster_q", "static_tilt", "delay_1"), _PEND),)),
    Finding("P97-2", "FL balances while the base keeps turning at a nearly constant rate, its input settles at a "
            "non-zero value, and in simulation (no input bound) it peaks at 6 V.",
            "On the rig a base turning steadily at ω with the pendulum upright needs u = (b0 R_m/(N K_t) + N K_b) ω / "
            "k_a = {c:.3g} V·s/rad × ω (back-EMF and viscous friction): the settled input is set by the base rate "
            "(column u_per_base_rate, measured, against {c:.3g}). With the retuned -6 poles the base turns at about "
            "1 rad/s, which needs a non-zero input below the 0.2 V threshold (ours, not the paper's). The 6 V peak: "
            "from the catch on the ideal FL input stays below 1 V with the -6 poles and grows with slower poles as the "
            "base speeds up; the catch angle hardly changes it (the swing-up brings the pendulum up slowly). A 6 V "
            "input would need a base near 6/{c:.3g} ≈ {w:.0f} rad/s. The constants (poles, catch, model) are lost "
            "from [P97]; the law is FL (4) as written; the bench's proposed constants give a smaller input.",
            (Probe("p97_rip_fl", "ideal", ("nominal",), ("", "poles_3", "poles_2", "catch_0.6", "catch_1.0"),
                   ("max_abs_u_balance",) + _RATE),
             Probe("p97_rip_fl", IMPL, ("nominal",), ("", "poles_3"), ("max_abs_u_balance", "mean_u") + _RATE))),
    Finding("P97-4", "IAFC without plant knowledge (design 1) behaves like AFL: with the bolts its input hits the "
            "5 V limit.",
            "Design 1 starts its fuzzy systems at the prior (16) and design 2 adds the same prior as its known part "
            "(19)-(20): both start from the same α̂, β̂, and their projections keep them near it, so on the bench they "
            "behave alike (rip_iafc and rip_iafc_known rows of the RotaryPendulum table). With the prior the bench "
            "uses (the rig's linearization, A.12) neither reaches 5 V with the default bolts, with the lab or the "
            "simulation gains; the bolts sweep shows where each design first saturates. The paper's design 1 started "
            "from its own identified model, 'a relatively poor approximation': the identified-prior alternative "
            "(A.12's least-squares fit) tests that reading: with it both designs (alike on the bench) reach the "
            "limit with the bolts, just after 6 s, and lose the water, so a poorer prior moves design 1 towards the "
            "paper but takes design 2 with it. The constants of the prior, not the implementation, decide this "
            "claim; the paper's contrast between the two designs is not reproduced.",
            (Probe("p97_rip_iafc", IMPL, _ND, ("", "simulation_gains", "identified_prior"), _PEND),
             Probe("p97_rip_iafc_known", IMPL, _ND, ("", "identified_prior"), _PEND))),
    Finding("P97-6", "DAFC with the FL known controller keeps balance with the bolts and the water, its input small "
            "around zero, the base still drifting.",
            "As for claim 2, a base that turns at ω needs {c:.3g} V·s/rad × ω of steady input on the rig, so an input "
            "'small around zero' (|mean u| < 0.2 V) and a drifting base are compatible only below ω ≈ {lim:.2g} "
            "rad/s. DAFC-FL keeps balance in every case; where its base turns faster than that its mean input "
            "exceeds 0.2 V, as the physics demands (u_per_base_rate against {c:.3g}). The rule's threshold, not the "
            "design, decides this part.",
            (Probe("p97_rip_dafc_fl", IMPL, _ND, ("",), ("mean_u",) + _RATE),)),
    Finding("P97-7", "DAFC initialized as the LQR is the only design that also rejects the bolts and the water with "
            "the base bounded.",
            "DAFC-LQR does everything the claim says; the LQR does it too (claim 1's finding), so 'the only design' "
            "fails. Under A.12's static-tilt alternative the LQR and DAFC-LQR keep balance and IAFC with knowledge "
            "fails; with one sample of delay the LQR keeps balance and DAFC-LQR loses it (A.11 saw the same): no "
            "alternative tried makes DAFC-LQR the only robust design.",
            (Probe("p97_rip_lqr", IMPL, _ND, ("", "static_tilt", "delay_1"), _PEND),
             Probe("p97_rip_dafc_lqr", IMPL, _ND, ("", "static_tilt", "delay_1"), _PEND),
             Probe("p97_rip_iafc_known", IMPL, _ND, ("", "static_tilt", "delay_1"), _PEND))),
    Finding("P97-9", "In implementation DAFC cuts settling time, overshoot and steady-state error compared with the "
            "fuzzy controller.",
            "Settling and steady error are cut; overshoot is not, as models.md C.7 found: the first step's overshoot "
            "arises in the first, saturated transient, before adaptation has acted, so DAFC with η_c = 1e-3 overshoots "
            "almost as much. The degradation itself comes from the levelling offset [proposed, C.7]: without it both "
            "controllers settle in about 1.2 s without overshoot. Faster adaptation (η_c = 3e-3) cuts the first "
            "overshoot enough for all three parts to hold (alternative verdict below), but settles the first step "
            "later than η_c = 1e-3 and varies its input more; η_c = 1e-2 overshoots the second step. The bench keeps "
            "the controller's default: retuning it to pass the claim would bend the bench to the paper. The constants (offset, η_c), not the implementation, decide it.",
            (Probe("p97_ballbeam_dafc", IMPL, ("nominal",), ("", "eta_c_3e-3", "eta_c_1e-2", "no_offset"), _BALL),
             Probe("p97_ballbeam_fuzzy", IMPL, ("nominal",), ("", "no_offset"), _BALL)),
            substitute=("ballbeam_dafc", "eta_c_3e-3")),
    Finding("H13", "Every signal stays bounded, the output tracks, and the state estimation errors converge.",
            "Bounded and tracking hold; the velocity estimate's error does not converge (models.md D.7: it stays at "
            "0.02-0.1 rad/s; only feeding (30) the unmeasurable true identification error makes it converge). The "
            "position estimate's error is below 0.01; the paper's h = 100 and adaptation switched off give about the "
            "same velocity error. The paper's convergence claim, not the implementation, fails (the 0.01 threshold "
            "is ours; the paper gives no number).",
            (Probe("h13_cartpole_dfls", "ideal", ("nominal",), ("", "h_100", "no_adaptation"),
                   ("estimation_error_e1", "estimation_error_e2", "max_abs_error_after_10s", "rms_error_after_10s")),)),
    Finding("H13-printed", "The same, with the equations as printed.",
            "As printed the law has no -K_cᵀê in (19), divides by ĝ = 0 at t = 0 unless θ_g(0) > 0, and its printed P "
            "does not solve (29) and makes the loop unstable (models.md D.5, D.7): the pole falls. The paper's "
            "printed equations are at fault.",
            (Probe("h13_cartpole_dfls", "ideal", ("nominal",), ("printed",),
                   ("all_finite", "max_abs_pole_angle", "max_abs_error_after_10s")),)),
)


def finding_jobs(experiments: Sequence[Path]) -> list[Job]:
    """The variant runs the findings need (the bench's own runs are already in the plan)."""
    by_stem = {p.stem: p for p in experiments}
    jobs = {Job(by_stem[pr.experiment], pr.conditions, d, v)
            for f in FINDINGS for pr in f.probes if pr.experiment in by_stem
            for d in pr.disturbances for v in pr.variants if v}
    return sorted(jobs, key=lambda j: (j.experiment.name, j.conditions, j.disturbance, j.variant))


def _probe_rows(probe: Probe, results: Mapping[tuple, Mapping[str, float]]) -> list[list[str]]:
    rows = []
    for v in probe.variants:
        for d in probe.disturbances:
            m = results.get((probe.experiment, probe.conditions, d, v))
            if m is None:
                continue
            cells = [format_metric(DERIVED_COLUMNS[c](m) if c in DERIVED_COLUMNS else m.get(c, math.nan))
                     for c in probe.columns]
            rows.append([v or "(bench)", d, *cells])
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


def _finding_section(doc: Doc, f: Finding, verdict: Verdict, by_job, controllers, main) -> None:
    from .sweep import VARIANTS

    c = rig_volts_per_base_rate()
    doc.heading(f"Why {f.claim} fails", 3)
    doc.para(f"What the paper says: {f.paper}")
    doc.para("What the bench measures (the failed checks): " + "; ".join(failed_checks(verdict)))
    doc.para("Why: " + f.why.format(c=c, w=6.0 / c, lim=0.2 / c))
    for probe in f.probes:
        rows = _probe_rows(probe, by_job)
        if rows:
            doc.para(f"Tried: {probe.experiment}, {probe.conditions}.")
            doc.table(["variant", "disturbance", *probe.columns], rows)
    labels = sorted({(controllers[p.experiment], v) for p in f.probes for v in p.variants
                     if v and p.experiment in controllers and v in VARIANTS.get(controllers[p.experiment], {})})
    if labels:
        doc.pre([f"{v} ({cid}): {VARIANTS[cid][v].label}" for cid, v in labels])
    if f.substitute:
        _alternative_verdict(doc, verdict, f.substitute, main)


def _alternative_verdict(doc: Doc, verdict: Verdict, substitute: tuple[str, str], main) -> None:
    from .claims import evaluate

    controller, variant = substitute
    swapped = dict(main)
    for run in list(main):
        alt = Run(run.controller, run.conditions, run.disturbance, variant)
        if run.controller == controller and not run.variant and alt in main:
            swapped[run] = main[alt]
    alt_verdict = evaluate(verdict.claim, swapped)
    doc.para(f"Alternative verdict (labelled, not the bench's): with {controller} run as variant {variant!r}, "
             f"{verdict.claim.id} {alt_verdict.verdict}.")
    doc.pre([f"[{'ok' if ln.passed else 'NO'}] {ln.text}" for ln in alt_verdict.lines] or [alt_verdict.reason])


def _findings_section(doc: Doc, results: Sequence[JobResult], verdicts: Sequence[Verdict], main) -> None:
    by_job = {(r.job.experiment.stem, r.job.conditions, r.job.disturbance, r.job.variant): r.metrics
              for r in results if not r.job.disturbance_params and not r.error}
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
            _finding_section(doc, f, failed[f.claim], by_job, controllers, main)


def write_report(results: Sequence[JobResult], out_dir: Path, elapsed_s: float) -> tuple[Path, Path]:
    """Write ``report.md``, ``report.html`` and ``metrics.json`` from finished jobs."""
    main = main_results(results)
    verdicts = evaluate_all(main)
    doc = Doc()
    doc.heading("afc-hil: reproduction of [P97] and [H13]", 1)
    doc.para(f"afc-hil {__version__}; {len(results)} runs in {elapsed_s:.0f} s; generated {time.strftime('%Y-%m-%d %H:%M')}.")
    counts = {k: sum(v.verdict == k for v in verdicts) for k in ("holds", "fails", "not measured")}
    doc.para(f"Claims: {counts['holds']} hold, {counts['fails']} fail, {counts['not measured']} not measured.")
    _claims_section(doc, verdicts)
    _findings_section(doc, results, verdicts, main)
    doc.heading("Robustness of the LQR", 2)
    _lqr_statement(doc, main)
    _sweep_section(doc, results)
    _plant_sections(doc, results, out_dir)
    _errors_section(doc, results)
    (out_dir / "metrics.json").write_text(json.dumps(
        [{"run": str(_run_key(r)), "overrides": dict(r.job.disturbance_params), "error": r.error,
          "metrics": json.loads(metrics_json(dict(r.metrics)))} for r in results], indent=1))
    return doc.write(out_dir)


def reproduce(out_dir: Path, progress: Callable[[int, int], None] | None = None,
              experiments_dir: Path = EXPERIMENTS_DIR, workers: int | None = None) -> tuple[Path, Path]:
    """Run every design of the experiment files and write the report into ``out_dir``.

    Returns
    -------
    (report.md, report.html)
    """
    files = sorted(Path(experiments_dir).glob("*.toml"))
    if not files:
        raise FileNotFoundError(f"no experiment files (*.toml) in {experiments_dir}")
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    results = run_jobs(plan(files, out_dir) + finding_jobs(files), progress, workers)
    return write_report(results, out_dir, time.monotonic() - start)

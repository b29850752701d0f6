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
from .sweep import VARIANTS, Job, JobResult, run_jobs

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
#: variables table's defaults (bolt_wobble_rms 4 mm, tip_mass 0.1 kg) [proposed].
SWEEPS: tuple[SweepSpec, ...] = (
    SweepSpec("RotaryPendulum", BOLTS, "bolt_wobble_rms", "m", (0.004, 0.01, 0.02, 0.04)),
    SweepSpec("RotaryPendulum", WATER, "tip_mass", "kg", (0.1, 0.2, 0.4, 0.8)),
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
        for variant in VARIANTS.get(exp.controller_id, {}):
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
            rows.append([c] + [("keeps balance" if not _fails(cell[(c, x)]) else "fails") if (c, x) in cell else "—"
                               for x in sweep.levels])
            failing = [x for x in sweep.levels if (c, x) in cell and _fails(cell[(c, x)])]
            lines.append(f"{c}: " + (f"first fails at {sweep.parameter} = {failing[0]:g} {sweep.unit}" if failing
                                     else f"keeps balance up to {max(sweep.levels):g} {sweep.unit}"))
        doc.table(["controller", *(f"{x:g}" for x in sweep.levels)], rows)
        doc.pre(lines)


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
    results = run_jobs(plan(files, out_dir), progress, workers)
    return write_report(results, out_dir, time.monotonic() - start)

"""The reproduction report: every design of the experiment files in both conditions, each
disturbance where its condition has it, the claims' verdicts, and the disturbance sweeps.

``reproduce(out_dir, progress, experiments_dir, workers)`` plans the runs
(:mod:`afc_hil.reproduction.plan`), runs them in parallel (:func:`afc_hil.reproduction.sweep.run_jobs`),
and writes ``report.md`` and ``report.html`` (the same content, :mod:`afc_hil.reproduction.doc`)
with the figures under ``figures/`` and every run's metrics in ``metrics.json``. The sections
are :mod:`afc_hil.reproduction.sections` and :mod:`afc_hil.reproduction.why`; docs/review.md
describes the report.

Every file is written under a temporary name and renamed into place
(:mod:`afc_hil.sessions.atomic`): a report interrupted by Ctrl-C leaves the files of the
previous report, or the new ones, never a half-written one, and no temporary file.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from afc_hil import __version__
from afc_hil.sessions.atomic import atomic_write_text, remove_partials, staging_folder

from afc_hil.reproduction.claims import CLAIMS, Claim, claims_for, evaluate_all
from afc_hil.review.metrics import metrics_for_json
from afc_hil.reproduction.doc import Doc
from afc_hil.reproduction.findings import FINDINGS, rig_volts_per_base_rate
from afc_hil.reproduction.plan import REPLICATES, SWEEPS, finding_jobs, main_results, plan, run_key, without_duplicates
from afc_hil.reproduction.sections import (claims_section, errors_section, lqr_statement, plant_sections, seeds_section,
                              sweep_section)
from afc_hil.reproduction.why import failed_checks, findings_section
from afc_hil.reproduction.sweep import JobResult, run_jobs

#: Where the project's experiment files live.
EXPERIMENTS_DIR = Path(__file__).resolve().parents[2] / "experiments"


def _metrics_file(results: Sequence[JobResult], out_dir: Path) -> None:
    atomic_write_text(out_dir / "metrics.json", json.dumps(
        [{"run": str(run_key(r)), "overrides": dict(r.job.disturbance_params), "seed": r.job.seed,
          "replicate": r.job.replicate, "error": r.error, "metrics": metrics_for_json(r.metrics)}
         for r in results], indent=1))


def write_report(results: Sequence[JobResult], out_dir: Path, elapsed_s: float,
                 claims: Sequence[Claim] = CLAIMS) -> tuple[Path, Path]:
    """Write ``report.md``, ``report.html`` and ``metrics.json`` from finished jobs, deciding ``claims``."""
    main = main_results(results)
    verdicts = evaluate_all(main, claims)
    doc = Doc()
    doc.heading("afc-hil: reproduction of [P97] and [H13]", 1)
    doc.para(f"afc-hil {__version__}; {len(results)} runs in {elapsed_s:.0f} s; generated {time.strftime('%Y-%m-%d %H:%M')}.")
    counts = {k: sum(v.verdict == k for v in verdicts) for k in ("holds", "fails", "not measured")}
    doc.para(f"Claims: {counts['holds']} hold, {counts['fails']} fail, {counts['not measured']} not measured. "
             f"The pendulum's disturbed runs and every sweep cell were made under {REPLICATES} seeds; a claim "
             f"that reads them holds only if it holds under every seed.")
    claims_section(doc, verdicts)
    findings_section(doc, results, verdicts, main)
    doc.heading("Robustness of the LQR", 2)
    lqr_statement(doc, results)
    seeds_section(doc, results)
    sweep_section(doc, results, out_dir)
    plant_sections(doc, results, out_dir)
    errors_section(doc, results)
    _metrics_file(results, out_dir)
    with staging_folder(out_dir) as stage:
        md, page = doc.write(stage)
    return out_dir / md.name, out_dir / page.name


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
    jobs = plan(files, out_dir)
    try:
        results = run_jobs(jobs + without_duplicates(finding_jobs(files), jobs), progress, workers)
        return write_report(results, out_dir, time.monotonic() - start, claims_for(experiments_dir))
    finally:  # what a killed worker could not remove itself (each file is otherwise whole or absent)
        for folder in (out_dir, out_dir / "figures"):
            remove_partials(folder)


__all__ = ["EXPERIMENTS_DIR", "FINDINGS", "SWEEPS", "failed_checks", "plan", "reproduce", "rig_volts_per_base_rate",
           "write_report"]

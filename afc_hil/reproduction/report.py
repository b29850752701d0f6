"""The reproduction report: every design of the experiment files in both conditions, each
disturbance where its condition has it, the claims' verdicts, and the disturbance sweeps.

``reproduce(out_dir, progress, experiments_dir, workers)`` plans the runs
(:mod:`afc_hil.reproduction.plan`), runs them in parallel (:func:`afc_hil.reproduction.sweep.run_jobs`),
and writes ``report.md`` and ``report.html`` (the same content, :mod:`afc_hil.reproduction.doc`)
with the figures under ``figures/`` and every run's metrics in ``metrics.json``. It then runs
the sweep files of :func:`map_sweep_files` through the sweeps engine (:mod:`afc_hil.sweeps`,
the same worker count) into ``sweeps/<name>/`` (table and figures) for the robustness maps. The sections
are :mod:`afc_hil.reproduction.sections` and :mod:`afc_hil.reproduction.why`; docs/review.md
describes the report.

Every file is written under a temporary name and renamed into place
(:mod:`afc_hil.sessions.atomic`): a report interrupted by Ctrl-C leaves the files of the
previous report, or the new ones, never a half-written one, and no temporary file.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from afc_hil import __version__
from afc_hil.sessions.atomic import atomic_write_text, remove_partials, staging_folder

from afc_hil.reproduction.claims import CLAIMS, Claim, claims_for, evaluate_all
from afc_hil.review.metrics import metrics_for_json
from afc_hil.reproduction.doc import Doc
from afc_hil.reproduction.findings import FINDINGS, rig_volts_per_base_rate
from afc_hil.reproduction.plan import REPLICATES, SWEEPS, finding_jobs, main_results, plan, run_key, without_duplicates
from afc_hil.reproduction.claims_view import VERDICT_LOOKS, claim_sections, claims_table, verdict_kind
from afc_hil.reproduction.fidelity import catch_table, claim_fidelity
from afc_hil.reproduction.fidelity_view import catch_section
from afc_hil.reproduction.sections import (SweepMap, errors_section, lqr_statement, maps_section, plant_sections,
                                           seeds_section, success_maps_section, sweep_section)
from afc_hil.reproduction.why import failed_checks
from afc_hil.reproduction.sweep import JobResult, run_jobs

#: Where the project's experiment files live.
EXPERIMENTS_DIR = Path(__file__).resolve().parents[2] / "experiments"
#: Where the project's sweep files live.
SWEEPS_DIR = Path(__file__).resolve().parents[2] / "sweeps"
#: The project's sweep files whose success maps the report shows (issue 9).
MAP_SWEEPS = ("p97_rip_tip_mass.toml", "p97_rip_bolts.toml")

Progress = Callable[[int, int], None]


def map_sweep_files(experiments_dir: Path) -> list[Path]:
    """The sweep files of the report's maps: ``<experiments_dir>/sweeps/*.toml`` if that folder
    exists, else the project's :data:`MAP_SWEEPS`."""
    own = Path(experiments_dir) / "sweeps"
    return sorted(own.glob("*.toml")) if own.is_dir() else [SWEEPS_DIR / name for name in MAP_SWEEPS]


def _shifted(progress: Progress | None, before: int, total: int) -> Progress | None:
    """``progress`` of one stage, counted as ``before`` done ahead of it, out of ``total`` overall."""
    if progress is None:
        return None
    return lambda done, _stage_total: progress(before + done, total)


def run_maps(sweeps: Sequence, out_dir: Path, workers: int | None, progress: Progress | None = None,
             before: int = 0, total: int = 0) -> list[SweepMap]:
    """Run each sweep (``afc_hil.sweeps``, local processes) into ``out_dir/sweeps/<name>/`` with its figures.

    ``progress`` counts their points after ``before`` others, out of ``total``.
    """
    from afc_hil.sweeps.engine import run_sweep
    from afc_hil.sweeps.executors import ExecutorOptions
    from afc_hil.sweeps.figures import draw_figures

    maps = []
    for sweep in sweeps:
        folder = out_dir / "sweeps" / sweep.name
        outcome = run_sweep(sweep, folder, options=ExecutorOptions(workers), progress=_shifted(progress, before, total))
        before += outcome.points
        rows = outcome.table.to_pylist()
        figures = draw_figures(sweep, rows, folder)
        maps.append(SweepMap(sweep, rows, next((f for f in figures if f.name == "success_map.png"), None)))
    return maps


def _metrics_file(results: Sequence[JobResult], out_dir: Path) -> None:
    atomic_write_text(out_dir / "metrics.json", json.dumps(
        [{"run": str(run_key(r)), "overrides": dict(r.job.disturbance_params), "seed": r.job.seed,
          "replicate": r.job.replicate, "error": r.error, "metrics": metrics_for_json(r.metrics)}
         for r in results], indent=1))


def claims_fidelity(results: Sequence[JobResult], claims: Sequence[Claim]) -> tuple[Mapping[str, object], Sequence]:
    """The fidelity engine's data (issue 10, :mod:`afc_hil.reproduction.fidelity`): its
    ``ClaimFidelity`` by claim id, and the catch statistics of every pendulum cell."""
    return {f.claim.id: f for f in claim_fidelity(results, claims)}, tuple(catch_table(results))


def _summary(verdicts) -> str:
    counts = {kind: sum(verdict_kind(v) == kind for v in verdicts) for kind in VERDICT_LOOKS}
    shown = ", ".join(f"{VERDICT_LOOKS[k].symbol} {n} {k}" for k, n in counts.items() if n)
    return (f"{len(verdicts)} claims: {shown} ('partly': fails, but holds under some seeds). The pendulum's "
            f"disturbed runs and every sweep cell were made under {REPLICATES} seeds; a claim that reads them holds "
            f"only if it holds under every seed.")


def write_report(results: Sequence[JobResult], out_dir: Path, elapsed_s: float,
                 claims: Sequence[Claim] = CLAIMS, maps: Sequence[SweepMap] = ()) -> tuple[Path, Path]:
    """Write ``report.md``, ``report.html`` and ``metrics.json`` from finished jobs, deciding
    ``claims``, with the sweep files' ``maps``.

    The report leads with the claims table and the success maps, then each claim with its
    runs' figures and its folded rule trace (:mod:`afc_hil.reproduction.claims_view`), then the
    tables behind them (docs/review.md, "Reading the report").
    """
    main = main_results(results)
    verdicts = evaluate_all(main, claims)
    fidelity, catch = claims_fidelity(results, claims)
    doc = Doc()
    doc.heading("afc-hil: reproduction of [P97] and [H13]", 1)
    doc.para(f"afc-hil {__version__}; {len(results)} runs in {elapsed_s:.0f} s; generated "
             f"{time.strftime('%Y-%m-%d %H:%M')}.", css="meta")
    doc.para(_summary(verdicts))
    doc.toc()
    doc.heading("Claims at a glance", 2)
    claims_table(doc, verdicts, fidelity)
    success_maps_section(doc, results, maps, out_dir)
    claim_sections(doc, verdicts, results, main, out_dir, fidelity)
    catch_section(doc, catch)
    doc.heading("Robustness of the LQR", 2)
    lqr_statement(doc, results)
    seeds_section(doc, results)
    sweep_section(doc, results)
    maps_section(doc, maps, out_dir)
    plant_sections(doc, results, out_dir)
    errors_section(doc, results)
    _metrics_file(results, out_dir)
    with staging_folder(out_dir) as stage:
        md, page = doc.write(stage)
    return out_dir / md.name, out_dir / page.name


def reproduce(out_dir: Path, progress: Callable[[int, int], None] | None = None,
              experiments_dir: Path = EXPERIMENTS_DIR, workers: int | None = None) -> tuple[Path, Path]:
    """Run every design of the experiment files and the sweep files of :func:`map_sweep_files`,
    and write the report into ``out_dir``.

    Returns
    -------
    (report.md, report.html)
    """
    files = sorted(Path(experiments_dir).glob("*.toml"))
    if not files:
        raise FileNotFoundError(f"no experiment files (*.toml) in {experiments_dir}")
    from afc_hil.sweeps.points import plan_points
    from afc_hil.sweeps.spec import load_sweep

    sweeps = [load_sweep(p) for p in map_sweep_files(experiments_dir)]  # a bad sweep file stops it before any run
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    jobs = plan(files, out_dir)
    jobs = jobs + without_duplicates(finding_jobs(files), jobs)
    total = len(jobs) + sum(len(plan_points(s)) for s in sweeps)
    try:
        results = run_jobs(jobs, _shifted(progress, 0, total), workers)
        maps = run_maps(sweeps, out_dir, workers, progress, len(jobs), total)
        return write_report(results, out_dir, time.monotonic() - start, claims_for(experiments_dir), maps)
    finally:  # what a killed worker could not remove itself (each file is otherwise whole or absent)
        for folder in (out_dir, out_dir / "figures", *(out_dir / "sweeps" / s.name for s in sweeps)):
            remove_partials(folder)


__all__ = ["EXPERIMENTS_DIR", "FINDINGS", "MAP_SWEEPS", "SWEEPS_DIR", "map_sweep_files", "run_maps", "SWEEPS", "failed_checks", "plan", "reproduce", "rig_volts_per_base_rate",
           "write_report"]

"""The sections of the reproduction report, each from the finished runs: the verdicts' words
and rule traces, the success maps, the seeds of the disturbed runs, the LQR's robustness, the
sweeps, one comparison table per plant with its figures (folded), the sweep files' robustness
maps, and the runs that stopped with an error. (The claims table and each claim's section are
:mod:`afc_hil.reproduction.claims_view`; why a failed claim fails, :mod:`afc_hil.reproduction.why`.)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from afc_hil.profiles import ProfileField
from afc_hil.profiles.plant_profile import DEFAULT_REPORT_COLUMNS as DEFAULT_COLUMNS

from afc_hil.reproduction.claims import BOLTS, IMPL, WATER, Verdict, keeps_balance_metrics
from afc_hil.reproduction.doc import Doc
from afc_hil.reproduction.plan import SWEEPS, SweepSpec, by_seed, sweep_cells
from afc_hil.reproduction.seed_status import CellStatus, legend, status_word
from afc_hil.review.outputs import format_metric
from afc_hil.reproduction.sweep import JobResult
from afc_hil.sweeps.figures import cells

#: Columns of the per-plant comparison table, by plant: each plant's profile's ``report_columns``
#: (afc_hil.profiles); a plant without a profile gets ``DEFAULT_COLUMNS``.
REPORT_COLUMNS = ProfileField("report columns", "report_columns")


def with_unit(column: str, runs: Sequence[JobResult]) -> str:
    """``column (unit)`` with the unit the runs' metrics are in (the bare name if none)."""
    unit = next((r.units[column] for r in runs if r.units.get(column)), "")
    return f"{column} ({unit})" if unit else column


# ----------------------------------------------------------------------------- claims


def verdict_text(v: Verdict) -> str:
    """``holds``, ``fails`` or ``not measured``, with the seed count when seeds were repeated."""
    return f"{v.verdict} ({v.seed_count} seeds)" if v.seeds > 1 else v.verdict


def check_lines(v: Verdict) -> list[str]:
    """The verdict's evaluated checks, one ``[ok] …`` or ``[NO] …`` line each (empty if none)."""
    return [f"[{'ok' if ln.passed else 'NO'}] {ln.text}" for ln in v.lines]


# ----------------------------------------------------------------------------- seeds


def seeds_section(doc: Doc, results: Sequence[JobResult]) -> None:
    """The repeated (disturbed) claim runs: each seed's outcome and the cell's count."""
    groups = [g for g in by_seed(results).values() if len(g) > 1]
    if not groups:
        return
    n = max(len(g) for g in groups)
    doc.heading("Seeds of the disturbed runs", 2)
    doc.para(legend(n))
    rows = []
    for g in sorted(groups, key=lambda g: (g[0].job.disturbance, g[0].controller or g[0].job.experiment.stem)):
        done = [r for r in g if not r.error]
        cells = [f"{'error' if r.error else status_word(r.metrics)} (seed {r.job.seed})" for r in g]
        rows.append([done[0].controller if done else g[0].job.experiment.stem, g[0].job.disturbance,
                     CellStatus.of([r.metrics for r in done]).text if done else "—", *cells, *[""] * (n - len(g))])
    doc.table(["controller", "disturbance", "keeps balance", *(f"seed #{i + 1}" for i in range(n))], rows)


def lqr_statement(doc: Doc, results: Sequence[JobResult]) -> None:
    """Whether the LQR survives bolts and water at the default strengths, under how many seeds."""
    groups = by_seed(results)
    cells = {d: [r.metrics for r in groups.get(("p97_rip_lqr", IMPL, d, ""), []) if not r.error] for d in (BOLTS, WATER)}
    if not all(cells.values()):
        return
    status = {d: CellStatus.of(m) for d, m in cells.items()}
    counts = " and ".join(f"{d} under {s.kept}/{s.seeds} seeds" for d, s in status.items())
    if all(s.all_keep for s in status.values()):
        doc.para(f"The bench agrees with models.md A.11–A.12, not with [P97]: on the faithful rig the LQR keeps "
                 f"balance at the default strengths with {counts}. The sweeps below show where each controller "
                 f"does fail.")
    elif not any(s.kept for s in status.values()):
        doc.para(f"Here the LQR fails with bolts and with water under every seed, as [P97] found (models.md "
                 f"A.11–A.12 expected it to survive at the default strengths); it keeps balance with {counts}.")
    else:
        doc.para(f"The LQR's robustness depends on the seed: it keeps balance with {counts} at the default "
                 f"strengths; [P97] found it failing with both, models.md A.11–A.12 expected it to survive.")


# ----------------------------------------------------------------------------- sweeps


def _sweep_line(controller: str, sweep: SweepSpec, status: Mapping[float, CellStatus]) -> str:
    levels = [x for x in sweep.levels if x in status]
    first_lost = next((x for x in levels if status[x].any_fails), None)
    all_lost = next((x for x in levels if status[x].kept == 0), None)
    if first_lost is None:
        return f"{controller}: keeps balance under every seed up to {sweep.parameter} = {max(levels):g} {sweep.unit}"
    text = f"{controller}: first loses balance under a seed at {sweep.parameter} = {first_lost:g} {sweep.unit}"
    return text + (f", under every seed at {all_lost:g} {sweep.unit}" if all_lost is not None else
                   ", under no level under every seed")


def sweep_section(doc: Doc, results: Sequence[JobResult]) -> None:
    """Each sweep's table of cells, its lines, its saturation times (its success map is in
    :func:`success_maps_section`, near the top)."""
    for sweep in SWEEPS:
        cells = sweep_cells(results, sweep)
        if not cells:
            continue
        doc.heading(f"Sweep: {sweep.disturbance}, {sweep.parameter} ({sweep.unit})", 2)
        doc.para(legend(max(len(runs) for runs in cells.values())))
        controllers = sorted({c for c, _ in cells})
        status = {c: {x: CellStatus.of([r.metrics for r in cells[(c, x)]]) for x in sweep.levels if (c, x) in cells}
                  for c in controllers}
        header = ["controller", *(f"{x:g}" for x in sweep.levels)]
        doc.table(header, [[c] + [status[c][x].text if x in status[c] else "—" for x in sweep.levels]
                           for c in controllers])
        doc.pre([_sweep_line(c, sweep, status[c]) for c in controllers])
        doc.para("Time (s) of the first tick at the ±5 V limit, from 1 s after the catch, under each seed "
                 "(one value where every seed gives the same; — never):")
        doc.table(header, [[c] + [_per_seed(cells[(c, x)], "time_to_first_saturation") if (c, x) in cells else "—"
                                  for x in sweep.levels] for c in controllers])


def _success_map(sweep: SweepSpec, cells: Mapping[tuple[str, float], Sequence[JobResult]], out_dir: Path) -> Path:
    """The fraction of seeds keeping balance per controller over the sweep's levels, as a figure
    (``figures/sweep_<disturbance>.png``, :func:`afc_hil.sweeps.figures.success_map`)."""
    from afc_hil.sweeps.figures import success_map

    rows = [{"controller": c, sweep.parameter: level, "rule_keeps_balance": keeps_balance_metrics(r.metrics)}
            for (c, level), runs in sorted(cells.items()) for r in runs]
    return success_map(rows, (sweep.parameter,), {sweep.parameter: sweep.unit}, "keeps_balance",
                       out_dir / "figures" / f"sweep_{sweep.disturbance}.png")


def success_maps_section(doc: Doc, results: Sequence[JobResult], maps: Sequence["SweepMap"], out_dir: Path) -> None:
    """Every success map side by side: the reproduction's sweeps' (drawn here) and the sweep
    files' (``maps``, drawn by the sweeps engine); their tables are in the sections further down."""
    shown: list[tuple[Path, str]] = []
    for sweep in SWEEPS:
        cells = sweep_cells(results, sweep)
        if cells:
            shown.append((_success_map(sweep, cells, out_dir), f"Sweep {sweep.disturbance}: the fraction of seeds "
                          f"under which each design keeps balance, over {sweep.parameter} ({sweep.unit})"))
    shown += [(m.figure, f"Map {m.sweep.name}: the fraction of seeds under which each design's {m.sweep.success} "
               f"holds") for m in maps if m.figure is not None]
    if not shown:
        return
    doc.heading("Success maps", 2)
    doc.para("How strong a disturbance each design survives: per design and strength, the fraction of seeds under "
             "which it keeps balance. The tables behind them are in the sweep and map sections below.")
    with doc.gallery("maps"):
        for path, caption in shown:
            doc.image(str(path.relative_to(out_dir)), caption)


def _per_seed(runs: Sequence[JobResult], metric: str) -> str:
    """The metric under each seed (``4.19 / 4.16 / —``), once when every seed gives the same."""
    shown = [format_metric(r.metrics.get(metric, math.nan)) for r in runs]
    return shown[0] if len(set(shown)) == 1 else " / ".join(shown)


# ----------------------------------------------------------------------------- maps


@dataclass(frozen=True)
class SweepMap:
    """A sweep file run for the report: the sweep, its table's rows, its success map.

    Attributes
    ----------
    sweep : afc_hil.sweeps.spec.Sweep
    rows : sequence of mapping
        The sweep table's rows (``controller``, the axes, ``seed``, ``rule_<name>``, ...).
    figure : Path or None
        Its success map (None: the sweep's axes allow none).
    """

    sweep: object
    rows: Sequence[Mapping[str, object]]
    figure: Path | None


def seeds_kept(rows: Sequence[Mapping[str, object]], rule: str) -> tuple[int, int]:
    """``(k, n)``: of the ``n`` rows (seeds) of a cell, ``k`` whose rule holds (a failed point does not)."""
    return sum(1 for r in rows if r.get(f"rule_{rule}") is True), len(rows)


def map_limits(levels: Mapping[float, tuple[int, int]]) -> tuple[float | None, float | None, float | None]:
    """Where a design's balance ends on a one-axis map, from each level's ``(k, n)``.

    Returns
    -------
    (every seed kept up to, largest level with every seed kept, first level with a seed lost)
        Each None where there is no such level.
    """
    order = sorted(levels)
    lost = [x for x in order if levels[x][0] < levels[x][1]]
    first_lost = lost[0] if lost else None
    up_to = [x for x in order if first_lost is None or x < first_lost]
    full = [x for x in order if levels[x][0] == levels[x][1]]
    return (up_to[-1] if up_to else None), (full[-1] if full else None), first_lost


def _map_rows(m: SweepMap) -> list[list[str]]:
    axis = m.sweep.axes[0]
    rows = []
    for controller, cell_map in sorted(cells(m.rows, (axis.name,)).items()):
        levels = {key[0]: seeds_kept(runs, m.sweep.success) for key, runs in cell_map.items()}
        up_to, full, first_lost = map_limits(levels)
        shown = lambda x: "—" if x is None else f"{x:g}"  # noqa: E731
        lost = "none" if first_lost is None else f"{first_lost:g} ({levels[first_lost][0]}/{levels[first_lost][1]})"
        rows.append([controller, shown(up_to), shown(full), lost])
    return rows


def maps_section(doc: Doc, maps: Sequence[SweepMap], out_dir: Path) -> None:
    """The sweep files' success maps (``afc_hil.sweeps``) and, for a one-axis map, per controller
    where it keeps balance under every seed."""
    if not maps:
        return
    doc.heading("Robustness maps", 2)
    doc.para("Sweep files run by the sweeps engine (docs/sweeps.md); each point's table is in "
             "sweeps/<name>/points.csv. A design keeps balance at a level when the sweep's success rule holds "
             "under every seed; 'k/n' counts the seeds under which it held.")
    for m in maps:
        s = m.sweep
        doc.heading(f"Map: {s.name}", 3)
        doc.para(f"{s.description}: {len(m.rows)} points, {s.conditions} conditions, {s.disturbance}; "
                 f"success rule {s.success}: {next(r.text for r in s.rules if r.name == s.success)}.")
        if m.figure is not None:
            doc.para(f"Its success map is under Success maps, near the top ({m.figure.relative_to(out_dir)}).")
        if len(s.axes) == 1 and m.rows:
            unit = f" ({s.axes[0].unit})" if s.axes[0].unit else ""
            doc.table(["controller", f"every seed kept up to{unit}", f"largest level with every seed kept{unit}",
                       f"first level with a seed lost{unit} (k/n kept)"], _map_rows(m))


# ----------------------------------------------------------------------------- plants


def _panel_figure(exp, conditions: str, disturbance: str, variant: str) -> str:
    for panel in exp.panels:
        if (panel.conditions, panel.disturbance) == (conditions, disturbance) and not variant:
            return panel.figure
    return f"{exp.paper_figure} (no panel of this run)" if exp.paper_figure else "none"


def plant_sections(doc: Doc, results: Sequence[JobResult], out_dir: Path) -> None:
    """One table per plant (each run at its file's own seed; the other seeds are in "Seeds"),
    with units in the headers, and the figures captioned with the paper figure they reproduce."""
    from afc_hil.experiment.loading import load_experiment

    main = [r for r in results if not r.job.disturbance_params and r.job.replicate == 0]
    experiments: dict[Path, object] = {}  # each file loaded once for the whole report

    def panel_figure(r: JobResult) -> str:
        path = r.job.experiment
        if path not in experiments:
            experiments[path] = load_experiment(path)
        return _panel_figure(experiments[path], r.job.conditions, r.job.disturbance, r.job.variant)

    for plant in sorted({r.plant for r in main if r.plant}):
        runs = [r for r in main if r.plant == plant]
        columns = REPORT_COLUMNS.get(plant) if plant in REPORT_COLUMNS else DEFAULT_COLUMNS
        doc.heading(f"{plant}", 2)
        figures = [panel_figure(r) for r in runs]  # once per run, for its row and its figure's caption
        rows = [[r.controller, r.job.conditions, r.job.disturbance + (f" ({r.job.variant})" if r.job.variant else ""),
                 fig, *(format_metric(r.metrics.get(c, math.nan)) for c in columns)] for r, fig in zip(runs, figures)]
        doc.table(["controller", "conditions", "disturbance", "paper figure", *(with_unit(c, runs) for c in columns)], rows)
        drawn = [(r, fig) for r, fig in zip(runs, figures) if r.job.figure is not None and r.job.figure.exists()]
        if drawn:
            with doc.folded(f"The figures of the {len(drawn)} {plant} runs"), doc.gallery():
                for r, fig in drawn:
                    doc.image(str(r.job.figure.relative_to(out_dir)),
                              f"{r.controller}, {r.job.conditions}, {r.job.disturbance} {r.job.variant}: reproduces {fig}")


def errors_section(doc: Doc, results: Sequence[JobResult]) -> None:
    failed = [r for r in results if r.error]
    if failed:
        doc.heading("Runs that stopped with an error", 2)
        doc.table(["experiment", "conditions", "disturbance", "overrides", "seed", "error"],
                  [[r.job.experiment.name, r.job.conditions, r.job.disturbance, str(dict(r.job.disturbance_params)),
                    "file's" if r.job.seed is None else str(r.job.seed), r.error] for r in failed])

"""Which runs the reproduction makes, and how their results are grouped for the claims.

:func:`plan` lists every run of the report: each experiment file in each of its conditions
with each disturbance allowed there, the report's controller variants, and the sweeps;
:func:`finding_jobs` adds the findings' variant runs. The pendulum's disturbed runs in
implementation, its nominal and ideal runs, and every sweep cell are made under
``REPLICATES`` seeds (the file's seed and REPLICATES - 1 derived from it, :func:`~afc_hil.reproduction.sweep
.replicate_seeds`): one seed per cell was not enough to call a design robust (docs/reproduction.md).
The tables (which runs are repeated, how often) are data: ``experiments/claims/plan.toml``;
the sweeps are sweep files (``sweeps/reproduce_bolts.toml``, ``sweeps/reproduce_water.toml``,
docs/sweeps.md) whose points the sweeps' point runner makes, one job per point, on each
experiment file of the sweep's plant.
"""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from afc_hil.reproduction.claims import IMPL, Run
from afc_hil.reproduction.data_files import PROJECT_CLAIMS_DIR, ClaimsData, check_keys, get_typed, read_claims_data
from afc_hil.reproduction.findings import FINDINGS
from afc_hil.reproduction.sweep import REPORT_VARIANTS, Job, JobResult, replicate_seeds
from afc_hil.sweeps.points import plan_points
from afc_hil.sweeps.spec import Sweep, SweepError, load_sweep

@dataclass(frozen=True)
class SweepSpec:
    """A sweep of one disturbance parameter over levels, for one plant's designs."""

    plant: str
    disturbance: str
    parameter: str
    unit: str
    levels: tuple[float, ...]
    #: The sweep file whose points the jobs are (None: a sweep of plan.toml's ``[[sweeps]]``).
    sweep: Sweep | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Protocol:
    """A second protocol for a plant's claims: every run of the plant made again with ``variant``."""

    name: str
    plant: str
    variant: str
    label: str


_SWEEP_KEYS = ("plant", "disturbance", "parameter", "unit", "levels")
_PROTOCOL_KEYS = ("plant", "variant", "label")
_REPLICATED_KEYS = ("plant", "conditions", "disturbance")


def sweeps_of(data: ClaimsData) -> tuple[SweepSpec, ...]:
    """The ``[[sweeps]]`` of the claims files."""
    sweeps = []
    for entry in data.array("sweeps"):
        table = check_keys(entry, entry.value, _SWEEP_KEYS, _SWEEP_KEYS)
        levels = get_typed(entry, table, "levels", list)
        if not levels or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in levels):
            raise entry.error(f"must be a non-empty array of numbers, got {levels!r}", ".levels")
        sweeps.append(SweepSpec(*(get_typed(entry, table, k, str) for k in _SWEEP_KEYS[:4]),
                                tuple(float(x) for x in levels)))
    return tuple(sweeps)


#: The reproduction's sweep files.
SWEEP_FILES = tuple(Path(__file__).resolve().parents[2] / "sweeps" / f"reproduce_{name}.toml" for name in ("bolts", "water"))


def sweep_spec(sweep: Sweep) -> SweepSpec:
    """A reproduction sweep from its sweep file: one axis, a parameter of the file's disturbance
    (``disturbances.<disturbance>.params.<parameter>``), the plant of its first experiment."""
    from afc_hil.experiment.loading import load_experiment

    paths = [a.path.parts for a in sweep.axes]
    if len(paths) != 1 or paths[0][:3] != ("disturbances", sweep.disturbance, "params") or len(paths[0]) != 4:
        raise SweepError(f"{sweep.path}: a reproduction sweep has one axis, "
                         f"disturbances.{sweep.disturbance}.params.<parameter>")
    axis = sweep.axes[0]
    plant = load_experiment(sweep.experiments[0], check_controller=False).plant
    return SweepSpec(plant, sweep.disturbance, paths[0][3], axis.unit, tuple(float(x) for x in axis.values), sweep)


def sweep_jobs(spec: SweepSpec, path: Path) -> list[Job]:
    """The jobs of ``spec``'s sweep file on experiment ``path``: one per point (level, then seed)."""
    points = plan_points(dataclasses.replace(spec.sweep, experiments=(path,)))
    return [Job(path, p.conditions, spec.disturbance, disturbance_params=((spec.parameter, dict(p.columns)[spec.sweep.axes[0].name]),),
                seed=p.seed, replicate=p.replicate, point=p) for p in points]


def replication_of(data: ClaimsData) -> tuple[int, frozenset[tuple[str, str, str]]]:
    """``[replication]``: the seeds per repeated cell and the (plant, conditions, disturbance)
    runs repeated (one seed and none when the files have no such table)."""
    table = data.table("replication")
    seeds_entry, runs_entry = table.get("seeds"), table.get("runs")
    unknown = sorted(set(table) - {"seeds", "runs"})
    if unknown:
        raise table[unknown[0]].error("unknown key (known: seeds, runs)")
    seeds = 1
    if seeds_entry is not None:
        seeds = seeds_entry.value
        if not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 1:
            raise seeds_entry.error(f"must be a whole number >= 1, got {seeds!r}")
    runs: set[tuple[str, str, str]] = set()
    for i, row in enumerate(runs_entry.value if runs_entry is not None else ()):
        check_keys(runs_entry, row, _REPLICATED_KEYS, _REPLICATED_KEYS, f"[{i}]")
        runs.add(tuple(get_typed(runs_entry, row, k, str, subkey=f"[{i}]") for k in _REPLICATED_KEYS))
    return seeds, frozenset(runs)


def protocols_of(data: ClaimsData) -> tuple[Protocol, ...]:
    """``[protocols.<name>]``: the protocols besides the paper's, each a variant run on every run
    of its plant (the variant must exist for every design of the plant the plan runs)."""
    out = []
    for name, entry in data.table("protocols").items():
        table = check_keys(entry, entry.value, _PROTOCOL_KEYS, _PROTOCOL_KEYS)
        out.append(Protocol(name, *(get_typed(entry, table, k, str) for k in _PROTOCOL_KEYS)))
    return tuple(out)


_PROJECT_DATA = read_claims_data([PROJECT_CLAIMS_DIR])

#: The protocols besides the paper's (experiments/claims/plan.toml ``[protocols]``): "balance",
#: the pendulum's runs started in balance near upright (variant ``balance_only``).
PROTOCOLS: tuple[Protocol, ...] = protocols_of(_PROJECT_DATA)

#: Seeds per repeated cell, and the runs made under every seed, by (plant, conditions,
#: disturbance): experiments/claims/plan.toml ``[replication]`` (5 seeds; every pendulum run the
#: claims read, issue 10). Every sweep cell is repeated too. Each protocol of :data:`PROTOCOLS`
#: repeats all of a plant's runs with its variant (:func:`plan`).
REPLICATES, REPLICATED = replication_of(_PROJECT_DATA)

#: The sweeps (the sweep files :data:`SWEEP_FILES`): how strong must the bolts' rattle or the
#: tip load be before a design fails (models.md A.11–A.12 found the LQR more robust than [P97] did).
SWEEPS: tuple[SweepSpec, ...] = tuple(sweep_spec(load_sweep(f, check_experiments=False)) for f in SWEEP_FILES)


def _seeded(job: Job, seed: int, n: int) -> list[Job]:
    """``job`` under the ``n`` seeds of :func:`replicate_seeds` (a figure for the first only)."""
    from dataclasses import replace

    return [replace(job, seed=s, replicate=i, figure=job.figure if i == 0 else None)
            for i, s in enumerate(replicate_seeds(seed, n))]


def plan(experiments: Sequence[Path], out_dir: Path) -> list[Job]:
    """Every run of the report: each file × its conditions × the disturbances allowed there
    (``REPLICATED`` ones under ``REPLICATES`` seeds) and the sweeps (every cell under
    ``REPLICATES`` seeds), all of them again under each protocol of ``PROTOCOLS`` whose plant
    the file has (its variant), then the controller variants (ideal conditions)."""
    from afc_hil.experiment.loading import load_experiment

    jobs: list[Job] = []
    for path in experiments:
        exp = load_experiment(path)
        own: list[Job] = []
        for cond in exp.conditions_available:
            for dist in exp.disturbances_for(cond):
                job = Job(path, cond, dist, figure=out_dir / "figures" / f"{exp.name}-{cond}-{dist}.png")
                n = REPLICATES if (exp.plant, cond, dist) in REPLICATED else 1
                own += _seeded(job, exp.seed, n)
        for sweep in SWEEPS:
            if sweep.plant == exp.plant and sweep.disturbance in exp.disturbances_for(IMPL):
                own += sweep_jobs(sweep, path)
        jobs += own
        for protocol in PROTOCOLS:
            if protocol.plant == exp.plant:
                jobs += [_under_protocol(j, protocol, exp.name, out_dir) for j in own]
        for variant in REPORT_VARIANTS.get(exp.controller_id, ()):
            cond = exp.conditions_available[0]
            jobs.append(Job(path, cond, "nominal", variant, figure=out_dir / "figures" / f"{exp.name}-{cond}-{variant}.png"))
    return jobs


def _under_protocol(job: Job, protocol: Protocol, name: str, out_dir: Path) -> Job:
    """``job`` with the protocol's variant (its figure named after the variant)."""
    figure = None if job.figure is None else out_dir / "figures" / f"{name}-{job.conditions}-{job.disturbance}-{protocol.variant}.png"
    return dataclasses.replace(job, variant=protocol.variant, figure=figure)


def finding_jobs(experiments: Sequence[Path]) -> list[Job]:
    """The variant runs the findings need (the bench's own runs are already in the plan); one
    seed each, the file's: they are labelled alternatives, not robustness verdicts."""
    by_stem = {p.stem: p for p in experiments}
    jobs = {Job(by_stem[pr.experiment], pr.conditions, d, v)
            for f in FINDINGS for pr in f.probes if pr.experiment in by_stem
            for d in pr.disturbances for v in pr.variants if v}
    return sorted(jobs, key=lambda j: (j.experiment.name, j.conditions, j.disturbance, j.variant))


def _identity(job: Job) -> tuple:
    return (job.experiment, job.conditions, job.disturbance, job.variant, job.disturbance_params, job.replicate)


def without_duplicates(extra: Sequence[Job], planned: Sequence[Job]) -> list[Job]:
    """``extra`` without the runs ``planned`` already makes (the same run, figure aside): a
    finding's variant that the report runs anyway (H13 as printed) is run once."""
    seen = {_identity(j) for j in planned}
    return [j for j in extra if _identity(j) not in seen]


def run_key(r: JobResult) -> Run:
    return Run(r.controller, r.job.conditions, r.job.disturbance, r.job.variant)


def by_seed(results: Sequence[JobResult]) -> dict[tuple, list[JobResult]]:
    """The non-sweep results grouped by (experiment stem, conditions, disturbance, variant),
    each group in seed order (the file's seed first); errored runs included."""
    groups: dict[tuple, list[JobResult]] = defaultdict(list)
    for r in results:
        if not r.job.disturbance_params:
            groups[(r.job.experiment.stem, r.job.conditions, r.job.disturbance, r.job.variant)].append(r)
    return {k: sorted(v, key=lambda r: r.job.replicate) for k, v in groups.items()}


def main_results(results: Sequence[JobResult]) -> dict[Run, Mapping[str, float] | tuple[Mapping[str, float], ...]]:
    """Metrics of the non-sweep runs, by :class:`Run` (what the claims read): one mapping for a
    run made once, a tuple in seed order for a repeated one. A run whose seeds did not all
    finish is left out (its claims are "not measured"; the errors section names the run)."""
    out: dict[Run, Mapping[str, float] | tuple[Mapping[str, float], ...]] = {}
    for group in by_seed(results).values():
        if any(r.error for r in group):
            continue
        metrics = tuple(r.metrics for r in group)
        out[run_key(group[0])] = metrics[0] if len(metrics) == 1 else metrics
    return out


def sweep_cells(results: Sequence[JobResult], sweep: SweepSpec, variant: str = "") -> dict[tuple[str, float], list[JobResult]]:
    """A sweep's finished runs by (controller, level), each cell in seed order: the paper's
    protocol (``variant`` "") or a protocol's variant (``"balance_only"``)."""
    cells: dict[tuple[str, float], list[JobResult]] = defaultdict(list)
    for r in results:
        level = dict(r.job.disturbance_params).get(sweep.parameter)
        if level is not None and r.job.disturbance == sweep.disturbance and not r.error and r.job.variant == variant:
            cells[(r.controller, level)].append(r)
    return {k: sorted(v, key=lambda r: r.job.replicate) for k, v in cells.items()}

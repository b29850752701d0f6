"""Batches of runs in parallel worker processes: the reproduction's runs and its sweeps.

A :class:`Job` names one run (experiment file, conditions, disturbance, a variant's controller
parameters, disturbance-strength overrides, the seed); :func:`replicate_seeds` gives a cell's
seeds (the file's and n - 1 derived from it); :func:`run_jobs` runs jobs over a process pool
(the machine's cores) and returns each one's metrics, or the error that stopped it, so one
failing run never hides the others.

The pool is the bench's one process pool, :func:`afc_hil.sweeps.pool.run_in_pool` (the
sweeps' local executor too): workers from a fork server (the parent, which runs rich's
refresh thread, is never forked) that ignore Ctrl-C; on Ctrl-C (or any exception in the
parent) the workers are terminated (SIGTERM; a worker exits at once, removing the figure it
was writing, since figures are written under a temporary name and renamed) and the error
re-raised; no worker outlives :func:`run_jobs`. A sweep cell's job carries its sweep point
(:class:`afc_hil.sweeps.points.Point`) and is run like every other job, with the disturbance's
parameter at the point's level and the point's seed; the run releases the plant from its
``[plant.initial]`` under that seed (afc_hil/experiment/runner.py, ``released_initial``), with
the variant's spread of the release where it gives one (:func:`with_release`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from afc_hil.reproduction.data_files import (PROJECT_CLAIMS_DIR, ClaimsData, Entry, check_keys, frozen,
                                             get_typed, read_claims_data)
from afc_hil.sessions.atomic import atomic_path
from afc_hil.sweeps.points import Point, replicate_seeds
from afc_hil.sweeps.pool import run_in_pool


@dataclass(frozen=True)
class Variant:
    """A labelled change to an experiment, for the report's extra runs and targeted experiments.

    Never used by the default runs: each variant's runs are reported under its name and
    label, so a reader can tell the bench's settings from an alternative tried.

    Attributes
    ----------
    label : str
        What the variant is and why it was tried (printed in the report).
    controller_params : mapping
        Controller parameters over the file's, in every condition (over
        ``[controller.conditions.<name>]`` too).
    plant_params : mapping
        Plant parameters over the condition's, in ``conditions``.
    sensors : mapping of str to tuple of instrument tables
        Sensor chains replaced in ``conditions`` (e.g. an encoder read with an offset).
    actuator : tuple of instrument tables or None
        The actuator chain replaced in ``conditions`` (None: unchanged).
    conditions : str
        Where ``plant_params``, ``sensors`` and ``actuator`` apply.
    initial : mapping
        Initial values over the file's ``[plant.initial]`` (every condition), e.g. the
        pendulum started upright for the balance-only protocol.
    release : mapping or None
        The spread of the release over the plant's own (``angle_spread``, ``rate_spread``:
        :class:`afc_hil.experiment.conditions.Release`); None: the plant's.
    """

    label: str
    controller_params: Mapping[str, object] = field(default_factory=lambda: MappingProxyType({}))
    plant_params: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    sensors: Mapping[str, tuple] = field(default_factory=lambda: MappingProxyType({}))
    actuator: tuple | None = None
    conditions: str = "implementation"
    initial: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    release: Mapping[str, float] | None = None


_VARIANT_KEYS = ("label", "controller_params", "plant_params", "sensors", "actuator", "conditions", "initial", "release")


def _chain(entry: Entry, value, subkey: str) -> tuple:
    """An instrument chain of a variant: an array of instrument tables, each read-only."""
    if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
        raise entry.error(f"must be an array of instrument tables, got {value!r}", subkey)
    return tuple(MappingProxyType(frozen(t, top=False)) for t in value)


def variant_of(entry: Entry, table, subkey: str = "") -> Variant:
    """One ``[variants.<controller>.<name>]`` table as a :class:`Variant`."""
    check_keys(entry, table, _VARIANT_KEYS, ("label",), subkey)
    sensors = get_typed(entry, table, "sensors", dict, default={}, subkey=subkey)
    actuator = table.get("actuator")
    return Variant(get_typed(entry, table, "label", str, subkey=subkey),
                   controller_params=frozen(get_typed(entry, table, "controller_params", dict, default={}, subkey=subkey)),
                   plant_params=frozen(get_typed(entry, table, "plant_params", dict, default={}, subkey=subkey)),
                   sensors=MappingProxyType({name: _chain(entry, chain, f"{subkey}.sensors.{name}")
                                             for name, chain in sensors.items()}),
                   actuator=None if actuator is None else _chain(entry, actuator, f"{subkey}.actuator"),
                   conditions=get_typed(entry, table, "conditions", str, default="implementation", subkey=subkey),
                   initial=frozen(get_typed(entry, table, "initial", dict, default={}, subkey=subkey)),
                   release=_release(entry, table, subkey))


def _release(entry: Entry, table, subkey: str) -> Mapping[str, float] | None:
    """A variant's ``release = { angle_spread = …, rate_spread = … }`` (None if absent)."""
    if "release" not in table:
        return None
    value = get_typed(entry, table, "release", dict, subkey=subkey)
    check_keys(entry, value, ("angle_spread", "rate_spread"), ("angle_spread", "rate_spread"), f"{subkey}.release")
    for key, x in value.items():
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not (x >= 0 and math.isfinite(x)):
            raise entry.error(f"must be a finite number >= 0, got {x!r}", f"{subkey}.release.{key}")
    return MappingProxyType({k: float(v) for k, v in value.items()})


def _variant_set(entry: Entry, sets: Mapping[str, Entry]) -> dict[str, Variant]:
    """A controller's variants: those of the sets it ``include``s, then its own tables."""
    if not isinstance(entry.value, dict):
        raise entry.error(f"must be a table of variants, got {entry.value!r}")
    out: dict[str, Variant] = {}
    for set_name in get_typed(entry, entry.value, "include", list, default=[]):
        if set_name not in sets:
            raise entry.error(f"unknown variant set {set_name!r} (known: {', '.join(sorted(sets))})", ".include")
        out.update(_variant_set(sets[set_name], {}))
    for name, table in entry.value.items():
        if name != "include":
            out[name] = variant_of(entry, table, f".{name}")
    return out


def variants_of(data: ClaimsData) -> Mapping[str, Mapping[str, Variant]]:
    """The variants of the claims files (``[variants.<controller>.<name>]``), by controller id, then name."""
    sets = data.table("variant_sets")
    return MappingProxyType({cid: MappingProxyType(_variant_set(entry, sets))
                             for cid, entry in data.table("variants").items()})


def report_variants_of(data: ClaimsData, variants: Mapping[str, Mapping[str, Variant]]) -> Mapping[str, tuple[str, ...]]:
    """``[report_variants]``: the variants the report runs for the claims table, by controller id."""
    out = {}
    for cid, entry in data.table("report_variants").items():
        names = entry.value
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise entry.error(f"must be an array of variant names, got {names!r}")
        unknown = [n for n in names if n not in variants.get(cid, {})]
        if unknown:
            raise entry.error(f"{cid} has no variant {unknown[0]!r}")
        out[cid] = tuple(names)
    return MappingProxyType(out)


_PROJECT_DATA = read_claims_data([PROJECT_CLAIMS_DIR])

#: Variants by controller id, then by name: the report's extra runs ([H13] printed) and the
#: targeted experiments of its findings (experiments/claims/variants.toml, docs/reproduction.md).
VARIANTS: Mapping[str, Mapping[str, Variant]] = variants_of(_PROJECT_DATA)
#: Variants the report runs for the claims table (the others serve the findings only).
REPORT_VARIANTS: Mapping[str, tuple[str, ...]] = report_variants_of(_PROJECT_DATA, VARIANTS)
#: The static-tilt alternative's turn of the encoder's upright reference (rad): its
#: ``start_reading`` minus π (variants.toml, A.12's first conjecture) [proposed].
STATIC_TILT_RAD = VARIANTS["rip_lqr"]["static_tilt"].sensors["pend_angle"][0]["start_reading"] - math.pi


@dataclass(frozen=True)
class Job:
    """One run to make.

    Attributes
    ----------
    experiment : Path
        The experiment file.
    conditions, disturbance : str
    variant : str
        A key of ``VARIANTS[controller]`` ("" for the file's own parameters).
    disturbance_params : tuple of (str, float)
        Overrides of the disturbance's plant parameters (a sweep's strength).
    figure : Path or None
        Where to draw the session's figure (None: no figure).
    seed : int or None
        The run's seed (None: the experiment file's).
    replicate : int
        Which of a cell's seeds this is (0: the file's own seed, see :func:`replicate_seeds`).
    point : Point or None
        A sweep cell's point (:mod:`afc_hil.sweeps`): the job is run by the sweeps' point
        runner (the same run: the file, its disturbance's parameter at the level, the seed).
    """

    experiment: Path
    conditions: str
    disturbance: str = "nominal"
    variant: str = ""
    disturbance_params: tuple[tuple[str, float], ...] = ()
    figure: Path | None = None
    seed: int | None = None
    replicate: int = 0
    point: Point | None = None


@dataclass(frozen=True)
class JobResult:
    """What a job measured (``metrics``, with each metric's ``units``), or why it stopped (``error``)."""

    job: Job
    controller: str = ""
    plant: str = ""
    paper_figure: str = ""
    metrics: Mapping[str, float] = field(default_factory=dict)
    error: str = ""
    units: Mapping[str, str] = field(default_factory=dict)


def with_variant(exp, variant: str):
    """The experiment changed as ``VARIANTS[controller][variant]`` says ("" : unchanged)."""
    if not variant:
        return exp
    v = VARIANTS[exp.controller_id][variant]
    exp = _with_controller_params(exp, v.controller_params)
    if v.initial:
        exp = dataclasses.replace(exp, plant_config=dataclasses.replace(
            exp.plant_config, initial=MappingProxyType({**exp.plant_config.initial, **v.initial})))
    return _with_condition(exp, v)


def with_release(exp, variant: str = ""):
    """The experiment with the plant's :class:`~afc_hil.experiment.conditions.Release` spread as
    ``VARIANTS[controller][variant]`` gives it (``release = {angle_spread, rate_spread}``);
    unchanged without one, or for a plant without a release. The run applies the release
    under its own seed (afc_hil/experiment/runner.py)."""
    from afc_hil.experiment.conditions import Release

    pc = exp.plant_conditions
    spread = VARIANTS[exp.controller_id][variant].release if variant else None
    if spread is None or pc.release is None:
        return exp
    release = Release(pc.release.angle, pc.release.rate, spread["angle_spread"], spread["rate_spread"])
    return dataclasses.replace(exp, plant_conditions=dataclasses.replace(pc, release=release))


def _with_controller_params(exp, overrides: Mapping[str, object]):
    if not overrides:
        return exp
    c = exp.controller
    by_conditions = MappingProxyType({name: MappingProxyType({**table, **overrides})
                                      for name, table in c.by_conditions.items()})
    params = MappingProxyType({**c.params, **overrides})
    return dataclasses.replace(exp, controller=dataclasses.replace(c, params=params, by_conditions=by_conditions))


def _with_condition(exp, v: Variant):
    if not (v.plant_params or v.sensors or v.actuator is not None):
        return exp
    from afc_hil.experiment.conditions import Sensor

    pc = exp.plant_conditions
    cond = pc.conditions[v.conditions]
    sensors = tuple(Sensor(s.name, s.output, v.sensors[s.name]) if s.name in v.sensors else s for s in cond.sensors)
    changed = dataclasses.replace(cond, plant_params=MappingProxyType({**cond.plant_params, **v.plant_params}),
                                  sensors=sensors, actuator=cond.actuator if v.actuator is None else v.actuator)
    conditions = MappingProxyType({**pc.conditions, v.conditions: changed})
    return dataclasses.replace(exp, plant_conditions=dataclasses.replace(pc, conditions=conditions))


def with_disturbance_params(exp, name: str, overrides: Iterable[tuple[str, float]]):
    """The experiment with disturbance ``name``'s plant parameters overridden."""
    overrides = dict(overrides)
    if not overrides:
        return exp
    pc = exp.plant_conditions
    dist = pc.disturbances[name]
    changed = dataclasses.replace(dist, params=MappingProxyType({**dist.params, **overrides}))
    disturbances = MappingProxyType({**pc.disturbances, name: changed})
    return dataclasses.replace(exp, plant_conditions=dataclasses.replace(pc, disturbances=disturbances))


def run_job(job: Job) -> JobResult:
    """Run one job in this process; errors are returned, not raised."""
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.review.figures import session_figure
    from afc_hil.review.metrics import compute_metrics
    from afc_hil.experiment.runner import run_experiment
    from afc_hil.review.outputs import MetricUnits

    try:
        exp = load_experiment(job.experiment)
        exp = with_disturbance_params(with_variant(exp, job.variant), job.disturbance, job.disturbance_params)
        exp = with_release(exp, job.variant)
        data = run_experiment(exp, conditions=job.conditions, disturbance=job.disturbance, seed=job.seed)
        metrics = compute_metrics(data)
        if job.figure is not None:
            job.figure.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(job.figure) as temporary:
                session_figure(data, temporary)
        units = MetricUnits.of(data.metadata)
        return JobResult(job, exp.controller_id, exp.plant, exp.paper_figure, metrics,
                         units={name: units.unit(name) for name in metrics})
    except Exception as exc:  # one failing run is reported in the table, never hides the rest
        return JobResult(job, error=f"{type(exc).__name__}: {exc}")


def run_jobs(jobs: list[Job], progress: Callable[[int, int], None] | None = None,
             workers: int | None = None) -> list[JobResult]:
    """Run ``jobs`` over ``workers`` processes (default: the CPU count); results in job order.

    ``progress(done, total)`` is called after each finished job. On KeyboardInterrupt (or any
    other exception here) the workers are terminated before it propagates.
    """
    results: dict[int, JobResult] = {}

    def finished(i: int, result: JobResult) -> None:
        results[i] = result
        if progress is not None:
            progress(len(results), len(jobs))

    run_in_pool(run_job, jobs, finished, workers)
    return [results[i] for i in range(len(jobs))]

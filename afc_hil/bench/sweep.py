"""Batches of runs in parallel worker processes: the reproduction's runs and its sweeps.

A :class:`Job` names one run (experiment file, conditions, disturbance, a variant's controller
parameters, disturbance-strength overrides); :func:`run_jobs` runs jobs over a process pool
(the machine's cores) and returns each one's metrics, or the error that stopped it, so one
failing run never hides the others.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

#: Controller-parameter variants by controller id: the report's extra runs ([H13] printed).
VARIANTS: Mapping[str, Mapping[str, Mapping[str, object]]] = MappingProxyType({
    "cartpole_dfls": MappingProxyType({"printed": MappingProxyType({"reading": "printed"})}),
})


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
    """

    experiment: Path
    conditions: str
    disturbance: str = "nominal"
    variant: str = ""
    disturbance_params: tuple[tuple[str, float], ...] = ()
    figure: Path | None = None


@dataclass(frozen=True)
class JobResult:
    """What a job measured (``metrics``), or why it stopped (``error``)."""

    job: Job
    controller: str = ""
    plant: str = ""
    paper_figure: str = ""
    metrics: Mapping[str, float] = field(default_factory=dict)
    error: str = ""


def with_variant(exp, variant: str):
    """The experiment with the controller parameters of ``VARIANTS[controller][variant]``."""
    if not variant:
        return exp
    overrides = VARIANTS[exp.controller_id][variant]
    params = MappingProxyType({**exp.controller.params, **overrides})
    return dataclasses.replace(exp, controller=dataclasses.replace(exp.controller, params=params))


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
    from .experiment import load_experiment
    from .figures import session_figure
    from .metrics import compute_metrics
    from .runner import run_experiment

    try:
        exp = load_experiment(job.experiment)
        exp = with_disturbance_params(with_variant(exp, job.variant), job.disturbance, job.disturbance_params)
        data = run_experiment(exp, conditions=job.conditions, disturbance=job.disturbance)
        metrics = compute_metrics(data)
        if job.figure is not None:
            job.figure.parent.mkdir(parents=True, exist_ok=True)
            session_figure(data, job.figure)
        return JobResult(job, exp.controller_id, exp.plant, exp.paper_figure, metrics)
    except Exception as exc:  # one failing run is reported in the table, never hides the rest
        return JobResult(job, error=f"{type(exc).__name__}: {exc}")


def run_jobs(jobs: list[Job], progress: Callable[[int, int], None] | None = None,
             workers: int | None = None) -> list[JobResult]:
    """Run ``jobs`` over ``workers`` processes (default: the CPU count); results in job order.

    ``progress(done, total)`` is called after each finished job.
    """
    workers = workers or os.cpu_count() or 1
    results: dict[int, JobResult] = {}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_job, job): i for i, job in enumerate(jobs)}
        for future in as_completed(futures):
            results[futures[future]] = future.result()
            if progress is not None:
                progress(len(results), len(jobs))
    return [results[i] for i in range(len(jobs))]

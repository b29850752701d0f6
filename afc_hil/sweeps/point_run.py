"""One sweep point in the process that runs it (a pool worker, a Dask worker, or this one).

:func:`run_point` loads the experiment, sets the point's overrides, runs it with
:func:`~afc_hil.experiment.runner.run_experiment`, computes its metrics
(:func:`~afc_hil.review.metrics.compute_metrics`, exactly what ``afc-hil run`` writes into
``metrics.json``) and the verdict of each rule, and writes the session when it is to be kept.
Any error is returned in the result, never raised: one failing point never stops a sweep.
Given a :class:`~afc_hil.sweeps.point_cache.PointCache` it takes the loaded experiment and
the plant instance from there (the workers do: :mod:`afc_hil.sweeps.worker`); the numbers are
the same either way. The run path is imported with this module (about 0.6 s of CPU: every
controller and scipy through the experiment loader; matplotlib is not, ``review.outputs``
imports it only to draw), once per fork server: the pool's server preloads this module's
importer :mod:`afc_hil.sweeps.worker` (:func:`afc_hil.sweeps.pool.start_server`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.review.metrics import compute_metrics
from afc_hil.review.outputs import MetricUnits
from afc_hil.sweeps.paths import ParameterPath, apply_all
from afc_hil.sweeps.point_cache import PointCache
from afc_hil.sweeps.points import Point
from afc_hil.sweeps.rules import Rule

#: Which sessions a sweep keeps: none (metrics only), all, or those of points whose rule failed.
SESSIONS = ("none", "all", "failed")


@dataclass(frozen=True)
class PointTask:
    """What a worker needs for one point: the point, the rules, which sessions to keep and where."""

    point: Point
    rules: tuple[Rule, ...] = ()
    sessions: str = "none"
    sessions_dir: str = ""


@dataclass(frozen=True)
class PointResult:
    """A point's outcome: its metrics (as compute_metrics gives them) and rule verdicts, or the
    error that stopped it.

    ``session`` is the kept session's file name (in the sweep's ``sessions/`` folder), or "";
    ``units`` each metric's unit (:class:`~afc_hil.review.outputs.MetricUnits`; not journalled).
    """

    index: int
    key: str
    metrics: Mapping[str, float] = field(default_factory=dict)
    verdicts: Mapping[str, bool | None] = field(default_factory=dict)
    error: str = ""
    session: str = ""
    units: Mapping[str, str] = field(default_factory=dict, compare=False)


def point_experiment(path: str, overrides: tuple[tuple[str, object], ...]):
    """The experiment in ``path`` with the (parameter path, value) ``overrides`` set."""
    exp = load_experiment(path)
    return apply_all(exp, ((ParameterPath(p, tuple(p.split("."))), v) for p, v in overrides))


def run_point(task: PointTask, cache: PointCache | None = None) -> PointResult:
    """Run one point here (with ``cache``'s experiment and plant if given); its errors are in the result."""
    point = task.point
    try:
        data = _run(point, cache)
        metrics = compute_metrics(data)
    except Exception as exc:  # recorded in the table; the sweep goes on
        return PointResult(point.index, point.key, verdicts={r.name: None for r in task.rules},
                           error=f"{type(exc).__name__}: {exc}")
    env = {**dict(point.columns), "seed": point.seed, **metrics}
    verdicts = {r.name: r.verdict(env) for r in task.rules}
    session = ""
    if task.sessions == "all" or (task.sessions == "failed" and not all(verdicts.values())):
        session = _keep_session(data, Path(task.sessions_dir) / point.session_name)
    units = MetricUnits.of(data.metadata)
    return PointResult(point.index, point.key, metrics, verdicts, session=session,
                       units={name: units.unit(name) for name in metrics})


def _run(point: Point, cache: PointCache | None):
    """The point's run (its SessionData), on ``cache``'s experiment and plant if given."""
    if cache is None:
        return run_experiment(point_experiment(point.experiment, point.overrides), conditions=point.conditions,
                              disturbance=point.disturbance, duration=point.duration_s, seed=point.seed)
    exp = cache.experiment(point.experiment, point.overrides)
    with cache.plant(exp) as plant:
        return run_experiment(exp, conditions=point.conditions, disturbance=point.disturbance,
                              duration=point.duration_s, seed=point.seed, plant=plant)


def _keep_session(data, path: Path) -> str:
    from afc_hil.sessions.mcap_log import write_session

    path.parent.mkdir(parents=True, exist_ok=True)
    write_session(data, path)  # written under a temporary name and renamed by its writer
    return path.name


__all__ = ["PointResult", "PointTask", "SESSIONS", "point_experiment", "run_point"]

"""Batches of runs in parallel worker processes: the reproduction's runs and its sweeps.

A :class:`Job` names one run (experiment file, conditions, disturbance, a variant's controller
parameters, disturbance-strength overrides, the seed); :func:`replicate_seeds` gives a cell's
seeds (the file's and two derived from it); :func:`run_jobs` runs jobs over a process pool
(the machine's cores) and returns each one's metrics, or the error that stopped it, so one
failing run never hides the others.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from afc_hil.loop.seeds import check_seed, derived_seed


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
    """

    label: str
    controller_params: Mapping[str, object] = field(default_factory=lambda: MappingProxyType({}))
    plant_params: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    sensors: Mapping[str, tuple] = field(default_factory=lambda: MappingProxyType({}))
    actuator: tuple | None = None
    conditions: str = "implementation"


def _v(label: str, **changes) -> Variant:
    frozen_changes = {k: (MappingProxyType(v) if isinstance(v, dict) else v) for k, v in changes.items()}
    return Variant(label, **frozen_changes)


#: The static torque of a container whose centre of mass sits off the rod axis (A.12's first
#: conjecture), emulated without changing the plant: a tip load m_t at tangential offset q0 turns
#: the balancing equilibrium by δ ≈ m_t q0 / (ml)_total, which a controller sees exactly as an
#: encoder whose upright reference is turned by δ. δ = 0.03 rad ≈ 0.1 kg at q0 = 1.35 cm
#: ((ml)_total = m_p l_p + m_t L = 0.045 kg m) [proposed, conjecture].
STATIC_TILT_RAD = 0.03
_TILTED_ENCODER = MappingProxyType({"pend_angle": (MappingProxyType(
    {"kind": "encoder", "counts_per_rev": 4096, "start_reading": math.pi + STATIC_TILT_RAD}),)})
#: One sample of computation delay before the ±5 V amplifier (A.11's sensitivity run).
_DELAYED_AMPLIFIER = (MappingProxyType({"kind": "delay", "samples": 1}),
                      MappingProxyType({"kind": "saturation", "lo": -5.0, "hi": 5.0}))


#: A.12's least-squares fit of model (3) to a closed-loop PRBS run of the rig: the kind of prior
#: the 1997 authors had ("a relatively poor approximation"); a2 is 21 % low (A.12) [proposed].
IDENTIFIED_PRIOR = MappingProxyType({"a1": 0.96, "a2": 49.1, "a3": 4.48, "a4": 38.1, "b1": 6.61, "b2": 54.5})


def _identified_prior() -> Variant:
    return Variant("the prior identified by least squares (A.12: a1 0.96, a2 49.1, a3 4.48, a4 38.1, b1 6.61, "
                   "b2 54.5) instead of the rig's linearization", controller_params=MappingProxyType({"prior": IDENTIFIED_PRIOR}))


def _pendulum_alternatives() -> dict[str, Variant]:
    return {
        "static_tilt": Variant(f"[conjecture, A.12] static torque of the container's centre of mass off the rod axis: "
                               f"the upright reference turned by {STATIC_TILT_RAD} rad", sensors=_TILTED_ENCODER),
        "delay_1": Variant("[A.11 sensitivity] one sample (10 ms) of computation delay before the amplifier",
                           actuator=_DELAYED_AMPLIFIER),
    }


#: Variants by controller id, then by name: the report's extra runs ([H13] printed) and the
#: targeted experiments of its findings (docs/reproduction.md).
VARIANTS: Mapping[str, Mapping[str, Variant]] = MappingProxyType({
    "cartpole_dfls": MappingProxyType({
        "printed": _v("[H13] as printed (reading = \"printed\")", controller_params={"reading": "printed"}),
        "h_100": _v("the paper's h = 100 (the proof needs h <= 2 alpha rho^2 = 0.18; D.5 #16)",
                    controller_params={"fix16_h": 100.0}),
        "no_adaptation": _v("adaptation off (eta1 = eta2 = 0): what the observer alone gives (D.7)",
                            controller_params={"eta1": 0.0, "eta2": 0.0}),
    }),
    "rip_lqr": MappingProxyType({
        **_pendulum_alternatives(),
        "fast_q": _v("[conjecture, A.12] a hand-tuned LQR faster than this LQ design: Q = diag(100, 10, 0.5, 0.1)",
                     controller_params={"q_diag": (100.0, 10.0, 0.5, 0.1)}),
        "faster_q": _v("[conjecture, A.12] a still faster LQR: Q = diag(1000, 30, 0.5, 0.1)",
                       controller_params={"q_diag": (1000.0, 30.0, 0.5, 0.1)}),
    }),
    "rip_iafc_known": MappingProxyType({**_pendulum_alternatives(), "identified_prior": _identified_prior()}),
    "rip_dafc_lqr": MappingProxyType(_pendulum_alternatives()),
    "rip_iafc": MappingProxyType({
        "identified_prior": _identified_prior(),
        "simulation_gains": _v("the simulation column's gains in implementation too (W = 0.1, M_e = 0.5, "
                               "eta_alpha = 5, eta_beta = 0.5; models.md A.8)",
                               controller_params={"w_alpha": 0.1, "w_beta": 0.1, "m_e": 0.5, "eta_alpha": 5.0,
                                                  "eta_beta": 0.5}),
    }),
    "rip_fl": MappingProxyType({
        "poles_3": _v("models.md A.6's first proposal: poles (-3, -3)", controller_params={"poles": (-3.0, -3.0)}),
        "poles_2": _v("slower still: poles (-2, -2)", controller_params={"poles": (-2.0, -2.0)}),
        "catch_0.6": _v("a later catch: theta_sw = 0.6 rad (A.3's 0.3 is [proposed])",
                        controller_params={"supervisor": {"theta_sw_rad": 0.6}}),
        "catch_1.0": _v("a much later catch: theta_sw = 1.0 rad", controller_params={"supervisor": {"theta_sw_rad": 1.0}}),
    }),
    "ballbeam_dafc": MappingProxyType({
        "eta_c_3e-3": _v("faster adaptation, eta_c = 3e-3 (C.7)", controller_params={"eta_c": 3e-3}),
        "eta_c_1e-2": _v("much faster adaptation, eta_c = 1e-2", controller_params={"eta_c": 1e-2}),
        "no_offset": _v("no levelling offset (level_offset = 0): spikes, sampling and quantization only",
                        plant_params={"level_offset": 0.0}),
    }),
    "ballbeam_fuzzy": MappingProxyType({
        "no_offset": _v("no levelling offset (level_offset = 0): spikes, sampling and quantization only",
                        plant_params={"level_offset": 0.0}),
    }),
})
#: Variants the report runs for the claims table (the others serve the findings only).
REPORT_VARIANTS: Mapping[str, tuple[str, ...]] = MappingProxyType({"cartpole_dfls": ("printed",)})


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
    """

    experiment: Path
    conditions: str
    disturbance: str = "nominal"
    variant: str = ""
    disturbance_params: tuple[tuple[str, float], ...] = ()
    figure: Path | None = None
    seed: int | None = None
    replicate: int = 0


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


def replicate_seeds(seed: int, n: int) -> tuple[int, ...]:
    """``n`` seeds for one cell: the experiment's ``seed``, then ``n − 1`` derived from it.

    Seed i ≥ 1 is the first 32-bit word of ``SeedSequence(seed, spawn_key=(crc32("replicate"),
    i))``, shifted right by one (a non-negative Int32): deterministic, different for every i
    and every experiment seed, and unrelated to the plant's and the instruments' own streams.
    """
    check_seed(seed)
    if n < 1:
        raise ValueError(f"the number of seeds must be >= 1, got {n!r}")
    return (seed, *(derived_seed(seed, b"replicate", i) for i in range(1, n)))


def with_variant(exp, variant: str):
    """The experiment changed as ``VARIANTS[controller][variant]`` says ("" : unchanged)."""
    if not variant:
        return exp
    v = VARIANTS[exp.controller_id][variant]
    exp = _with_controller_params(exp, v.controller_params)
    return _with_condition(exp, v)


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
        data = run_experiment(exp, conditions=job.conditions, disturbance=job.disturbance, seed=job.seed)
        metrics = compute_metrics(data)
        if job.figure is not None:
            job.figure.parent.mkdir(parents=True, exist_ok=True)
            session_figure(data, job.figure)
        units = MetricUnits.of(data.metadata)
        return JobResult(job, exp.controller_id, exp.plant, exp.paper_figure, metrics,
                         units={name: units.unit(name) for name in metrics})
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

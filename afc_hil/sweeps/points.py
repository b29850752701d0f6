"""The points of a sweep: every experiment × every combination of axis values × every seed.

A :class:`Point` is plain data (it crosses to worker processes and Dask workers): the
experiment file and the sha-256 of its text, the (path, value) overrides, the seed. Its
:attr:`Point.key` identifies the run it makes (not its place in the table), so ``--resume``
recognises a finished point even when the sweep file was extended.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from afc_hil.loop.seeds import check_seed, derived_seed
from afc_hil.sweeps.axes import combinations
from afc_hil.sweeps.spec import Sweep


@dataclass(frozen=True)
class Point:
    """One run of a sweep.

    Attributes
    ----------
    index : int
        Its row in the table.
    experiment : str
        The experiment file (absolute).
    experiment_sha256 : str
        Of the file's text when the sweep was planned.
    controller : str
    conditions, disturbance : str
    duration_s : float or None
    overrides : tuple of (str, value)
        (parameter path, value), one per axis.
    columns : tuple of (str, value)
        (axis name, value), the same values under the table's column names.
    seed : int
    replicate : int
        Which of the point's seeds (0: the first).
    """

    index: int
    experiment: str
    experiment_sha256: str
    controller: str
    conditions: str
    disturbance: str
    duration_s: float | None
    overrides: tuple[tuple[str, object], ...]
    columns: tuple[tuple[str, object], ...]
    seed: int
    replicate: int

    @property
    def key(self) -> str:
        """sha-256 of what determines the run (file, its text, conditions, overrides, seed)."""
        what = [self.experiment, self.experiment_sha256, self.conditions, self.disturbance,
                self.duration_s, [list(o) for o in self.overrides], self.seed]
        return hashlib.sha256(json.dumps(what).encode()).hexdigest()[:24]

    @property
    def session_name(self) -> str:
        """The file name of its session when it is kept (``--sessions``)."""
        return f"{self.index:06d}-{self.controller.replace(':', '_').replace('/', '_')}-seed{self.seed}.mcap"


def replicate_seeds(seed: int, n: int) -> tuple[int, ...]:
    """``n`` seeds for one point: ``seed``, then ``n − 1`` derived from it.

    Seed i ≥ 1 is the first 32-bit word of ``SeedSequence(seed, spawn_key=(crc32("replicate"),
    i))``, shifted right by one (a non-negative Int32): deterministic, different for every i
    and every experiment seed, and unrelated to the plant's and the instruments' own streams.
    """
    check_seed(seed)
    if n < 1:
        raise ValueError(f"the number of seeds must be >= 1, got {n!r}")
    return (seed, *(derived_seed(seed, b"replicate", i) for i in range(1, n)))


def plan_points(sweep: Sweep) -> list[Point]:
    """Every point, experiment-major, then axis combination (last axis fastest), then seed."""
    from afc_hil.experiment.loading import load_experiment

    combos = combinations(sweep.axes, sweep.sample_points, sweep.sample_seed)
    points: list[Point] = []
    for exp_path in sweep.experiments:
        exp = load_experiment(exp_path)
        sha = hashlib.sha256(exp.text.encode()).hexdigest()
        for combo in combos:
            overrides = tuple((a.path.text, v) for a, v in zip(sweep.axes, combo))
            base_seed = dict(overrides).get("seed", exp.seed)
            seeds = sweep.seeds if isinstance(sweep.seeds, tuple) else replicate_seeds(base_seed, sweep.seeds)
            for replicate, seed in enumerate(seeds):
                points.append(Point(len(points), str(Path(exp_path).resolve()), sha, exp.controller_id,
                                    sweep.conditions, sweep.disturbance, sweep.duration_s, overrides,
                                    tuple((a.name, v) for a, v in zip(sweep.axes, combo)), seed, replicate))
    return points


__all__ = ["Point", "plan_points", "replicate_seeds"]

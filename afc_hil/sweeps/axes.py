"""Sweep axes and the values they take: a list, a grid, or a seeded Latin hypercube sample.

A grid of ``num`` points from ``start`` to ``stop`` gives

    x_i = start + (stop − start) · i / (num − 1),  i = 0 … num − 1,

rounded to 12 significant digits (so 0.2 · 3/20 is 0.03, not 0.030000000000000002). The
random axes of a sweep are sampled together, ``points`` samples by a Latin hypercube: for
each axis a random permutation π of 0 … n − 1 and u_k ~ U(0, 1) give

    x_k = low + (high − low) · (π_k + u_k) / n,

one sample in each of the n equal strata of every axis [McKay, Beckman & Conover 1979],
from ``numpy.random.default_rng(seed)``, axis after axis in file order.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from afc_hil.sweeps.paths import ParameterPath


@dataclass(frozen=True)
class Axis:
    """One swept parameter.

    Attributes
    ----------
    path : ParameterPath
    name : str
        The table's column.
    unit : str
    values : tuple
        A list or grid axis' values (empty for a random axis).
    low, high : float or None
        A random axis' range.
    integer : bool
        Values rounded to whole numbers (encoder counts, ADC bits).
    """

    path: ParameterPath
    name: str
    unit: str = ""
    values: tuple = ()
    low: float | None = None
    high: float | None = None
    integer: bool = False

    @property
    def random(self) -> bool:
        return self.low is not None


def grid_values(start: float, stop: float, num: int, integer: bool = False) -> tuple:
    """``num`` evenly spaced values from ``start`` to ``stop`` (both included)."""
    if num == 1:
        values = [float(start)]
    else:
        values = [float(f"{start + (stop - start) * i / (num - 1):.12g}") for i in range(num)]
    return tuple(int(round(v)) for v in values) if integer else tuple(values)


def latin_hypercube(axes: tuple[Axis, ...], points: int, seed: int) -> list[tuple]:
    """``points`` joint samples of the random ``axes`` (one tuple of values per sample)."""
    rng = np.random.default_rng(seed)
    columns = []
    for axis in axes:
        strata = (rng.permutation(points) + rng.random(points)) / points
        values = [float(axis.low + (axis.high - axis.low) * s) for s in strata]
        columns.append([int(round(v)) for v in values] if axis.integer else values)
    return list(zip(*columns))


def combinations(axes: tuple[Axis, ...], points: int, seed: int) -> list[tuple]:
    """Every combination of axis values, in axis order: the list and grid axes crossed (the
    last axis fastest), with the Latin hypercube samples of the random axes as one more factor."""
    fixed = [a for a in axes if not a.random]
    random = tuple(a for a in axes if a.random)
    samples = latin_hypercube(random, points, seed) if random else [()]
    out = []
    for combo in itertools.product(*(a.values for a in fixed), samples):
        fixed_values, sample = iter(combo[:-1]), iter(combo[-1])
        out.append(tuple(next(sample) if a.random else next(fixed_values) for a in axes))
    return out


__all__ = ["Axis", "combinations", "grid_values", "latin_hypercube"]

"""Membership functions and partitions of an input universe into fuzzy sets.

Every function here works on a Python float (a pure-Python fast path, for controllers that
evaluate a few sets per tick) and on a numpy array (vectorized, for grids and plots); both
give the same numbers, bit for bit.

The shapes are the ones the two papers use: triangles and shoulders (the "triangular
membership functions" of [P97], models.md A.8, B.4, C.5) and Gaussians
μ = exp(−((x − c)/σ)²) ([H13], models.md D.4).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = [
    "FuzzyPartition",
    "GaussianPartition",
    "MembershipError",
    "TriangularPartition",
    "gaussian",
    "trapezoidal",
    "triangular",
]


class MembershipError(ValueError):
    """A membership-function parameter or an input value is invalid (the message says which)."""


def _check_input(x, where: str):
    """Return ``x`` as a float or a float array; NaN is an error naming ``where``."""
    if isinstance(x, (float, int)) and not isinstance(x, bool):
        if x != x:
            raise MembershipError(f"{where}: input is NaN")
        return float(x)
    arr = np.asarray(x, dtype=float)
    if np.isnan(arr).any():
        raise MembershipError(f"{where}: input contains NaN")
    return arr


def triangular(x, left: float, centre: float, right: float):
    """Triangular membership μ(x) with feet ``left``, ``right`` and peak 1 at ``centre``.

    μ(x) = max(0, min((x − l)/(c − l), (r − x)/(r − c))); a vertical edge (l = c or c = r)
    means μ = 1 at and beyond the centre on that side, up to the foot.

    Parameters
    ----------
    x : float or array_like
        Input value(s).
    left, centre, right : float
        Feet and peak, ``left <= centre <= right``, ``left < right``.

    Returns
    -------
    float or numpy.ndarray
        μ(x) in [0, 1], same shape as ``x``.
    """
    if not (left <= centre <= right and left < right):
        raise MembershipError(
            f"triangular: need left <= centre <= right and left < right, got ({left}, {centre}, {right})"
        )
    x = _check_input(x, "triangular")
    if isinstance(x, float):
        if x <= left or x >= right:
            return 1.0 if x == centre else 0.0
        if x < centre:
            return (x - left) / (centre - left)
        if x > centre:
            return (right - x) / (right - centre)
        return 1.0
    mu = np.zeros_like(x)
    if centre > left:
        rising = (x > left) & (x < centre)
        mu[rising] = (x[rising] - left) / (centre - left)
    if right > centre:
        falling = (x > centre) & (x < right)
        mu[falling] = (right - x[falling]) / (right - centre)
    mu[x == centre] = 1.0
    return mu


def trapezoidal(x, a: float, b: float, c: float, d: float):
    """Trapezoidal membership: 0 below a, rising to 1 on [a, b], 1 on [b, c], falling on [c, d].

    μ(x) = max(0, min((x − a)/(b − a), 1, (d − x)/(d − c))), vertical edges allowed
    (a = b or c = d). ``a = b = -inf`` or ``c = d = +inf`` gives a shoulder.

    Parameters
    ----------
    x : float or array_like
        Input value(s).
    a, b, c, d : float
        Corners, ``a <= b <= c <= d``.
    """
    if not (a <= b <= c <= d):
        raise MembershipError(f"trapezoidal: need a <= b <= c <= d, got ({a}, {b}, {c}, {d})")
    x = _check_input(x, "trapezoidal")
    if isinstance(x, float):
        if b <= x <= c:
            return 1.0
        if a < x < b:
            return (x - a) / (b - a)
        if c < x < d:
            return (d - x) / (d - c)
        return 0.0
    mu = np.where((x >= b) & (x <= c), 1.0, 0.0)
    rising = (x > a) & (x < b)
    mu[rising] = (x[rising] - a) / (b - a)
    falling = (x > c) & (x < d)
    mu[falling] = (d - x[falling]) / (d - c)
    return mu


def gaussian(x, centre: float, width: float):
    """Gaussian membership μ(x) = exp(−((x − c)/σ)²), Hamdy's form (models.md D.4).

    Parameters
    ----------
    x : float or array_like
        Input value(s).
    centre : float
        c, where μ = 1.
    width : float
        σ > 0 (μ = e⁻¹ at x = c ± σ).
    """
    if not width > 0:
        raise MembershipError(f"gaussian: width must be > 0, got {width}")
    x = _check_input(x, "gaussian")
    if isinstance(x, float):
        return math.exp(-(((x - centre) / width) ** 2))
    return np.exp(-(((x - centre) / width) ** 2))


@runtime_checkable
class FuzzyPartition(Protocol):
    """What a Takagi–Sugeno or Mamdani system needs of the fuzzy sets on one input."""

    @property
    def size(self) -> int:
        """Number of sets R."""

    def grades(self, x: float) -> tuple[float, ...]:
        """The R grades μ_1(x) … μ_R(x) of a scalar input."""

    def grades_array(self, x: np.ndarray) -> np.ndarray:
        """The grades of an array of inputs, shape ``x.shape + (R,)``."""


def _check_centres(centres: Sequence[float], where: str, minimum: int) -> tuple[float, ...]:
    values = tuple(float(c) for c in centres)
    if len(values) < minimum:
        raise MembershipError(f"{where}: need at least {minimum} centres, got {len(values)}")
    if not all(map(math.isfinite, values)):
        raise MembershipError(f"{where}: centres must be finite, got {values}")
    if any(b <= a for a, b in zip(values, values[1:])):
        raise MembershipError(f"{where}: centres must be strictly increasing, got {values}")
    return values


class TriangularPartition:
    """Triangles whose feet are the neighbouring centres (a "uniform-style" partition).

    Set i has feet c_{i−1}, c_{i+1} and peak c_i, so on [c_1, c_R] exactly two neighbouring
    sets are non-zero and Σμ = 1 (models.md A.8, B.4, C.5). With ``shoulders`` the outer
    two sets stay at 1 beyond their centres, so Σμ = 1 everywhere; without, the outer
    triangles are symmetric (outer foot at c_1 − (c_2 − c_1), resp. c_R + (c_R − c_{R−1}))
    and the grades vanish beyond them.

    Parameters
    ----------
    centres : sequence of float
        Strictly increasing centres, at least 2.
    shoulders : bool
        Saturate the outer sets (default True).
    """

    def __init__(self, centres: Sequence[float], shoulders: bool = True) -> None:
        self.centres = _check_centres(centres, "TriangularPartition", 2)
        self.shoulders = bool(shoulders)
        c = self.centres
        self._left_foot = c[0] - (c[1] - c[0])
        self._right_foot = c[-1] + (c[-1] - c[-2])
        self._zeros = (0.0,) * len(c)

    @property
    def size(self) -> int:
        return len(self.centres)

    def __repr__(self) -> str:
        return f"TriangularPartition({list(self.centres)}, shoulders={self.shoulders})"

    def feet(self, i: int) -> tuple[float, float, float]:
        """(left foot, centre, right foot) of set ``i``; ±inf for a shoulder's open side."""
        c = self.centres
        last = len(c) - 1
        left = c[i - 1] if i > 0 else (-math.inf if self.shoulders else self._left_foot)
        right = c[i + 1] if i < last else (math.inf if self.shoulders else self._right_foot)
        return left, c[i], right

    def grades(self, x: float) -> tuple[float, ...]:
        """Scalar grades: at most two neighbouring sets are non-zero.

        For c_{i−1} ≤ x ≤ c_i: μ_i = (x − c_{i−1})/(c_i − c_{i−1}), μ_{i−1} = (c_i − x)/(c_i − c_{i−1}).
        """
        if x != x:
            raise MembershipError("TriangularPartition.grades: input is NaN")
        c = self.centres
        i = bisect.bisect_right(c, x)
        g = list(self._zeros)
        if i == 0:  # left of the first centre
            if self.shoulders:
                g[0] = 1.0
            elif x > self._left_foot:
                g[0] = (x - self._left_foot) / (c[0] - self._left_foot)
        elif i == len(c):  # at or right of the last centre
            if self.shoulders or x == c[-1]:
                g[-1] = 1.0
            elif x < self._right_foot:
                g[-1] = (self._right_foot - x) / (self._right_foot - c[-1])
        else:
            lo, hi = c[i - 1], c[i]
            g[i - 1] = (hi - x) / (hi - lo)
            g[i] = (x - lo) / (hi - lo)
        return tuple(g)

    def grades_array(self, x: np.ndarray) -> np.ndarray:
        """Vectorized grades, shape ``x.shape + (R,)``; the same arithmetic as :meth:`grades`."""
        x = _check_input(x, "TriangularPartition.grades_array")
        x = np.asarray(x, dtype=float)
        out = np.empty(x.shape + (self.size,))
        for i in range(self.size):
            out[..., i] = self._set_array(x, i)
        return out

    def _set_array(self, x: np.ndarray, i: int) -> np.ndarray:
        left, centre, right = self.feet(i)
        mu = np.zeros_like(x)
        if math.isinf(left):
            mu[x <= centre] = 1.0
        else:
            rising = (x > left) & (x <= centre)
            mu[rising] = (x[rising] - left) / (centre - left)
        if math.isinf(right):
            mu[x >= centre] = 1.0
        else:
            falling = (x > centre) & (x < right)
            mu[falling] = (right - x[falling]) / (right - centre)
        return mu


class GaussianPartition:
    """Gaussian sets μ_i(x) = exp(−((x − c_i)/σ_i)²) (models.md D.4, [H13] Step 4).

    Parameters
    ----------
    centres : sequence of float
        Strictly increasing centres c_i, at least 1.
    width : float or sequence of float
        σ > 0, one for all sets or one per set.
    """

    def __init__(self, centres: Sequence[float], width) -> None:
        self.centres = _check_centres(centres, "GaussianPartition", 1)
        widths = (width,) * len(self.centres) if np.isscalar(width) else tuple(width)
        widths = tuple(float(w) for w in widths)
        if len(widths) != len(self.centres):
            raise MembershipError(
                f"GaussianPartition: {len(widths)} widths for {len(self.centres)} centres"
            )
        if not all(w > 0 and math.isfinite(w) for w in widths):
            raise MembershipError(f"GaussianPartition: widths must be finite and > 0, got {widths}")
        self.widths = widths
        self._pairs = tuple(zip(self.centres, widths))
        self._centres_array = np.asarray(self.centres)
        self._widths_array = np.asarray(widths)

    @property
    def size(self) -> int:
        return len(self.centres)

    def __repr__(self) -> str:
        return f"GaussianPartition({list(self.centres)}, {list(self.widths)})"

    def grades(self, x: float) -> tuple[float, ...]:
        """Scalar grades exp(−((x − c_i)/σ_i)²)."""
        if x != x:
            raise MembershipError("GaussianPartition.grades: input is NaN")
        exp = math.exp
        return tuple(exp(-(((x - c) / w) ** 2)) for c, w in self._pairs)

    def log_grades(self, x) -> np.ndarray:
        """log μ_i(x) = −((x − c_i)/σ_i)², shape ``x.shape + (R,)`` (``(R,)`` for a float).

        For products of Gaussian grades that would underflow: their log is a sum.
        """
        if isinstance(x, float):
            if x != x:
                raise MembershipError("GaussianPartition.log_grades: input is NaN")
            return -(((x - self._centres_array) / self._widths_array) ** 2)
        return self._log_grades_array(np.asarray(_check_input(x, "GaussianPartition.log_grades"), dtype=float))

    def _log_grades_array(self, x: np.ndarray) -> np.ndarray:
        return -(((x[..., None] - self._centres_array) / self._widths_array) ** 2)

    def grades_array(self, x: np.ndarray) -> np.ndarray:
        """Vectorized grades exp(:meth:`log_grades`), shape ``x.shape + (R,)``."""
        x = np.asarray(_check_input(x, "GaussianPartition.grades_array"), dtype=float)
        return np.exp(self._log_grades_array(x))

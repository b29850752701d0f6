"""Scalar building blocks of the adaptive fuzzy laws (models.md A.8-A.9), written in plain
Python because at 5 rules x 4 regressors numpy's per-call overhead would dominate a tick.

Matrices are lists of rows (R x m). The Takagi-Sugeno system of [P97] (models.md A.8)::

    F(x) = z^T A^T xi = sum_i xi_i sum_j A[i][j] z_j,    xi_i = mu_i / sum_k mu_k
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from afc_hil.fuzzy import TriangularPartition, normalized_basis
from ..base import ConfigError

Matrix = list[list[float]]

#: Centres of the five sets on x1 (rad) of rules (15), shoulders outside [proposed, A.8].
X1_CENTRES_RAD = (-0.3, -0.15, 0.0, 0.15, 0.3)


class PendulumBasis:
    """xi(x1): the normalized grades of the five rules (15) of [P97] on the pendulum angle."""

    def __init__(self, centres_rad: Sequence[float] = X1_CENTRES_RAD) -> None:
        self.partition = TriangularPartition(centres_rad, shoulders=True)

    @property
    def size(self) -> int:
        return self.partition.size

    def xi(self, x1: float) -> tuple[float, ...]:
        """xi = [mu_1, ..., mu_R]^T / sum mu, eq. (13) of [P97] (models.md A.8)."""
        return normalized_basis(self.partition.grades(x1))


def ts_value(A: Matrix, xi: Sequence[float], z: Sequence[float]) -> float:
    """z^T A^T xi for four-entry regressors (models.md A.8, eqs. (13)-(14), (21) of [P97]);
    rules with xi_i = 0 (all but two of the triangles) are skipped."""
    z0, z1, z2, z3 = z
    total = 0.0
    for xi_i, row in zip(xi, A):
        if xi_i != 0.0:
            total += xi_i * (row[0] * z0 + row[1] * z1 + row[2] * z2 + row[3] * z3)
    return total


def ts_values(A: Matrix, B: Matrix, xi: Sequence[float], z: Sequence[float]) -> tuple[float, float]:
    """(:func:`ts_value` of A, :func:`ts_value` of B) in one pass over the rules (the IAFC's
    alpha and beta systems share xi and z): each total is added in the same order as there."""
    z0, z1, z2, z3 = z
    total_a = total_b = 0.0
    for xi_i, a, b in zip(xi, A, B):
        if xi_i != 0.0:
            total_a += xi_i * (a[0] * z0 + a[1] * z1 + a[2] * z2 + a[3] * z3)
            total_b += xi_i * (b[0] * z0 + b[1] * z1 + b[2] * z2 + b[3] * z3)
    return total_a, total_b


def projected_step(A: Matrix, xi: Sequence[float], z: Sequence[float], scale: float,
                   lower: Sequence[float], upper: Sequence[float]) -> None:
    """One forward-Euler step A <- A + scale xi z^T, then each changed entry projected onto
    [lower_j, upper_j], in place (rows with xi_i = 0 do not change and stay in the box).

    With ``scale`` and ``z`` finite the result is finite: an overflow to +-inf is clamped.
    """
    for xi_i, row in zip(xi, A):
        if xi_i != 0.0:
            s = scale * xi_i
            for j in range(len(row)):
                value = row[j] + s * z[j]
                lo, hi = lower[j], upper[j]
                row[j] = lo if value < lo else hi if value > hi else value


def projected_step4(A: Matrix, xi: Sequence[float], z: Sequence[float], scale: float,
                    lower: Sequence[float], upper: Sequence[float]) -> None:
    """:func:`projected_step` written out for rows of four entries (the regressors z of [P97]):
    the same operations on the same values, without the inner loop."""
    z0, z1, z2, z3 = z
    lo0, lo1, lo2, lo3 = lower
    hi0, hi1, hi2, hi3 = upper
    for xi_i, row in zip(xi, A):
        if xi_i != 0.0:
            s = scale * xi_i
            v0, v1, v2, v3 = row[0] + s * z0, row[1] + s * z1, row[2] + s * z2, row[3] + s * z3
            row[0] = lo0 if v0 < lo0 else hi0 if v0 > hi0 else v0
            row[1] = lo1 if v1 < lo1 else hi1 if v1 > hi1 else v1
            row[2] = lo2 if v2 < lo2 else hi2 if v2 > hi2 else v2
            row[3] = lo3 if v3 < lo3 else hi3 if v3 > hi3 else v3


def frobenius(A: Matrix) -> float:
    """||A||_F = sqrt(tr(A^T A)) of a matrix with rows of four entries (the regressors z of
    [P97] have four), the squares added row by row, left to right."""
    total = 0.0
    for a0, a1, a2, a3 in A:
        total += a0 * a0
        total += a1 * a1
        total += a2 * a2
        total += a3 * a3
    return math.sqrt(total)


def distance_squared(A: Matrix, B: Sequence[Sequence[float]]) -> float:
    """tr((A - B)^T (A - B)) of matrices with rows of four entries, the parameter-error term
    of the Lyapunov functions (models.md A.8, A.9), the squares added row by row, left to right.

    Squares are ``(a - b) ** 2`` (libm's ``pow``), not ``d * d``: the two differ in the last
    bit for about 0.1 % of doubles, and the logged V keeps the values it has always had.
    """
    total = 0.0
    for (a0, a1, a2, a3), (b0, b1, b2, b3) in zip(A, B):
        total += (a0 - b0) ** 2
        total += (a1 - b1) ** 2
        total += (a2 - b2) ** 2
        total += (a3 - b3) ** 2
    return total


def frobenius_and_distance(A: Matrix, row: Sequence[float]) -> tuple[float, float]:
    """(:func:`frobenius` of A, :func:`distance_squared` of A and R copies of ``row``) in one
    pass over A: each total is added in the same order as those two functions add it, so both
    numbers are theirs bit for bit (the diagnostics' ||A||_F and V's parameter-error term,
    whose ideal rows are one row repeated, models.md A.8)."""
    b0, b1, b2, b3 = row
    norm = distance = 0.0
    for a0, a1, a2, a3 in A:
        norm += a0 * a0
        norm += a1 * a1
        norm += a2 * a2
        norm += a3 * a3
        distance += (a0 - b0) ** 2
        distance += (a1 - b1) ** 2
        distance += (a2 - b2) ** 2
        distance += (a3 - b3) ** 2
    return math.sqrt(norm), distance


def repeated_rows(row: Sequence[float], rules: int) -> Matrix:
    """1_R (x) row: R identical rows (initializations (16), (23) of [P97])."""
    return [list(map(float, row)) for _ in range(rules)]


def require(prefix: str, name: str, value: float, positive: bool) -> None:
    """Raise ValueError "<prefix> <name> must be a finite number > 0" (>= 0 unless
    ``positive``) for a value that is not, or is a bool."""
    ok = not isinstance(value, bool) and math.isfinite(value) and (value > 0 if positive else value >= 0)
    if not ok:
        raise ConfigError(f"{prefix} {name} must be a finite number {'>' if positive else '>='} 0, got {value!r}")


def require_four(prefix: str, name: str, values: tuple[float, ...]) -> None:
    """Raise ValueError "<prefix> <name> must be 4 finite numbers >= 0" unless ``values`` are
    four finite numbers >= 0 (not bools)."""
    ok = len(values) == 4 and all(not isinstance(h, bool) and math.isfinite(h) and h >= 0 for h in values)
    if not ok:
        raise ConfigError(f"{prefix} {name} must be 4 finite numbers >= 0, got {values!r}")

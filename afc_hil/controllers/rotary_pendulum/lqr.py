"""rip_lqr: the linear quadratic regulator of [P97] Sec. II-C-1 (models.md A.5).

Model (3) linearized at upright (sin x1 ~ x1) with the prior's constants; the gain is
the LQR of the weights Q, R, computed at construction with scipy's
``solve_continuous_are``::

    A^T P + P A - P B R^-1 B^T P + Q = 0,   K = R^-1 B^T P,   u = -K x

(u = K (x_ref - x) with x_ref = 0, [P97]). With Q = diag(10, 1, 0.5, 0.1), R = 1 on the
default prior K = [-16.89, -2.238, -0.707, -0.718] (models.md A.12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.linalg import solve_continuous_are

from ..base import ConfigError, register_controller
from .prior import PendulumPrior
from .supervisor import PendulumController, State, SupervisorParams


def lqr_design(prior: PendulumPrior, q_diag: tuple[float, ...], r: float) -> tuple[np.ndarray, np.ndarray]:
    """The LQR gain K (4,) and the Riccati solution P (4, 4) for the prior's linear model.

    The Riccati equation is solved once per (prior, Q, R) in a process (:func:`_riccati`): a
    controller designs its gain at construction and again at every reset, and a sweep's
    worker builds one controller per point, mostly with the same design (about 1 ms a solve).

    Raises
    ------
    ValueError
        If Q is not 4 non-negative numbers or R is not > 0.
    """
    if len(q_diag) != 4 or not all(math.isfinite(q) and q >= 0 for q in q_diag):
        raise ConfigError(f"lqr q_diag must be 4 finite numbers >= 0, got {q_diag!r}")
    if not (math.isfinite(r) and r > 0):
        raise ConfigError(f"lqr r must be a finite number > 0, got {r!r}")
    K, P = _riccati(prior, tuple(map(float.hex, map(float, q_diag))), float(r).hex())
    return np.array(K), np.array(P)


@lru_cache(maxsize=64)
def _riccati(prior: PendulumPrior, q_hex: tuple[str, ...], r_hex: str) -> tuple[tuple, tuple]:
    """K and P of :func:`lqr_design` as tuples, for Q and R given by their exact bits
    (``float.hex``: 0.0 and -0.0, equal as keys, stay apart). A memo of a pure function:
    the same numbers, bit for bit, as solving again."""
    r = float.fromhex(r_hex)
    A, B = prior.linear_model()
    P = solve_continuous_are(A, B, np.diag([float.fromhex(q) for q in q_hex]), np.array([[r]]))
    K = (B.T @ P / r).ravel()
    return tuple(K.tolist()), tuple(map(tuple, P.tolist()))


@dataclass(frozen=True)
class LqrParams:
    """Parameters of rip_lqr.

    q_diag, r: LQR weights, Q = diag(10, 1, 0.5, 0.1), R = 1 [proposed, A.5: "the greatest
    penalty was assigned to the error in states x1 and x2" [seed]].
    """

    q_diag: tuple[float, ...] = (10.0, 1.0, 0.5, 0.1)  # [proposed, A.5]
    r: float = 1.0  # [proposed, A.5]
    prior: PendulumPrior = field(default_factory=PendulumPrior)
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)


@register_controller("rip_lqr")
class LqrBalance(PendulumController):
    """LQR balancing, u = -K x (models.md A.5), behind the swing-up supervisor.

    Diagnostics: ``V`` = x^T P x (the LQR's Lyapunov function on the linear prior model).
    """

    Params = LqrParams

    def reset_law(self) -> None:
        K, P = lqr_design(self.prior, self.params.q_diag, self.params.r)
        self.gain = K
        self._k = tuple(float(v) for v in K)
        self._p = tuple(tuple(float(v) for v in row) for row in P)
        self._v = 0.0

    def balance(self, x: State) -> float:
        k = self._k
        self._v = _quadratic_form(x, self._p)
        return -(k[0] * x[0] + k[1] * x[1] + k[2] * x[2] + k[3] * x[3])

    def law_diagnostics(self) -> dict[str, float]:
        return {"V": self._v}

    def law_diagnostics_row(self) -> tuple[float, ...]:
        return (self._v,)


def _quadratic_form(x: State, P: tuple[tuple[float, ...], ...]) -> float:
    """x^T P x = sum_i sum_j x_i P_ij x_j, the 16 terms (x_i P_ij) x_j added one at a time from
    0, row by row, left to right (the order of ``sum`` over them), written out: the same sum
    to the bit as a loop over the rows, in 0.43 µs instead of 0.73 (docs/performance.md, round 9)."""
    x0, x1, x2, x3 = x
    (p00, p01, p02, p03), (p10, p11, p12, p13), (p20, p21, p22, p23), (p30, p31, p32, p33) = P
    return (0.0 + x0 * p00 * x0 + x0 * p01 * x1 + x0 * p02 * x2 + x0 * p03 * x3
            + x1 * p10 * x0 + x1 * p11 * x1 + x1 * p12 * x2 + x1 * p13 * x3
            + x2 * p20 * x0 + x2 * p21 * x1 + x2 * p22 * x2 + x2 * p23 * x3
            + x3 * p30 * x0 + x3 * p31 * x1 + x3 * p32 * x2 + x3 * p33 * x3)

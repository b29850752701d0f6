"""The error dynamics' matrices of [H13] and its Riccati-like equation (29).

For the n-th order plant of [H13] eq. (2), with e = x − Y_d (eq. (3)):

* A0 is the Brunovsky shift (ones on the super-diagonal), B = [0 … 0 1]ᵀ, C = [1 0 … 0]ᵀ;
* A_c = A0 − B K_cᵀ is the closed-loop companion matrix of [H13] (21), last row
  [−k_n … −k_1] (models.md D.3: with k1 = 4, k2 = 10 it is [[0, 1], [−10, −4]],
  characteristic polynomial s² + 4s + 10);
* A0 − K0 Cᵀ is the observer matrix (s² + 40s + 200 with k01 = 40, k02 = 200).

Equation (29) in its consistent form (models.md D.3, inconsistency #12 of D.5: +Q)::

    A_cᵀP + P A_c + Q − (2/λ − 1/ρ²) P B Bᵀ P = 0

is the continuous algebraic Riccati equation with R = 1/(2/λ − 1/ρ²); it has a solution
P = Pᵀ > 0 iff 2ρ² ≥ λ (text after (29)). At 2ρ² = λ the quadratic term vanishes and (29)
is the Lyapunov equation A_cᵀP + P A_c + Q = 0.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..base import ConfigError

#: The P printed in [H13] Step 3 [seed]. It does not satisfy (29) in any reading
#: (models.md D.3, inconsistency #13): the residual is O(10³).
PRINTED_P = np.array([[11.75, -5.0], [-5.0, 2.22]])


class RiccatiError(ConfigError):
    """Equation (29) has no positive-definite solution for the given constants."""


def brunovsky(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Brunovsky triple (A0, B, C) of order ``n`` ([H13] (21), models.md D.3).

    Returns
    -------
    A0 : (n, n) array
        Ones on the super-diagonal: ė_i = e_{i+1}.
    B : (n, 1) array
        [0 … 0 1]ᵀ.
    C : (n, 1) array
        [1 0 … 0]ᵀ, so e1 = Cᵀe.
    """
    if n < 1:
        raise ValueError(f"brunovsky: order n must be >= 1, got {n}")
    a0 = np.eye(n, k=1)
    b = np.zeros((n, 1))
    b[-1, 0] = 1.0
    c = np.zeros((n, 1))
    c[0, 0] = 1.0
    return a0, b, c


def closed_loop_matrix(k_c: np.ndarray) -> np.ndarray:
    """A_c = A0 − B K_cᵀ ([H13] (21)); ``k_c`` = [k_n, …, k_1] multiplies [e1, …, e_n].

    For ``k_c`` = (10, 4) (k2 = 10, k1 = 4 of Step 1) A_c = [[0, 1], [−10, −4]].
    """
    k_c = np.asarray(k_c, dtype=float).reshape(-1)
    a0, b, _ = brunovsky(k_c.size)
    return a0 - b @ k_c[None, :]


def observer_matrix(k_o: np.ndarray) -> np.ndarray:
    """A0 − K0 Cᵀ ([H13] (26)); ``k_o`` = [k01, …, k0n] (40, 200 in Step 1)."""
    k_o = np.asarray(k_o, dtype=float).reshape(-1)
    a0, _, c = brunovsky(k_o.size)
    return a0 - k_o[:, None] @ c.T


def quadratic_weight(lam: float, rho: float) -> float:
    """The weight 2/λ − 1/ρ² of P B Bᵀ P in (29) (100 for λ = 0.01, ρ = 0.1)."""
    if not (lam > 0 and rho > 0):
        raise RiccatiError(f"(29) needs λ > 0 and ρ > 0, got λ = {lam}, ρ = {rho}")
    return 2.0 / lam - 1.0 / rho**2


def solve_riccati_29(a_c: np.ndarray, q: np.ndarray, lam: float, rho: float) -> np.ndarray:
    """Solve [H13] (29), consistent form, for P = Pᵀ > 0 (models.md D.3, D.5 #12, #13).

    A_cᵀP + P A_c + Q − (2/λ − 1/ρ²) P B Bᵀ P = 0, solved by
    :func:`scipy.linalg.solve_continuous_are` with R = 1/(2/λ − 1/ρ²), or by
    :func:`scipy.linalg.solve_continuous_lyapunov` when 2ρ² = λ.

    Parameters
    ----------
    a_c : (n, n) array
        The closed-loop companion matrix A_c.
    q : (n, n) array
        Q = Qᵀ > 0 (diag(10, 10) in Step 2).
    lam, rho : float
        λ and the attenuation level ρ (0.01 and 0.1 in Step 2).

    Raises
    ------
    RiccatiError
        If 2ρ² < λ (no solution, text after (29)), Q is not symmetric positive definite,
        or the solver's P is not positive definite.
    """
    a_c = np.asarray(a_c, dtype=float)
    q = np.asarray(q, dtype=float)
    n = a_c.shape[0]
    weight = quadratic_weight(lam, rho)
    if weight < 0:
        raise RiccatiError(
            f"(29) has no solution P > 0 unless 2ρ² ≥ λ; got 2ρ² = {2 * rho**2}, λ = {lam}"
        )
    if not (np.allclose(q, q.T) and np.all(np.linalg.eigvalsh(q) > 0)):
        raise RiccatiError(f"(29) needs Q symmetric positive definite, got {q.tolist()}")
    _, b, _ = brunovsky(n)
    if weight == 0:
        p = scipy.linalg.solve_continuous_lyapunov(a_c.T, -q)
    else:
        p = scipy.linalg.solve_continuous_are(a_c, b, q, np.array([[1.0 / weight]]))
    p = 0.5 * (p + p.T)
    if not np.all(np.linalg.eigvalsh(p) > 0):
        raise RiccatiError(f"(29): the solution is not positive definite: {p.tolist()}")
    return p

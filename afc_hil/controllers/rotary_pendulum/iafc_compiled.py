"""The IAFC's balancing tick compiled with numba: the optional fast path of
:class:`~.iafc.IndirectAdaptiveFuzzy` (``AFC_HIL_COMPILED=1``, :mod:`afc_hil.controllers.compiled`).

The law is the one written out in :mod:`.iafc` and :mod:`.adaptive` (eqs. (13)-(18) of [P97],
models.md A.8); this module is the same operations on the same doubles, in the same order, so
the numbers are the Python path's bit for bit (``tests/controllers/test_compiled_path.py`` runs
every experiment both ways and compares every recorded value):

* xi(x1): the triangular grades with shoulders (:meth:`~afc_hil.fuzzy.TriangularPartition.grades`)
  over their sum. The Python path sums with ``math.fsum``; at most two grades are non-zero and
  they are >= 0, so the exactly rounded sum is the one rounded addition g_i + g_(i+1), which is
  what the plain left-to-right sum here gives;
* the Takagi-Sugeno values, the law (17), the Euler step and projection of (18), ||A||_F and V
  as in :func:`~.adaptive.ts_values`, :func:`~.adaptive.projected_step4` and
  :func:`~.adaptive.frobenius_and_distance` (rules with xi_i = 0 skipped, sums left to right);
* V's squares ``(a - b) ** 2`` are CPython's: ``pow(|a - b|, 2.0)`` of the C library (the
  process's own ``pow`` symbol), with the exponent 2 read from ``k`` at run time: given a
  constant 2, LLVM would replace the call by ``x * x``, which differs in the last bit for a few
  doubles; ``min(beta_hat, -beta0)`` is Python's ``min`` (the first unless the second is smaller);
* sin x1 is computed by the caller (Python's ``math.sin``) and handed in.

The kernel's signature is given, so numba compiles it when this module is imported (about
2-3 s; the controller imports it when it is made, before any tick runs, never inside a tick's
deadline: compiled lazily on the first balancing tick it overran the 1 s tick deadline) and
caches the machine code next to this file (``cache=True``): a later process loads it in
about 0.6 s, after numba's own import (about 0.5 s).

Layout of the arrays (:func:`pack`): ``A[0]``, ``A[1]`` the adapted A_alpha, A_beta (R x 4);
``rows`` the known rows alpha_k, beta_k, the boxes' lower and upper rows of A_alpha and of
A_beta, and V's ideal rows (8 x 4); ``centres`` the R centres on x1; ``k`` the constants
(:data:`CONSTANTS`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

__all__ = ["CONSTANTS", "balance_tick", "pack"]

#: The constants of ``k``, in order (the law's, and the prior's a1, a2, a3 of F_alpha).
CONSTANTS = ("k0", "eta", "w_alpha", "w_beta", "m_e", "beta0", "minus_beta0", "f_alpha_offset", "f_beta",
             "adapt", "minus_ts_eta_alpha", "minus_ts_eta_beta", "eta_alpha", "eta_beta", "two_eta_alpha",
             "two_eta_beta", "a1", "a2", "a3", "two")

#: The C library's pow, as CPython's float ``**`` calls it.
_c_pow = types.ExternalFunction("pow", types.float64(types.float64, types.float64))


def pack(A_alpha, A_beta, rows, centres, constants) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's arrays from the law's lists (float64; the same doubles)."""
    return (np.array([A_alpha, A_beta], dtype=np.float64), np.array(rows, dtype=np.float64),
            np.array(centres, dtype=np.float64), np.array(constants, dtype=np.float64))


@njit(cache=True)
def _frobenius_and_distance(M, star, two):
    """||M||_F and tr((M - 1 star^T)^T (M - 1 star^T)), the squares of the distance as CPython's
    ``d ** 2``: pow(|d|, two) with two = 2.0 a run-time value."""
    norm = 0.0
    distance = 0.0
    for i in range(M.shape[0]):
        a0, a1, a2, a3 = M[i, 0], M[i, 1], M[i, 2], M[i, 3]
        norm += a0 * a0
        norm += a1 * a1
        norm += a2 * a2
        norm += a3 * a3
        distance += _c_pow(abs(a0 - star[0]), two)
        distance += _c_pow(abs(a1 - star[1]), two)
        distance += _c_pow(abs(a2 - star[2]), two)
        distance += _c_pow(abs(a3 - star[3]), two)
    return math.sqrt(norm), distance


@njit(cache=True)
def _projected_step4(M, xi, z0, z1, z2, z3, scale, lo, hi):
    for i in range(M.shape[0]):
        if xi[i] != 0.0:
            s = scale * xi[i]
            v0, v1, v2, v3 = M[i, 0] + s * z0, M[i, 1] + s * z1, M[i, 2] + s * z2, M[i, 3] + s * z3
            M[i, 0] = lo[0] if v0 < lo[0] else hi[0] if v0 > hi[0] else v0
            M[i, 1] = lo[1] if v1 < lo[1] else hi[1] if v1 > hi[1] else v1
            M[i, 2] = lo[2] if v2 < lo[2] else hi[2] if v2 > hi[2] else v2
            M[i, 3] = lo[3] if v3 < lo[3] else hi[3] if v3 > hi[3] else v3


@njit(cache=True)
def _xi(x1, centres):
    """Normalized triangular grades with shoulders (x1 finite)."""
    n = centres.shape[0]
    g = np.zeros(n)
    i = 0
    while i < n and centres[i] <= x1:  # bisect_right
        i += 1
    if i == 0:
        g[0] = 1.0
    elif i == n:
        g[n - 1] = 1.0
    else:
        lo, hi = centres[i - 1], centres[i]
        g[i - 1] = (hi - x1) / (hi - lo)
        g[i] = (x1 - lo) / (hi - lo)
    total = 0.0
    for j in range(n):
        total += g[j]
    for j in range(n):
        g[j] = g[j] / total
    return g


@njit("UniTuple(float64, 9)(float64, float64, float64, float64, float64[:, :, ::1], float64[:, ::1], "
      "float64[::1], float64[::1])", cache=True)
def balance_tick(x1, x2, x4, sin_x1, A, rows, centres, k):
    """One balancing tick of the IAFC (:meth:`~.iafc.IndirectAdaptiveFuzzy.balance`, then its
    law diagnostics): adapts ``A`` in place; returns (u, e_s, beta_hat, u_ce, u_sd, u_bd,
    ||A_alpha||_F, ||A_beta||_F, V)."""
    k0, eta, w_alpha, w_beta, m_e = k[0], k[1], k[2], k[3], k[4]
    beta0, minus_beta0, f_alpha_offset, f_beta = k[5], k[6], k[7], k[8]
    z0, z1, z2, z3 = 1.0, sin_x1, x2, x4
    xi = _xi(x1, centres)
    e, e_dot = -x1, -x2
    e_s = e_dot + k0 * e
    ebar_s_dot = k0 * e_dot
    nu = eta * e_s + ebar_s_dot
    ts_alpha = 0.0
    ts_beta = 0.0
    Aa, Ab = A[0], A[1]
    for i in range(Aa.shape[0]):
        if xi[i] != 0.0:
            ts_alpha += xi[i] * (Aa[i, 0] * z0 + Aa[i, 1] * z1 + Aa[i, 2] * z2 + Aa[i, 3] * z3)
            ts_beta += xi[i] * (Ab[i, 0] * z0 + Ab[i, 1] * z1 + Ab[i, 2] * z2 + Ab[i, 3] * z3)
    ka, kb = rows[0], rows[1]
    alpha_hat = (ka[0] * z0 + ka[1] * z1 + ka[2] * z2 + ka[3] * z3) + ts_alpha
    beta_sum = (kb[0] * z0 + kb[1] * z1 + kb[2] * z2 + kb[3] * z3) + ts_beta
    beta_hat = minus_beta0 if minus_beta0 < beta_sum else beta_sum  # Python's min(beta_sum, -beta0)
    u_ce = (-alpha_hat + nu) / beta_hat
    s = 1.0 if e_s > 0.0 else -1.0 if e_s < 0.0 else 0.0
    u_sd = -((w_alpha + w_beta * abs(u_ce)) / beta0) * s
    u_bd = 0.0
    if abs(e_s) >= m_e:
        f_alpha = k[17] * abs(sin_x1) + k[16] * abs(x2) + k[18] * abs(x4) + f_alpha_offset
        u_bd = -((f_alpha + f_beta * abs(u_ce) + abs(ebar_s_dot)) / beta0) * s
    if k[9] != 0.0:
        scale_alpha = k[10] * e_s
        scale_beta = k[11] * e_s * u_ce
        if math.isfinite(scale_alpha) and math.isfinite(scale_beta):
            _projected_step4(Aa, xi, z0, z1, z2, z3, scale_alpha, rows[2], rows[3])
            _projected_step4(Ab, xi, z0, z1, z2, z3, scale_beta, rows[4], rows[5])
    norm_a, distance_a = _frobenius_and_distance(Aa, rows[6], k[19])
    norm_b, distance_b = _frobenius_and_distance(Ab, rows[7], k[19])
    v = 0.5 * e_s * e_s
    if k[12] > 0:
        v += distance_a / k[14]
    if k[13] > 0:
        v += distance_b / k[15]
    return u_ce + u_sd + u_bd, e_s, beta_hat, u_ce, u_sd, u_bd, norm_a, norm_b, v

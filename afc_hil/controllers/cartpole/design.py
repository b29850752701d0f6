"""Everything the ``cartpole_dfls`` law computes once from its parameters: the matrices,
P of (29), the fuzzy basis and the chosen reading (models.md D.3–D.7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..base import ConfigError
from .basis import DiagonalBasis, h13_basis
from .params import DflsParams
from .readings import Corrections, resolve
from .riccati import PRINTED_P, brunovsky, closed_loop_matrix, solve_riccati_29


@dataclass(frozen=True)
class DflsDesign:
    """The fixed part of the controller.

    Attributes
    ----------
    corrections : Corrections
        The reading after the single overrides.
    a_obs : (2, 2) array
        The matrix on ê in the observer (25): A0 (#9 corrected) or A_c (as printed).
    k_c, k_o : (2,) arrays
        K_c = [k2, k1] and K0 = [k01, k02].
    p : (2, 2) array
        P of (29) (scipy, #12–#13 corrected) or the printed P.
    basis : DiagonalBasis
        φ(x̂) (46) and φ(x̂, u) (47).
    h : float
        Identifier weight of (30) (#16).
    g_min : float
        Projection floor of θ_g (#10); 0 when the projection is off.
    """

    corrections: Corrections
    a_obs: np.ndarray
    k_c: np.ndarray
    k_o: np.ndarray
    p: np.ndarray
    basis: DiagonalBasis
    h: float
    g_min: float


def make_design(params: DflsParams) -> DflsDesign:
    """Build the design of ``params`` (one Riccati solve)."""
    fixes = resolve(params.reading, params.overrides())
    a_c = closed_loop_matrix(params.k_c)
    a0, _, _ = brunovsky(2)
    if fixes.fix13_riccati_P:
        p = solve_riccati_29(a_c, np.diag(params.q_diag), params.lam, params.rho)
    else:
        p = PRINTED_P.copy()
    u_range = params.u_max_N if fixes.fix2_u_set_range_N is None else fixes.fix2_u_set_range_N
    if not math.isfinite(u_range):
        raise ConfigError(
            "cartpole_dfls: u_max_N = inf needs fix2_u_set_range_N, the range of the u-sets of (47)"
        )
    return DflsDesign(
        corrections=fixes,
        a_obs=a0 if fixes.fix9_brunovsky_observer else a_c,
        k_c=np.asarray(params.k_c, dtype=float),
        k_o=np.asarray(params.k_o, dtype=float),
        p=p,
        basis=h13_basis(u_range),
        h=fixes.fix16_h,
        g_min=params.g_min_fraction * params.theta_g0 if fixes.fix10_projection else 0.0,
    )

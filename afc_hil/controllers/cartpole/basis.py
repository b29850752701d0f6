"""The fuzzy basis vectors φ(x̂) (46) and φ(x̂, u) (47) of [H13], evaluated in log form.

Five "diagonal" rules (models.md D.4, D.5 #1): rule l uses the l-th Gaussian set on every
input, so with μ_l(x) = exp(−((x − c_l)/σ)²)::

    φ_l(x̂)    = μ_l(x̂1) μ_l(x̂2)          / Σ_j μ_j(x̂1) μ_j(x̂2)            (46)
    φ_l(x̂, u) = μ_l(x̂1) μ_l(x̂2) μ_l(u)   / Σ_j μ_j(x̂1) μ_j(x̂2) μ_j(u)     (47)

Why log form (models.md D.7): with the printed u-sets on ±π/6, every μ_l(u) underflows to 0
once |u| ≳ 4 N and (47) becomes 0/0; far from the centres (a falling pole) (46) does the same.
The product of Gaussians is exp of a sum, so φ is a softmax of the log-grades
s_l = −Σ_i ((z_i − c_{i,l})/σ_i)², computed as exp(s_l − max s) / Σ exp(s_j − max s). It equals
the quotient above wherever that is representable (tests compare it with the fuzzy core's
``GaussianPartition.grades`` and ``normalized_basis``) and stays defined everywhere else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from afc_hil.fuzzy.membership import GaussianPartition

#: Centres of Hamdy's five sets on each state, rad or rad/s [seed, Step 4]: −π/6 … π/6.
H13_STATE_CENTRES = (-math.pi / 6, -math.pi / 12, 0.0, math.pi / 12, math.pi / 6)
#: Width σ of every state set [seed, Step 4]: π/24.
H13_STATE_WIDTH = math.pi / 24


def u_partition(u_range: float) -> GaussianPartition:
    """The five sets on u of (47): centres 0, ±u_range/2, ±u_range, width u_range/4.

    With ``u_range`` = π/6 these are the printed sets of Step 4 (D.5 #2 as printed); with
    ``u_range`` = u_max they are the rescaled sets of D.5 #2's reading [proposed], same shape
    (width = half the spacing of the centres, as π/24 is to π/12).
    """
    if not (u_range > 0 and math.isfinite(u_range)):
        raise ValueError(f"u-set range must be finite and > 0, got {u_range!r}")
    centres = tuple(u_range * c for c in (-1.0, -0.5, 0.0, 0.5, 1.0))
    return GaussianPartition(centres, u_range / 4.0)


def softmax(log_grades: np.ndarray) -> np.ndarray:
    """exp(s_l − max s) / Σ_j exp(s_j − max s): the normalized basis from log-grades s."""
    shifted = np.exp(log_grades - log_grades.max())
    return shifted / shifted.sum()


@dataclass(frozen=True)
class DiagonalBasis:
    """φ(x̂) and φ(x̂, u) of [H13] (46)–(47) on ``n`` states with one shared partition.

    Parameters
    ----------
    state_sets : GaussianPartition
        The sets on each state x̂_i (Hamdy's five Gaussians by default) [seed].
    u_sets : GaussianPartition
        The sets on u (see :func:`u_partition`); same number of sets.
    """

    state_sets: GaussianPartition
    u_sets: GaussianPartition
    size: int = field(init=False)
    #: log μ_l(0) of the u-sets, the design constant of φ(x̂, 0) (read-only).
    u0_log_grades: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.state_sets.size != self.u_sets.size:
            raise ValueError(
                f"DiagonalBasis: {self.state_sets.size} state sets but {self.u_sets.size} u-sets; "
                "a diagonal rule base needs the same number"
            )
        object.__setattr__(self, "size", self.state_sets.size)
        u0 = self.u_log_grades(0.0)
        u0.setflags(write=False)
        object.__setattr__(self, "u0_log_grades", u0)

    def state_log_grades(self, x_hat: np.ndarray) -> np.ndarray:
        """s_l(x̂) = Σ_i log μ_l(x̂_i), the log of rule l's premise grade on the states."""
        if not np.all(np.isfinite(x_hat)):
            raise ValueError(f"fuzzy basis (46): estimated state x̂ is not finite: {x_hat.tolist()}")
        return sum(self.state_sets.log_grades(float(xi)) for xi in x_hat)

    def phi(self, x_hat: np.ndarray) -> np.ndarray:
        """φ(x̂), [H13] (46): normalized products of the l-th grades of every state."""
        return softmax(self.state_log_grades(x_hat))

    def phi_u(self, x_hat: np.ndarray, u: float) -> np.ndarray:
        """φ(x̂, u), [H13] (47): as (46) with the l-th u-set as one more premise."""
        return softmax(self.state_log_grades(x_hat) + self.u_log_grades(u))

    def u_log_grades(self, u: float) -> np.ndarray:
        """log μ_l(u) of the five u-sets of (47)."""
        if not math.isfinite(u):
            raise ValueError(f"fuzzy basis (47): input u is not finite: {u!r}")
        return self.u_sets.log_grades(float(u))


def h13_basis(u_range: float) -> DiagonalBasis:
    """Hamdy's five diagonal rules: state sets of Step 4 [seed], u-sets of :func:`u_partition`."""
    return DiagonalBasis(GaussianPartition(H13_STATE_CENTRES, H13_STATE_WIDTH), u_partition(u_range))

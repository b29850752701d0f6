"""Takagi–Sugeno fuzzy systems F(x) = zᵀAᵀξ(x), the notation of every adaptive law.

models.md A.8 ([P97] eqs. (11)–(14), after Spooner & Passino):

    F(x) = Σ_i g_i(x) μ_i(x) / Σ_i μ_i(x),   g_i(x) = a_{i,1} z_1(x) + … + a_{i,m} z_m(x)
    ξ(x) = [μ_1, …, μ_R]ᵀ / Σ_i μ_i,   A = [a_{i,j}] (R×m),   F(x) = zᵀ Aᵀ ξ.

Rule i's premise grade μ_i is the product of the grades of its sets on each input (product
inference). The "standard fuzzy system" (singleton consequents, centre-average
defuzzification, models.md B.4, C.6) is the special case z = [1], where F = Σ_i c_i ξ_i.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .membership import FuzzyPartition, MembershipError

__all__ = ["FuzzyInferenceError", "RuleActivation", "TakagiSugeno", "normalized_basis"]


class FuzzyInferenceError(ValueError):
    """An input, a rule or a parameter matrix does not fit the fuzzy system."""


def normalized_basis(grades: Sequence[float]) -> tuple[float, ...]:
    """Fuzzy basis functions ξ_i = μ_i / Σ_j μ_j (models.md A.8, [P97] eq. (13)).

    Raises
    ------
    FuzzyInferenceError
        If Σμ = 0 (no rule fires: the input lies outside every premise) or is not finite.
    """
    total = math.fsum(grades)
    if not (total > 0 and math.isfinite(total)):
        raise FuzzyInferenceError(
            f"normalized_basis: sum of rule grades is {total}; no rule fires for this input "
            "(Σμ must be > 0: use shoulders or widen the partition)"
        )
    return tuple([g / total for g in grades])  # a list comprehension: no generator frame per grade


@dataclass(frozen=True)
class RuleActivation:
    """How strongly one rule fired at one input.

    Attributes
    ----------
    rule : int
        Rule index i (row of A).
    sets : tuple of int
        The set index on each input of the rule's premise.
    grade : float
        μ_i(x), the product of the premise grades.
    basis : float
        ξ_i(x) = μ_i / Σμ.
    """

    rule: int
    sets: tuple[int, ...]
    grade: float
    basis: float


class TakagiSugeno:
    """A Takagi–Sugeno system with product inference over given premises.

    Parameters
    ----------
    premises : sequence of FuzzyPartition
        One partition per input x_1 … x_n.
    n_regressors : int
        m, the length of z(x) (1 for the standard fuzzy system).
    rules : sequence of tuple of int, optional
        Rule i's set index on each input. Default: the full grid, in
        ``itertools.product`` order (the last input varies fastest), R = Π_j R_j.

    Examples
    --------
    >>> from afc_hil.fuzzy import TriangularPartition
    >>> ts = TakagiSugeno([TriangularPartition([-1.0, 0.0, 1.0])], n_regressors=1)
    >>> ts.value([0.5], [1.0], [[-2.0], [0.0], [2.0]])
    1.0
    """

    def __init__(
        self,
        premises: Sequence[FuzzyPartition],
        n_regressors: int,
        rules: Sequence[Sequence[int]] | None = None,
    ) -> None:
        self.premises = tuple(premises)
        if not self.premises:
            raise FuzzyInferenceError("TakagiSugeno: need at least one premise partition")
        if isinstance(n_regressors, bool) or not isinstance(n_regressors, int) or n_regressors < 1:
            raise FuzzyInferenceError(f"TakagiSugeno: n_regressors must be an int >= 1, got {n_regressors!r}")
        self.n_regressors = n_regressors
        sizes = [p.size for p in self.premises]
        grid = tuple(itertools.product(*(range(s) for s in sizes)))
        self.rules = grid if rules is None else tuple(tuple(int(j) for j in r) for r in rules)
        self._check_rules(sizes)
        self._grid = self.rules == grid  # the full grid in product order (given or by default)

    @classmethod
    def standard(cls, premises: Sequence[FuzzyPartition], rules=None) -> "TakagiSugeno":
        """The standard fuzzy system: z = [1], F = Σ_i c_i ξ_i (centre average)."""
        return cls(premises, 1, rules)

    def _check_rules(self, sizes: list[int]) -> None:
        if not self.rules:
            raise FuzzyInferenceError("TakagiSugeno: the rule list is empty")
        for i, rule in enumerate(self.rules):
            if len(rule) != len(sizes) or any(not 0 <= j < s for j, s in zip(rule, sizes)):
                raise FuzzyInferenceError(
                    f"TakagiSugeno: rule {i} {rule} does not index the input sets (sizes {sizes})"
                )

    @property
    def n_inputs(self) -> int:
        return len(self.premises)

    @property
    def n_rules(self) -> int:
        """R, the number of rules (rows of A)."""
        return len(self.rules)

    def grades(self, x: Sequence[float]) -> tuple[float, ...]:
        """Rule grades μ_i(x) = Π_j μ_{j, r_ij}(x_j) (product inference)."""
        if len(x) != self.n_inputs:
            raise FuzzyInferenceError(f"TakagiSugeno: expected {self.n_inputs} inputs, got {len(x)}")
        try:
            per_input = [p.grades(float(v)) for p, v in zip(self.premises, x)]
        except MembershipError as exc:
            raise FuzzyInferenceError(f"TakagiSugeno: input {list(x)}: {exc}") from None
        if len(per_input) == 1 and self._grid:
            return per_input[0]
        return tuple(math.prod(g[j] for g, j in zip(per_input, rule)) for rule in self.rules)

    def basis(self, x: Sequence[float]) -> tuple[float, ...]:
        """ξ(x) = μ(x)/Σμ(x), length R (models.md A.8)."""
        return normalized_basis(self.grades(x))

    def basis_array(self, x: np.ndarray) -> np.ndarray:
        """Vectorized ξ for inputs of shape (..., n): returns shape (..., R)."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1:] != (self.n_inputs,):
            raise FuzzyInferenceError(f"TakagiSugeno: last axis must be {self.n_inputs} inputs, got {x.shape}")
        per_input = [p.grades_array(x[..., j]) for j, p in enumerate(self.premises)]
        mu = np.ones(x.shape[:-1] + (self.n_rules,))
        for j, g in enumerate(per_input):
            mu = mu * g[..., [rule[j] for rule in self.rules]]
        total = mu.sum(axis=-1, keepdims=True)
        if not np.all(total > 0):
            raise FuzzyInferenceError("TakagiSugeno.basis_array: no rule fires for some input (Σμ = 0)")
        return mu / total

    def _matrix(self, A) -> np.ndarray:
        A = np.asarray(A, dtype=float)
        if A.shape != (self.n_rules, self.n_regressors):
            raise FuzzyInferenceError(
                f"TakagiSugeno: A must be R×m = {self.n_rules}×{self.n_regressors}, got shape {A.shape}"
            )
        return A

    def _regressor(self, z) -> np.ndarray:
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (self.n_regressors,):
            raise FuzzyInferenceError(f"TakagiSugeno: z must have m = {self.n_regressors} entries, got {z.size}")
        return z

    def value(self, x: Sequence[float], z, A) -> float:
        """F(x) = zᵀ Aᵀ ξ(x) (models.md A.8, [P97] eqs. (13)–(14))."""
        return self.value_from_basis(self.basis(x), z, A)

    def value_from_basis(self, xi: Sequence[float], z, A) -> float:
        """F = zᵀ Aᵀ ξ for a basis ξ already computed (one ξ serves α̂ and β̂)."""
        return float(np.asarray(xi, dtype=float) @ self._matrix(A) @ self._regressor(z))

    def centre_average(self, x: Sequence[float], centres: Sequence[float]) -> float:
        """Standard fuzzy system F(x) = Σ_i c_i ξ_i(x) (z = [1], A = c as a column)."""
        xi = self.basis(x)
        if len(centres) != self.n_rules:
            raise FuzzyInferenceError(f"TakagiSugeno: {len(centres)} centres for {self.n_rules} rules")
        return math.fsum(c * b for c, b in zip(centres, xi))

    def regressor_outer(self, xi: Sequence[float], z) -> np.ndarray:
        """ξ zᵀ (R×m), the matrix every adaptation law Ȧ = −η ξ zᵀ e_s … uses (models.md A.8 (18))."""
        xi = np.asarray(xi, dtype=float).reshape(-1)
        if xi.shape != (self.n_rules,):
            raise FuzzyInferenceError(f"TakagiSugeno: ξ must have R = {self.n_rules} entries, got {xi.size}")
        return np.outer(xi, self._regressor(z))

    def activation(self, x: Sequence[float]) -> list[RuleActivation]:
        """The rules that fired at ``x`` (μ_i > 0), strongest first."""
        mu = self.grades(x)
        xi = normalized_basis(mu)
        fired = [RuleActivation(i, self.rules[i], m, b) for i, (m, b) in enumerate(zip(mu, xi)) if m > 0]
        return sorted(fired, key=lambda r: -r.grade)

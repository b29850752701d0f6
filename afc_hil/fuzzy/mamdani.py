"""Mamdani inference: min premise, product implication, then one of two defuzzifications.

The ball-and-beam fuzzy controller of [P97] Sec. IV-B (models.md C.5): "we use minimum to
represent the premise and product for the implication, and centroid defuzzification".
For a crisp (singleton-fuzzified) input x, rule r with premise sets (j_1, …, j_n) and
consequent set k_r fires with

    w_r = min_j μ_{j, j_r}(x_j)                               (min premise)

and the crisp output of the defuzzification named in ``DEFUZZIFICATIONS``:

``"centre_of_gravity"`` (the ball-and-beam rule base's, issue 10)
    the centroid of the individual implied sets w_r μ_{k_r} (product implication), each
    counted with its own area (the "center of gravity" of Passino and Yurkovich's *Fuzzy
    Control*, the textbook of [P97]'s group)::

        y* = Σ_r b_k w_r A_k / Σ_r w_r A_k,   k = k_r,  A_k = ∫ μ_k dy,  b_k = ∫ y μ_k dy / A_k

    which for equal symmetric output sets is the centre average Σ_r c_k w_r / Σ_r w_r;
``"centroid_of_max"`` (the default here, scikit-fuzzy's; the ball and beam's before issue 10)
    the centroid of the max-aggregated set::

        μ_agg(y) = max_r w_r μ_{k_r}(y),   y* = ∫ y μ_agg(y) dy / ∫ μ_agg(y) dy

on an output universe sampled at N points (1001 by default). The integrals are exact for
the piecewise-linear interpolant of the samples (as scikit-fuzzy's ``centroid`` computes
them): on each segment [y_k, y_{k+1}] of length h,

    ∫ μ dy = h (μ_k + μ_{k+1}) / 2,   ∫ y μ dy = h (μ_k (2 y_k + y_{k+1}) + μ_{k+1} (y_k + 2 y_{k+1})) / 6.

With max aggregation this is *not* the centre average Σ c_k w_k / Σ w_k, even for equal
symmetric output sets: overlapping scaled sets lose the area under the smaller one
(models.md C.5's "check" holds for sum aggregation only; docs/fuzzy.md has the measured
difference on the ball-and-beam rule base). The seed names min premise, product implication
and centroid, not the aggregation; issue 10 chose the centre of gravity, with which the DAFC
(Σ_r c_r ξ_r, ξ from :meth:`MamdaniSystem.basis`) starts from exactly this controller.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .membership import FuzzyPartition, MembershipError
from .takagi_sugeno import FuzzyInferenceError

from afc_hil.registry import Registry

__all__ = ["DEFUZZIFICATIONS", "MamdaniActivation", "MamdaniRule", "MamdaniSystem", "centroid"]


def centroid(universe: np.ndarray, membership: np.ndarray) -> float:
    """Centroid of the piecewise-linear membership function through the samples.

    y* = Σ_k h_k (μ_k (2y_k + y_{k+1}) + μ_{k+1}(y_k + 2y_{k+1})) / 6  /  Σ_k h_k (μ_k + μ_{k+1}) / 2.

    Raises
    ------
    FuzzyInferenceError
        If the area is 0 (no rule fired).
    """
    return _centroid_on(_segment_weights(np.asarray(universe, dtype=float)), np.asarray(membership, dtype=float))


def _segment_weights(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the centroid needs of a fixed universe: h_k, 2y_k + y_{k+1} and y_k + 2y_{k+1}."""
    y0, y1 = y[:-1], y[1:]
    return np.diff(y), 2.0 * y0 + y1, y0 + 2.0 * y1


def _centroid_on(weights: tuple[np.ndarray, np.ndarray, np.ndarray], mu: np.ndarray) -> float:
    """:func:`centroid` from the universe's :func:`_segment_weights` (the same arithmetic)."""
    h, w0, w1 = weights
    m0, m1 = mu[:-1], mu[1:]
    area = float(np.sum(h * (m0 + m1))) / 2.0
    if not area > 0:
        raise FuzzyInferenceError("centroid: the aggregated output set is empty (no rule fired)")
    moment = float(np.sum(h * (m0 * w0 + m1 * w1))) / 6.0
    return moment / area


@dataclass(frozen=True)
class MamdaniRule:
    """If x_1 is A_{1, premise[0]} and … then y is B_{consequent}."""

    premise: tuple[int, ...]
    consequent: int


@dataclass(frozen=True)
class MamdaniActivation:
    """One fired rule: its index, premise sets, consequent set and strength w_r = min_j μ."""

    rule: int
    premise: tuple[int, ...]
    consequent: int
    strength: float


class MamdaniSystem:
    """A Mamdani fuzzy system on crisp inputs (singleton fuzzification).

    Parameters
    ----------
    premises : sequence of FuzzyPartition
        The sets on each input.
    output_sets : FuzzyPartition
        The sets B_k on the output; sampled once on the universe.
    rules : sequence of MamdaniRule
        The rule base.
    universe : (float, float)
        The output universe [y_min, y_max].
    n_points : int
        Samples of the universe (default 1001).
    defuzzification : str
        A name of ``DEFUZZIFICATIONS``: ``"centroid_of_max"`` (default) or ``"centre_of_gravity"``.
    """

    def __init__(
        self,
        premises: Sequence[FuzzyPartition],
        output_sets: FuzzyPartition,
        rules: Sequence[MamdaniRule],
        universe: tuple[float, float],
        n_points: int = 1001,
        defuzzification: str = "centroid_of_max",
    ) -> None:
        if defuzzification not in DEFUZZIFICATIONS:
            raise FuzzyInferenceError(f"MamdaniSystem: defuzzification {defuzzification!r} is unknown "
                                      f"(known: {', '.join(DEFUZZIFICATIONS)})")
        self.defuzzification = defuzzification
        self.premises = tuple(premises)
        self.rules = tuple(rules)
        lo, hi = (float(v) for v in universe)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise FuzzyInferenceError(f"MamdaniSystem: universe must be finite with min < max, got {universe}")
        if isinstance(n_points, bool) or not isinstance(n_points, int) or n_points < 2:
            raise FuzzyInferenceError(f"MamdaniSystem: n_points must be an int >= 2, got {n_points!r}")
        self.universe = np.linspace(lo, hi, n_points)
        self._segment_weights = _segment_weights(self.universe)  # fixed universe: computed once
        self.output_sets = output_sets
        self._output_grades = output_sets.grades_array(self.universe).T  # (K, N)
        self._check_rules()
        self._by_consequent = tuple(
            tuple(i for i, r in enumerate(self.rules) if r.consequent == k) for k in range(output_sets.size)
        )
        h = np.diff(self.universe)
        #: A_k = ∫ μ_k dy and b_k = ∫ y μ_k dy / A_k of each output set (trapezoid on the samples).
        self.set_areas = np.array([float(np.sum(h * (g[:-1] + g[1:]))) / 2.0 for g in self._output_grades])
        self.set_centroids = np.array([_centroid_on(self._segment_weights, g) for g in self._output_grades])
        self._rule_areas = np.array([self.set_areas[r.consequent] for r in self.rules])
        self._rule_centroids = np.array([self.set_centroids[r.consequent] for r in self.rules])

    def _check_rules(self) -> None:
        if not self.rules:
            raise FuzzyInferenceError("MamdaniSystem: the rule base is empty")
        sizes = [p.size for p in self.premises]
        for i, r in enumerate(self.rules):
            ok_premise = len(r.premise) == len(sizes) and all(0 <= j < s for j, s in zip(r.premise, sizes))
            if not ok_premise or not 0 <= r.consequent < self.output_sets.size:
                raise FuzzyInferenceError(
                    f"MamdaniSystem: rule {i} {r} does not index the sets (inputs {sizes}, "
                    f"output {self.output_sets.size})"
                )

    def strengths(self, x: Sequence[float]) -> tuple[float, ...]:
        """w_r = min_j μ_{j, premise_r[j]}(x_j) for every rule (min premise)."""
        if len(x) != len(self.premises):
            raise FuzzyInferenceError(f"MamdaniSystem: expected {len(self.premises)} inputs, got {len(x)}")
        try:
            grades = [p.grades(float(v)) for p, v in zip(self.premises, x)]
        except MembershipError as exc:
            raise FuzzyInferenceError(f"MamdaniSystem: input {list(x)}: {exc}") from None
        return tuple(min(g[j] for g, j in zip(grades, r.premise)) for r in self.rules)

    def aggregate(self, x: Sequence[float]) -> np.ndarray:
        """μ_agg(y) = max_r w_r μ_{k_r}(y) on the universe (product implication, max aggregation)."""
        return self.aggregate_strengths(self.strengths(x))

    def aggregate_strengths(self, w: Sequence[float]) -> np.ndarray:
        """:meth:`aggregate` from rule strengths w (one per rule) already computed by :meth:`strengths`."""
        # max_r w_r μ_k(y) over the rules of one consequent k is (max_r w_r) μ_k(y), as μ_k ≥ 0.
        per_set = np.array([max((w[i] for i in rules), default=0.0) for rules in self._by_consequent])
        return np.max(per_set[:, None] * self._output_grades, axis=0)

    def infer(self, x: Sequence[float]) -> float:
        """The crisp output y* (centroid of :meth:`aggregate`)."""
        return self.infer_strengths(self.strengths(x))

    def infer_strengths(self, w: Sequence[float]) -> float:
        """:meth:`infer` from rule strengths w already computed by :meth:`strengths` (one w serves
        the output and the diagnostics)."""
        return DEFUZZIFICATIONS.get(self.defuzzification)(self, w)

    def basis(self, x: Sequence[float]) -> np.ndarray:
        """ξ_r = w_r A_{k_r} / Σ_s w_s A_{k_s}: the centre of gravity is Σ_r b_{k_r} ξ_r, so a
        DAFC Σ_r c_r ξ_r with c_r(0) = b_{k_r} starts from exactly this controller."""
        return self.basis_strengths(self.strengths(x))

    def basis_strengths(self, w: Sequence[float]) -> np.ndarray:
        """:meth:`basis` from rule strengths already computed."""
        weighted = np.asarray(w, dtype=float) * self._rule_areas
        total = float(np.sum(weighted))
        if not total > 0:
            raise FuzzyInferenceError("MamdaniSystem: no rule fired")
        return weighted / total

    def rule_centroids(self) -> np.ndarray:
        """b_{k_r} per rule: the centroid of each rule's output set."""
        return self._rule_centroids.copy()

    def activation(self, x: Sequence[float]) -> list[MamdaniActivation]:
        """The rules that fired at ``x`` (w_r > 0), strongest first."""
        fired = [
            MamdaniActivation(i, r.premise, r.consequent, w)
            for i, (r, w) in enumerate(zip(self.rules, self.strengths(x)))
            if w > 0
        ]
        return sorted(fired, key=lambda a: -a.strength)


#: Defuzzifications by name: ``(system, rule strengths) -> y*``.
DEFUZZIFICATIONS: Registry = Registry("defuzzification")


@DEFUZZIFICATIONS.register("centre_of_gravity")
def centre_of_gravity(system: MamdaniSystem, w: Sequence[float]) -> float:
    """y* = Σ_r b_{k_r} w_r A_{k_r} / Σ_r w_r A_{k_r} (the individual implied sets' centroid)."""
    return float(system.basis_strengths(w) @ system._rule_centroids)


@DEFUZZIFICATIONS.register("centroid_of_max")
def centroid_of_max(system: MamdaniSystem, w: Sequence[float]) -> float:
    """y* = centroid of max_r w_r μ_{k_r}(y) (the aggregation before issue 10)."""
    return _centroid_on(system._segment_weights, system.aggregate_strengths(w))

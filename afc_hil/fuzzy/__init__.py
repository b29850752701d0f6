"""Fuzzy systems: membership functions, Takagi–Sugeno (F = zᵀAᵀξ) and Mamdani inference.

A library: it imports nothing of the bench (docs/fuzzy.md describes it).
"""

from .mamdani import MamdaniActivation, MamdaniRule, MamdaniSystem, centroid
from .membership import (
    FuzzyPartition,
    GaussianPartition,
    MembershipError,
    TriangularPartition,
    gaussian,
    trapezoidal,
    triangular,
)
from .takagi_sugeno import FuzzyInferenceError, RuleActivation, TakagiSugeno, normalized_basis

__all__ = [
    "FuzzyInferenceError",
    "FuzzyPartition",
    "GaussianPartition",
    "MamdaniActivation",
    "MamdaniRule",
    "MamdaniSystem",
    "MembershipError",
    "RuleActivation",
    "TakagiSugeno",
    "TriangularPartition",
    "centroid",
    "gaussian",
    "normalized_basis",
    "trapezoidal",
    "triangular",
]

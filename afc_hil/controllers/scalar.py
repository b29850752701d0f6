"""Scalar helpers shared by the control laws of several plants."""

from __future__ import annotations


def sgn(value: float) -> float:
    """sgn with sgn(±0) = 0 (and sgn(NaN) = 0)."""
    return 1.0 if value > 0.0 else -1.0 if value < 0.0 else 0.0

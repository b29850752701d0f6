"""Incremental optical encoder (models.md A.1): counts edges from where it was at power-on."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import Instrument, register_instrument


@register_instrument("encoder")
@dataclass
class OpticalEncoder(Instrument):
    """An incremental encoder read by a quadrature counter that starts at zero at power-on.

    The reading is

        y = y0 + Δ · floor((θ − θ(0)) / Δ + φ),   Δ = 2π / counts_per_rev,

    with θ(0) the true angle at the first sample, ``y0`` the value the lab assumes for that
    start (``start_reading``; for the pendulum π, "the pendulum's stable equilibrium point,
    where it is assumed to have a value of π", models.md A.1 [seed]) and φ the fraction of a
    count the disc sits at when the counter starts. Readings are integer multiples of Δ away
    from ``y0``; the error is within (φ − 1)Δ … φΔ, i.e. ±Δ/2 for φ = 0.5.

    Parameters
    ----------
    counts_per_rev : int
        Counts per revolution after quadrature decoding: 4096 [proposed] (models.md A.11).
    start_reading : float or None
        What the counter reports at power-on (rad). None: the true angle at the first sample
        (the lab knows where it started the rig, as the paper assumes).
    initial_phase : float
        φ in [0, 1): where between two edges the disc is at power-on; 0.5 [proposed] makes
        the encoder round to the nearest count.
    """

    counts_per_rev: int = 4096  # [proposed] models.md A.11
    start_reading: float | None = None
    initial_phase: float = 0.5  # [proposed]

    def check(self) -> None:
        self._require(self.counts_per_rev > 0, f"counts_per_rev must be > 0, got {self.counts_per_rev}")
        self._require(0.0 <= self.initial_phase < 1.0, f"initial_phase must be in [0, 1), got {self.initial_phase}")
        self._step = 2.0 * math.pi / self.counts_per_rev

    def reset(self, rng) -> None:
        self._origin: float | None = None
        self._zero = 0.0

    def __call__(self, value: float, t: float) -> float:
        if self._origin is None:
            self._origin = value
            self._zero = value if self.start_reading is None else self.start_reading
        count = math.floor((value - self._origin) / self._step + self.initial_phase)
        return self._zero + count * self._step

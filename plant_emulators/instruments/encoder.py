"""Incremental optical encoder (models.md A.1): counts edges from where it was at power-on."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import DigitalInstrument, register_instrument

#: The ``initial_phase`` value that draws φ ~ U[0, 1) from the instrument's stream at reset.
RANDOM_PHASE = "random"


@register_instrument("encoder")
@dataclass
class OpticalEncoder(DigitalInstrument):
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
    initial_phase : float or "random"
        φ in [0, 1): where between two edges the disc is at power-on; 0.5 [proposed] makes
        the encoder round to the nearest count. ``"random"`` [proposed]: φ ~ U[0, 1), drawn
        once at every :meth:`reset` from the instrument's own seeded stream, because a real
        incremental encoder powers on wherever its disc happens to stand, an unknown fraction
        of a count from the grid the lab reads as its start value.
    """

    counts_per_rev: int = 4096  # [proposed] models.md A.11
    start_reading: float | None = None
    initial_phase: float | str = 0.5  # [proposed]; "random": U[0, 1) per run [proposed]

    def check(self) -> None:
        self._require(self.counts_per_rev > 0, f"counts_per_rev must be > 0, got {self.counts_per_rev}")
        if isinstance(self.initial_phase, str):
            self._require(self.initial_phase == RANDOM_PHASE,
                          f"initial_phase must be a number in [0, 1) or {RANDOM_PHASE!r}, got {self.initial_phase!r}")
        else:
            self._require(0.0 <= self.initial_phase < 1.0,
                          f"initial_phase must be in [0, 1), got {self.initial_phase}")
        self._step = 2.0 * math.pi / self.counts_per_rev

    def reset(self, rng) -> None:
        """Forget the start; draw φ ~ U[0, 1) from ``rng`` when ``initial_phase`` is "random"."""
        self._origin: float | None = None
        self._zero = 0.0
        self._phase = float(rng.random()) if self.initial_phase == RANDOM_PHASE else float(self.initial_phase)
        self._cycled_from: tuple[float, float] | None = None

    @property
    def phase(self) -> float:
        """φ of the current run (the fixed value, or the one drawn at the last reset)."""
        return self._phase

    def read(self, value: float, t: float) -> int:
        """The counter: floor((θ − θ(0))/Δ + φ), an int (the rig's side)."""
        if self._origin is None:
            self._start(value)
        try:
            return math.floor((value - self._origin) / self._step + self._phase)
        except (ValueError, OverflowError):
            self._fail(f"angle is {value!r} at t = {t} s")

    def _start(self, value: float) -> None:
        """The counter's first sample: at power-on it sets θ(0) and y0; after :meth:`power_cycle`
        it sets θ(0) and φ anew (the same disc and edges) and keeps y0."""
        if self._cycled_from is None:
            self._origin = value
            self._zero = value if self.start_reading is None else self.start_reading
            return
        origin, phase = self._cycled_from
        position = (value - origin) / self._step + phase
        self._origin, self._phase, self._cycled_from = value, position - math.floor(position), None

    def power_cycle(self) -> None:
        """The counter loses its count (a reboot of the rig's electronics): from the next sample
        it counts from zero where the disc stands then, and that reading is the start value y0
        the rig has always had (its firmware knows no other), so the reading jumps by the count
        lost. The edges stay where they are on the disc:

            count' = floor((θ − θr)/Δ + φ'),  φ' = frac((θr − θ(0))/Δ + φ),

        with θr the angle at that sample: the count of edges crossed since.
        """
        if self._origin is not None:
            self._cycled_from = (self._origin, self._phase)
            self._origin = None

    def convert(self, raw: int) -> float:
        """y0 + Δ·count (the controller's side; y0 from :meth:`calibration`)."""
        return self._zero + raw * self._step

    def calibration(self) -> tuple[float, ...]:
        """(y0,): the reading the lab assigns to power-on, known to the rig after its first sample."""
        return (float(self._zero),)

    def calibrate(self, values) -> None:
        """Take y0 from the rig's :meth:`calibration` (the controller's copy)."""
        values = tuple(values)
        self._require(len(values) == 1, f"calibration is (start reading,), got {values!r}")
        self._zero = values[0]

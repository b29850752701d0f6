"""Additive noise of a measurement, and the tank level float's bobbing (models.md B.5)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import Instrument, NormalStream, register_instrument


@register_instrument("gaussian_noise")
@dataclass
class GaussianNoise(Instrument):
    """y = u + μ + σ n, n ~ N(0, 1) drawn afresh each sample from the instrument's own seeded stream."""

    sigma: float = 0.0
    mean: float = 0.0

    def check(self) -> None:
        self._require(self.sigma >= 0, f"sigma must be >= 0, got {self.sigma}")

    def reset(self, rng) -> None:
        self._normal = NormalStream(rng)

    def __call__(self, value: float, t: float) -> float:
        return value + self.mean + self.sigma * self._normal()


@register_instrument("float_bobbing")
@dataclass
class FloatBobbing(Instrument):
    """The Styrofoam float misreads when the surface moves (models.md B.1 [seed], B.5 [proposed]).

        y = V + (A0 + c·|f|) sin(2π F t + φ),   f ≈ (V[k] − V[k−1]) / (t[k] − t[k−1])

    with A0 = 0.02 gal, c = 0.6 s, F = 0.8 Hz [proposed] (models.md B.5) and φ uniform on
    [0, 2π) from the instrument's seeded stream. models.md writes |f|; the instrument reads
    it as the surface's rate of change dV/dt (gal/s) — the only flow a sensor on the volume
    can see [inferred] — estimated by a backward difference of the true volume.

    Parameters
    ----------
    base_gal : float
        A0, the bobbing with a still surface.
    gal_per_flow : float
        c, extra amplitude per gal/s of surface motion (s).
    freq_hz : float
        F, the float's bobbing frequency.
    """

    base_gal: float = 0.02  # [proposed] models.md B.5
    gal_per_flow: float = 0.6  # [proposed] models.md B.5
    freq_hz: float = 0.8  # [proposed] models.md B.5

    def check(self) -> None:
        self._require(self.base_gal >= 0, f"base_gal must be >= 0, got {self.base_gal}")
        self._require(self.gal_per_flow >= 0, f"gal_per_flow must be >= 0, got {self.gal_per_flow}")
        self._require(self.freq_hz > 0, f"freq_hz must be > 0, got {self.freq_hz}")

    def reset(self, rng) -> None:
        self._phase = float(rng.uniform(0.0, 2.0 * math.pi))
        self._prev: tuple[float, float] | None = None

    def __call__(self, value: float, t: float) -> float:
        flow = 0.0
        if self._prev is not None and t > self._prev[1]:
            flow = (value - self._prev[0]) / (t - self._prev[1])
        self._prev = (value, t)
        amplitude = self.base_gal + self.gal_per_flow * abs(flow)
        return value + amplitude * math.sin(2.0 * math.pi * self.freq_hz * t + self._phase)

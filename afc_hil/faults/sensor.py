"""Sensor faults (co-simulation and rig): stages spliced at the front of a sensor's chain, on
the physical value before the lab's converter, so the rig's raw reading shows them.

Units are the sensor's own (rad for the pendulum's angles, m for the ball's position, gal for
the tank's level). Defaults are [proposed].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from plant_emulators.instruments import NormalStream, register_instrument

from afc_hil.faults.kinds import register_fault
from afc_hil.faults.stages import WindowedStage


@register_fault("sensor_stuck", family="sensor")
@register_instrument("sensor_stuck")
@dataclass
class SensorStuck(WindowedStage):
    """Stuck at its last value: inside the window the value of the tick before it."""

    def faulty(self, value: float, t: float) -> float:
        return self.held(value)


@register_fault("sensor_offset", family="sensor", strength="offset")
@register_instrument("sensor_offset")
@dataclass
class SensorOffset(WindowedStage):
    """y + offset inside the window.

    Parameters
    ----------
    offset : float
        Added to the value (sensor units); 0.05 [proposed].
    """

    offset: float = 0.05

    def check(self) -> None:
        super().check()
        self._require(math.isfinite(self.offset), f"offset must be finite, got {self.offset}")

    def faulty(self, value: float, t: float) -> float:
        return value + self.offset


@register_fault("sensor_drift", family="sensor", strength="rate_per_s")
@register_instrument("sensor_drift")
@dataclass
class SensorDrift(WindowedStage):
    """A slow drift: y + rate·(t − start_s) inside the window (back to y after it).

    Parameters
    ----------
    rate_per_s : float
        Drift rate (sensor units per s); 0.01 [proposed].
    """

    rate_per_s: float = 0.01

    def check(self) -> None:
        super().check()
        self._require(math.isfinite(self.rate_per_s), f"rate_per_s must be finite, got {self.rate_per_s}")

    def faulty(self, value: float, t: float) -> float:
        return value + self.rate_per_s * (t - self.start_s)


@register_fault("sensor_noise", family="sensor", strength="sigma")
@register_instrument("sensor_noise")
@dataclass
class SensorNoise(WindowedStage):
    """A noise burst: y + σ·n, n ~ N(0, 1) from the stage's own stream, inside the window.

    Parameters
    ----------
    sigma : float
        Standard deviation (sensor units); 0.02 [proposed].
    """

    sigma: float = 0.02

    def check(self) -> None:
        super().check()
        self._require(0.0 <= self.sigma < math.inf, f"sigma must be >= 0 and finite, got {self.sigma}")

    def reset(self, rng) -> None:
        super().reset(rng)
        self._normal = NormalStream(rng)

    def faulty(self, value: float, t: float) -> float:
        return value + self.sigma * self._normal()


@register_fault("encoder_missed_counts", family="sensor", strength="rate_hz")
@register_instrument("encoder_missed_counts")
@dataclass
class EncoderMissedCounts(WindowedStage):
    """An encoder that misses counts: n(t) = floor(rate·(t − start_s)) counts are lost inside the
    window, y − n·Δ with Δ = 2π/counts_per_rev. An incremental encoder never recovers a lost
    count, so after the window the n lost stay lost (the offset stays).

    Parameters
    ----------
    rate_hz : float
        Counts lost per second; 10 [proposed].
    counts_per_rev : int
        The encoder's counts per revolution; filled in from the chain's encoder.
    """

    rate_hz: float = 10.0
    counts_per_rev: int = 4096

    def check(self) -> None:
        super().check()
        self._require(0.0 <= self.rate_hz < math.inf, f"rate_hz must be >= 0 and finite, got {self.rate_hz}")
        self._require(self.counts_per_rev > 0, f"counts_per_rev must be > 0, got {self.counts_per_rev}")

    def reset(self, rng) -> None:
        super().reset(rng)
        self._lost = 0

    def passing(self, value: float, t: float) -> float:
        return value - self._lost * (2.0 * math.pi / self.counts_per_rev)

    def faulty(self, value: float, t: float) -> float:
        self._lost = math.floor(self.rate_hz * (t - self.start_s))
        return self.passing(value, t)


@register_fault("photodiode_dark", family="sensor")
@register_instrument("photodiode_dark")
@dataclass
class PhotodiodeDark(WindowedStage):
    """A photodiode array that reads dark (no diode shadowed): the array sees the ball at
    ``dark_position_m`` whatever it does, diode 0 by default.

    Parameters
    ----------
    dark_position_m : float
        Where a dark array puts the ball (m from the left end); 0 (diode 0) [proposed].
    """

    dark_position_m: float = 0.0

    def faulty(self, value: float, t: float) -> float:
        return self.dark_position_m

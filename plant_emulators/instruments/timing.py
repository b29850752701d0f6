"""Time-domain instruments: a delay of whole samples, and a sample-and-hold slower than the loop."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from .base import Instrument, register_instrument


#: The longest delay (samples): its queue is held in memory; 10⁶ is 10⁴ s at 10 ms.
MAX_DELAY_SAMPLES = 1_000_000


@register_instrument("delay")
@dataclass
class SampleDelay(Instrument):
    """y[k] = u[k − n] (y = ``initial`` for k < n): a transport delay of n controller samples.

    The tank's pump acts 2 samples (0.5 s) late in implementation [proposed] (models.md B.5).
    """

    samples: int = 1
    initial: float = 0.0

    def check(self) -> None:
        self._require(self.samples >= 0, f"samples must be >= 0, got {self.samples}")
        self._require(self.samples <= MAX_DELAY_SAMPLES, f"samples must be at most {MAX_DELAY_SAMPLES}, got {self.samples}")

    def reset(self, rng) -> None:
        self._queue = deque([self.initial] * self.samples)

    def __call__(self, value: float, t: float) -> float:
        if not self.samples:
            return value
        self._queue.append(value)
        return self._queue.popleft()


@register_instrument("sample_hold")
@dataclass
class SampleHold(Instrument):
    """Zero-order hold at its own period: y(t) = u(t_m), t_m = m·T the last sampling instant ≤ t.

    For a converter slower than the controller. Sampling instants are the integers m of
    floor(t/T + 1e-9), so the schedule follows the tick clock, not a float sum.
    """

    period_s: float = 0.01

    def check(self) -> None:
        self._require(self.period_s > 0 and math.isfinite(self.period_s), f"period_s must be > 0, got {self.period_s}")

    def reset(self, rng) -> None:
        self._m: int | None = None
        self._held = 0.0

    def __call__(self, value: float, t: float) -> float:
        m = math.floor(t / self.period_s + 1e-9)
        if m != self._m:
            self._m = m
            self._held = value
        return self._held

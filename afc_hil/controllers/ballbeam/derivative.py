"""Backward-difference rate of the photodiode index over a window (models.md C.7).

ẏ[k] = (y[k] − y[k−n]) / (n T), nT = 0.2 s [proposed, retuned: models.md C.7, a 1-sample
difference of the quantized index gives 100–1000 units/s spikes]. The time base is taken
from the tick indices, so a skipped tick (an invalid measurement) lengthens the window
instead of corrupting it; samples older than n ticks are dropped.
"""

from __future__ import annotations

from collections import deque


#: The longest window (s) a Params accepts: the window's samples are held, and a ball's rate
#: over more than 100 s is no derivative (the bench's is 0.2 s).
MAX_WINDOW_S = 100.0

class WindowedDifference:
    """ẏ[k] = (y[k] − y[k_old]) / ((k − k_old) T) with k − k_old ≤ n, the oldest kept sample.

    Parameters
    ----------
    period : float
        Controller period T (s).
    window : float
        nT (s); n = max(1, round(window / T)).
    """

    def __init__(self, period: float, window: float) -> None:
        self.period = period
        self.n = max(1, round(window / period))
        self._samples: deque[tuple[int, float]] = deque()

    def update(self, k: int, y: float) -> float:
        """Add sample y at tick k and return the rate (0 until a previous sample exists)."""
        samples = self._samples
        while samples and k - samples[0][0] > self.n:
            samples.popleft()
        samples.append((k, y))
        k_old, y_old = samples[0]
        if k_old == k:
            return 0.0
        return (y - y_old) / ((k - k_old) * self.period)

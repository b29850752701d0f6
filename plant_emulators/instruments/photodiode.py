"""The ball-and-beam's photodiode array (models.md C.1, C.2): the index of the shadowed diode."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..models.ball_beam import DIODE_PITCH_M
from .base import DigitalInstrument, UniformStream, register_instrument


@register_instrument("photodiode_array")
@dataclass
class PhotodiodeArray(DigitalInstrument):
    """Index of the diode the ball shadows, with occasional spikes (Fig. 14(b) of [P97]).

    The reading is ``i = clip(floor(r / s + 1/2), 0, n − 1)`` (models.md C.2, sensor model:
    y_meas = clip(round(x1), 0, 31)), with r the ball's position from the left end (m) and s
    the spacing. Spikes ("ball-position measurement noise [spikes between seventh and eighth
    seconds in Fig. 14(b)]" [seed]) arrive as a Poisson process of rate ``spike_rate_hz``:
    a spike adds ±k diodes, k uniform in 1..``spike_size``, for ``spike_duration_s`` (at least
    one sample), clipped to the array.

    Parameters
    ----------
    spacing_m : float
        Diode spacing, 0.75 in = 0.01905 m [seed].
    n_diodes : int
        32 diodes numbered 0–31 from the left [seed].
    spike_rate_hz : float
        Mean spikes per second (0: none). Implementation default 0.2 [proposed].
    spike_size : int
        Largest spike in diodes; 4 [proposed].
    spike_duration_s : float
        How long a spike lasts; 0 means one sample [proposed].
    """

    spacing_m: float = DIODE_PITCH_M  # [seed] 0.75 in, the plant's photodiode unit
    n_diodes: int = 32  # [seed]
    spike_rate_hz: float = 0.0
    spike_size: int = 4  # [proposed]
    spike_duration_s: float = 0.0  # [proposed]: one sample

    def check(self) -> None:
        self._require(self.spacing_m > 0, f"spacing_m must be > 0, got {self.spacing_m}")
        self._require(self.n_diodes >= 2, f"n_diodes must be >= 2, got {self.n_diodes}")
        self._require(self.spike_rate_hz >= 0, f"spike_rate_hz must be >= 0, got {self.spike_rate_hz}")
        self._require(self.spike_size >= 1, f"spike_size must be >= 1, got {self.spike_size}")
        self._require(self.spike_duration_s >= 0, f"spike_duration_s must be >= 0, got {self.spike_duration_s}")

    def reset(self, rng) -> None:
        self._uniform = UniformStream(rng)
        self._t_prev: float | None = None
        self._spike = 0
        self._spike_until = -math.inf

    def read(self, value: float, t: float) -> int:
        """The diode index, an int (the rig's side)."""
        if not math.isfinite(value):
            self._fail(f"ball position is {value!r} at t = {t} s")
        top = self.n_diodes - 1
        index = min(max(math.floor(value / self.spacing_m + 0.5), 0), top)
        if self.spike_rate_hz > 0:
            self._update_spike(t)
            index = min(max(index + self._spike, 0), top)
        return index

    def convert(self, raw: int) -> float:
        """The index is the value (diode units), as a float."""
        return float(raw)

    def _update_spike(self, t: float) -> None:
        if self._spike and t >= self._spike_until:
            self._spike = 0
        if self._t_prev is not None and not self._spike:
            p = 1.0 - math.exp(-self.spike_rate_hz * (t - self._t_prev))
            if self._uniform() < p:
                size = 1 + min(int(self._uniform() * self.spike_size), self.spike_size - 1)
                self._spike = size if self._uniform() < 0.5 else -size
                self._spike_until = t + max(self.spike_duration_s, 1e-12)
        self._t_prev = t

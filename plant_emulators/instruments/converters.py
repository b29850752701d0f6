"""Analogue-to-digital and digital-to-analogue converters: quantization, range and noise.

Both are digital instruments (:class:`~.base.DigitalInstrument`): ``read`` gives the code c,
``convert`` its value lo + c·q. The ADC reads on the rig and converts on the controller; the
DAC, first in an actuator chain, reads (the command's code) on the controller and converts
(the volts) on the rig.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import DigitalInstrument, NormalStream, register_instrument


def quantize(value: float, lo: float, hi: float, bits: int) -> float:
    """Nearest of the 2**bits levels lo + c·q, q = (hi − lo)/(2**bits − 1), c = 0 … 2**bits − 1.

    Values outside [lo, hi] read as the end codes (the converter saturates).
    """
    return code_value(quantize_code(value, lo, hi, bits), lo, hi, bits)


def quantize_code(value: float, lo: float, hi: float, bits: int) -> int:
    """The code c = clip(floor((x − lo)/q + 1/2), 0, 2**bits − 1), q = (hi − lo)/(2**bits − 1)."""
    top = (1 << bits) - 1
    q = (hi - lo) / top
    return min(max(math.floor((value - lo) / q + 0.5), 0), top)


def code_value(code: int, lo: float, hi: float, bits: int) -> float:
    """The level of code c: lo + c·q, q = (hi − lo)/(2**bits − 1)."""
    return lo + code * ((hi - lo) / ((1 << bits) - 1))


@dataclass
class _Converter(DigitalInstrument):
    bits: int = 12
    lo: float = 0.0
    hi: float = 10.0

    def code(self, value: float, t: float) -> int:
        """:func:`quantize_code` on the converter's range, c = clip(floor((x − lo)/q + 1/2), 0, top);
        InstrumentError for a NaN or infinite input.

        The same numbers as :func:`quantize_code` with q and top made once, in :meth:`check`
        (a tick's converter is one call: docs/performance.md, round 9).
        """
        try:
            c = math.floor((value - self.lo) / self._q + 0.5)
        except (ValueError, OverflowError):
            self._fail(f"input is {value!r} at t = {t} s")
        return 0 if c < 0 else self._top if c > self._top else c

    def convert(self, raw: int) -> float:
        """Code -> lo + c·q (signal units), :func:`code_value` with q made once."""
        return self.lo + raw * self._q

    def check(self) -> None:
        self._require(1 <= self.bits <= 32, f"bits must be in 1..32, got {self.bits}")
        self._require(math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi,
                      f"range must be finite with lo < hi, got lo = {self.lo}, hi = {self.hi}")
        self._top = (1 << self.bits) - 1  # top code, and q = (hi − lo)/top as quantize_code makes them
        self._q = (self.hi - self.lo) / self._top


@register_instrument("adc")
@dataclass
class Adc(_Converter):
    """A sensor's analogue front end and converter: y = Q(x + σ n), n ~ N(0, 1) per sample.

    ``Q`` is :func:`quantize` on [lo, hi] with ``bits`` bits. For the tank level (models.md
    B.5): 12 bits [proposed] on 0–10 gal (the fill tank's capacity [seed]), σ = 0.01 gal
    [proposed].

    Parameters
    ----------
    bits : int
        Resolution.
    lo, hi : float
        Input range in the signal's units; outside it the converter saturates.
    noise_sigma : float
        Standard deviation of the electrical noise added before conversion (signal units).
    """

    noise_sigma: float = 0.0

    def check(self) -> None:
        super().check()
        self._require(self.noise_sigma >= 0, f"noise_sigma must be >= 0, got {self.noise_sigma}")

    def reset(self, rng) -> None:
        self._normal = NormalStream(rng)

    def read(self, value: float, t: float) -> int:
        """The code of x + σn (the rig's side)."""
        if self.noise_sigma:
            value = value + self.noise_sigma * self._normal()
        return self.code(value, t)


@register_instrument("dac")
@dataclass
class Dac(_Converter):
    """The command's converter: u_out = Q(u) on [lo, hi] with ``bits`` bits (saturates at the ends)."""

    bits: int = 12
    lo: float = -10.0
    hi: float = 10.0

    #: The command's code (the controller's side when the DAC opens the actuator chain).
    read = _Converter.code

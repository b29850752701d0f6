"""From the bench's sensor values to the state x = (x1, x2, x3, x4) of [P97] model (3).

Ideal conditions hand the controller all four signals; implementation conditions give only
the two encoder angles, and the missing rates are first-order backward differences at the
controller's own period, as [P97] did (models.md A.1)::

    x2[k] = (x1[k] - x1[k-1]) / Ts

``pend_angle`` arrives continuous (not wrapped); x1 is wrapped to (-pi, pi].
"""

from __future__ import annotations

import math
from collections.abc import Mapping

TWO_PI = 2.0 * math.pi


def wrap_angle(angle_rad: float) -> float:
    """The angle wrapped to (-pi, pi] (x1 of [P97], 0 upright; models.md A.3)."""
    wrapped = math.fmod(angle_rad + math.pi, TWO_PI)
    if wrapped <= 0.0:
        wrapped += TWO_PI
    return wrapped - math.pi


class BackwardDifference:
    """Rate of a sampled angle by the first-order backward difference (models.md A.1).

    rate[k] = (angle[k] - angle[j]) / ((k - j) Ts), with j the last tick that had a valid
    sample; the first sample (and the first after :meth:`reset`) gives rate 0. A tick whose
    sample is not finite is not stored, so the estimate recovers when samples are valid again.
    """

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.reset()

    def reset(self) -> None:
        self._last_angle: float | None = None
        self._last_tick = 0

    def rate(self, k: int, angle_rad: float) -> float:
        """The rate (rad/s) at tick ``k`` from this sample and the last valid one."""
        if not math.isfinite(angle_rad):
            raise ValueError(f"backward difference: angle sample at tick {k} is {angle_rad!r}")
        last, last_k = self._last_angle, self._last_tick
        self._last_angle, self._last_tick = angle_rad, k
        if last is None or k <= last_k:
            return 0.0
        return (angle_rad - last) / ((k - last_k) * self.period_s)


class PendulumStateEstimator:
    """The state (x1, x2, x3, x4) from ``pend_angle``, ``base_angle`` and, when present,
    ``pend_rate``, ``base_rate`` (docs/architecture.md, sensors per condition)."""

    def __init__(self, period_s: float) -> None:
        self._pend = BackwardDifference(period_s)
        self._base = BackwardDifference(period_s)

    def state(self, k: int, sensors: Mapping[str, float]) -> tuple[float, float, float, float]:
        """x1 (wrapped, rad), x2 (rad/s), x3 (rad), x4 (rad/s) at tick ``k``.

        Raises
        ------
        KeyError
            If ``pend_angle`` or ``base_angle`` is missing (names the sensor).
        """
        try:  # the two look-ups written out: a helper's call each was ~0.15 us of a tick
            pend_angle_rad, base_angle_rad = sensors["pend_angle"], sensors["base_angle"]
        except KeyError as missing:
            raise KeyError(f"rotary pendulum controller needs sensor {missing.args[0]!r} "
                           f"(got {sorted(sensors)})") from None
        pend_diff = self._pend.rate(k, pend_angle_rad)
        base_diff = self._base.rate(k, base_angle_rad)
        x2 = sensors.get("pend_rate", pend_diff)
        x4 = sensors.get("base_rate", base_diff)
        return wrap_angle(pend_angle_rad), x2, base_angle_rad, x4


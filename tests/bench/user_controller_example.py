"""A controller written outside the package, as a user would (docs/user_models.md).

A PD law on the measured output with a backward-difference rate; it knows nothing of the
bench beyond the Controller base class.
"""

from __future__ import annotations

from dataclasses import dataclass

from afc_hil.controllers.base import Controller


@dataclass(frozen=True)
class PdParams:
    kp: float = 400.0   # N/rad
    kd: float = 150.0   # N·s/rad
    sign: float = 1.0   # +1: a positive input raises the output
    sensor: str = "theta"


class UserPd(Controller):
    """u = sign·(kp·e + kd·ė), e = y_r − y, ė by backward difference at the controller period."""

    plant = ""  # any plant
    Params = PdParams

    def reset(self) -> None:
        self._prev_e: float | None = None
        self._rate = 0.0

    def compute(self, k, t, sensors, reference):
        e = reference.value - sensors[self.params.sensor]
        self._rate = 0.0 if self._prev_e is None else (e - self._prev_e) / self.period
        self._prev_e = e
        return self.params.sign * (self.params.kp * e + self.params.kd * self._rate)

    def diagnostics(self):
        return {"error_rate": self._rate}

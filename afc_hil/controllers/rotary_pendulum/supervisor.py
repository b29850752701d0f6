"""The supervisor in front of every pendulum design: swing-up, then catch and balance.

[P97] (models.md A.3): "The balancing controller begins to act when |x1| < theta_sw rad; at
the same time, the swing-up controller is shut down." Mode ``"swing_up"`` runs the swing-up
law until the wrapped |x1| < theta_sw, then mode ``"balance"`` runs the design's balancing
law for the rest of the run (as in the paper, there is no return to swing-up). ``phase``
keeps the supervisor's state while ``mode`` shows ``"safe"`` on a tick with an invalid
measurement (the base class's guard); the phase resumes when measurements are valid.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field

from ..base import ConfigError, Controller, Reference
from .measurement import PendulumStateEstimator
from .prior import PendulumPrior
from .swing_up import SwingUpParams, swing_up_voltage

State = tuple[float, float, float, float]


@dataclass(frozen=True)
class SupervisorParams:
    """What every pendulum design shares (models.md A.2-A.4).

    Parameters
    ----------
    theta_sw_rad : float
        Catch angle theta_sw, rad. 0.3 [proposed].
    start_in_balance : bool
        Start in mode "balance" (for runs from near upright); default False.
    swing_up : SwingUpParams
        The swing-up law and its gains.
    """

    theta_sw_rad: float = 0.3  # [proposed]
    start_in_balance: bool = False
    swing_up: SwingUpParams = field(default_factory=SwingUpParams)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.theta_sw_rad) and 0.0 < self.theta_sw_rad < math.pi / 2):
            raise ConfigError(f"supervisor.theta_sw_rad must be in (0, pi/2) rad, got {self.theta_sw_rad!r}")


class PendulumController(Controller):
    """Base of the rotary-pendulum designs: state estimation, swing-up, catch.

    A subclass's ``Params`` has the fields ``prior`` (:class:`PendulumPrior`) and
    ``supervisor`` (:class:`SupervisorParams`), and it implements :meth:`reset_law`,
    :meth:`balance` and :meth:`law_diagnostics`.
    """

    plant = "RotaryPendulum"
    safe_output = 0.0

    def reset(self) -> None:
        self.prior: PendulumPrior = self.params.prior
        self._estimator = PendulumStateEstimator(self.period)
        self.phase = "balance" if self.params.supervisor.start_in_balance else "swing_up"
        self.mode = self.phase
        self.state: State = (math.pi, 0.0, 0.0, 0.0)
        self.caught_at_s = math.nan
        self.reset_law()

    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        x = self._estimator.state(k, sensors)
        self.state = x
        if self.phase == "swing_up" and abs(x[0]) < self.params.supervisor.theta_sw_rad:
            self.phase = "balance"
            self.caught_at_s = t
        self.mode = self.phase
        if self.phase == "balance":
            return self.balance(x)
        return swing_up_voltage(self.params.supervisor.swing_up, self.prior, x)

    def diagnostics(self) -> dict[str, float]:
        """The supervisor's phase, the measurement flag and the state, then the law's own."""
        x1, x2, x3, x4 = self.state
        return {"balancing": 1.0 if self.phase == "balance" else 0.0,
                "invalid_measurement": float(self.invalid_measurement),
                "x1": x1, "x2": x2, "x3": x3, "x4": x4, **self.law_diagnostics()}

    @abstractmethod
    def reset_law(self) -> None:
        """Forget the balancing law's state (adaptive parameters to their initial values)."""

    @abstractmethod
    def balance(self, x: State) -> float:
        """The balancing law's input (V) at state x; adaptive laws integrate here, once."""

    @abstractmethod
    def law_diagnostics(self) -> dict[str, float]:
        """The balancing law's diagnostics (same keys every tick, in every mode)."""

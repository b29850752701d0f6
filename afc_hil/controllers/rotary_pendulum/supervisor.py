"""The supervisor in front of every pendulum design: swing-up, then catch and balance.

[P97] (models.md A.3): "The balancing controller begins to act when |x1| < theta_sw rad; at
the same time, the swing-up controller is shut down." Mode ``"swing_up"`` runs the swing-up
law until the catch gate opens: the wrapped |x1| < theta_sw and, as a lab would hand over
(issue 10), the base nearly at rest (|x4| < catch_base_rate) and the pendulum not too fast
(|x2| < catch_pend_rate) and coming up (x1 x2 <= 0: a pendulum leaving upright is not caught);
then mode ``"balance"`` runs the design's balancing law for the rest
of the run (as in the paper, there is no return to swing-up). With ``base_from_catch`` the
balancing law sees the base angle from where it was at the catch (x3 - x3(catch)): the swing-up
turns the base by several radians and a lab hands over the base where it is, not where it started. ``phase``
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
    catch_base_rate_rad_s : float
        The catch gate's bound on |x4|, rad/s. 3.0 [proposed]: the base nearly at rest (before
        issue 10 there was no bound, and the base turned at up to 7.4 rad/s at the catch; with
        1.5 or 2.5 the light pendulums, 0.02-0.04 kg, went over the top again and again with the
        base at 2.5-3.5 rad/s and were not caught within 10 s).
        ``inf`` restores [P97]'s angle-only catch.
    catch_pend_rate_rad_s : float
        The catch gate's bound on |x2|, rad/s. 4.0 [proposed]: above the 2.4 rad/s that the
        energy law's E = 0 gives at |x1| = theta_sw, below a pendulum flung through upright.
    base_from_catch : bool
        The balancing law's x3 is measured from the base angle at the catch. True [proposed]
        (before issue 10 False: an LQR caught with the base 4-6 rad from its start drove the
        input to the limit to bring it back and lost the pendulum).
    start_in_balance : bool
        Start in mode "balance" (for runs from near upright); default False.
    swing_up : SwingUpParams
        The swing-up law and its gains.
    """

    theta_sw_rad: float = 0.3  # [proposed]
    catch_base_rate_rad_s: float = 3.0  # [proposed]
    catch_pend_rate_rad_s: float = 4.0  # [proposed]
    base_from_catch: bool = True  # [proposed]
    start_in_balance: bool = False
    swing_up: SwingUpParams = field(default_factory=SwingUpParams)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.theta_sw_rad) and 0.0 < self.theta_sw_rad < math.pi / 2):
            raise ConfigError(f"supervisor.theta_sw_rad must be in (0, pi/2) rad, got {self.theta_sw_rad!r}")
        for name in ("catch_base_rate_rad_s", "catch_pend_rate_rad_s"):
            value = getattr(self, name)
            if math.isnan(value) or value <= 0:
                raise ConfigError(f"supervisor.{name} must be a number > 0 (inf: no bound), got {value!r}")

    def catch_gate(self, x: State) -> bool:
        """Hand over to the balancing law: |x1| < theta_sw, |x4| < catch_base_rate, |x2| <
        catch_pend_rate and, unless the base rate is unbounded ([P97]'s angle-only catch), x1 x2 <= 0."""
        if math.isinf(self.catch_base_rate_rad_s):
            return abs(x[0]) < self.theta_sw_rad and abs(x[1]) < self.catch_pend_rate_rad_s
        return (abs(x[0]) < self.theta_sw_rad and abs(x[3]) < self.catch_base_rate_rad_s
                and abs(x[1]) < self.catch_pend_rate_rad_s and x[0] * x[1] <= 0.0)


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
        self._base_at_catch = 0.0
        self.reset_law()

    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        x = self._estimator.state(k, sensors)
        supervisor = self.params.supervisor
        if self.phase == "swing_up" and supervisor.catch_gate(x):
            self.phase = "balance"
            self.caught_at_s = t
            self._base_at_catch = x[2] if supervisor.base_from_catch else 0.0
        self.mode = self.phase
        if self.phase == "balance":
            x = (x[0], x[1], x[2] - self._base_at_catch, x[3])
            self.state = x
            return self.balance(x)
        self.state = x
        return swing_up_voltage(supervisor.swing_up, self.prior, x)

    def diagnostics(self) -> dict[str, float]:
        """The supervisor's phase, the measurement flag and the state, then the law's own."""
        x1, x2, x3, x4 = self.state
        return {"balancing": 1.0 if self.phase == "balance" else 0.0,
                "invalid_measurement": float(self.invalid_measurement),
                "x1": x1, "x2": x2, "x3": x3, "x4": x4, **self.law_diagnostics()}

    def diagnostics_row(self) -> tuple[float, ...]:
        """:meth:`diagnostics`' values in its keys' order, without the dicts (the master's row)."""
        x1, x2, x3, x4 = self.state
        return (1.0 if self.phase == "balance" else 0.0, float(self._invalid), x1, x2, x3, x4,
                *self.law_diagnostics_row())

    def law_diagnostics_row(self) -> tuple[float, ...]:
        """:meth:`law_diagnostics`' values in its keys' order; a law whose dict is made anew
        every tick may give them directly."""
        return tuple(self.law_diagnostics().values())

    @abstractmethod
    def reset_law(self) -> None:
        """Forget the balancing law's state (adaptive parameters to their initial values)."""

    @abstractmethod
    def balance(self, x: State) -> float:
        """The balancing law's input (V) at state x; adaptive laws integrate here, once."""

    @abstractmethod
    def law_diagnostics(self) -> dict[str, float]:
        """The balancing law's diagnostics (same keys every tick, in every mode)."""

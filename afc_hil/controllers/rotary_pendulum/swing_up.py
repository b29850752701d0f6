"""Swing-up laws that bring the pendulum from hanging to the catch region (models.md A.4).

Three laws are registered in ``SWING_UP_LAWS``, chosen by name in :class:`SwingUpParams`:

``"paper"``
    [P97]'s "simple energy pumping" as reconstructed in models.md A.4: a proportional law on
    the error between +-Gamma and the base angle, switched by the sign of x2.
``"energy"``
    An energy-regulating law (Astrom-Furuta type) on the prior's pendulum energy. The
    paper's law, with its proposed gains, does not reach upright on the rig or on the
    default model (3) within 6 s (docs/controllers/rotary_pendulum_common.md gives the
    measurements); this one does, and it arrives with a small pendulum rate, but the base
    arrives at whatever rate the pumping left it (-7.4 to +6.3 rad/s over tip loads 0-0.2 kg).
``"energy_base"`` (default)
    The energy law plus a base term (a PD on the base angle and rate) that brings the base
    to rest while the energy is pumped, so that the pendulum arrives near upright with the
    base nearly at rest and the supervisor's catch gate (base rate) is met.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from afc_hil.registry import Registry

from .prior import PendulumPrior
from ..base import ConfigError

SwingUpLaw = Callable[["SwingUpParams", PendulumPrior, tuple[float, float, float, float]], float]

#: Swing-up laws by name: ``(params, prior, x) -> u`` (V).
SWING_UP_LAWS: Registry[SwingUpLaw] = Registry("swing-up law")


@dataclass(frozen=True)
class SwingUpParams:
    """Parameters of the swing-up (models.md A.4).

    Parameters
    ----------
    law : str
        ``"energy_base"`` (default), ``"energy"`` or ``"paper"``.
    k_s : float
        Gain of the paper's law, V/rad. 0.75 [seed].
    gamma_rad : float
        Maximum swing angle Gamma of the paper's law, rad. 1.25 [proposed, in the seed's
        range 1.1-1.4].
    k_energy : float
        Gain of the energy law, V per (rad/s)^2. 1.0 [proposed, retuned: the paper's law
        does not catch on the rig; see rotary_pendulum_common.md].
    energy_ref : float
        Target energy per unit inertia, (rad/s)^2; 0 is the upright at rest. 0.0 [proposed].
    u_max_v : float
        Limit of the swing-up voltage, V. 1.5 [proposed, retuned: a gentle pump that
        catches with |x2| < 2.5 rad/s; 3-4 V flips the pendulum up in one swing too fast].
    k_base_rate : float
        Base-rate gain k_w of ``"energy_base"``, V·s/rad. 0.4 [proposed: the smallest of 0.1,
        0.25, 0.4 that let the catch gate open over tip loads 0-0.18 kg].
    k_base_angle : float
        Base-angle gain k_q of ``"energy_base"``, V/rad. 0.0 [proposed: with 0.05-0.5 the pump
        lost the budget to the base and came up late or not at all; the supervisor measures the
        balancing law's base angle from the catch instead].
    u_max_energy_base_v : float
        Limit of ``"energy_base"``'s voltage, V. 2.0 [proposed: the base term shares the pump's
        budget; 1.5 V came up late, 2.5-3 V flung the light pendulum over the top].
    """

    law: str = "energy_base"
    k_s: float = 0.75  # [seed]
    gamma_rad: float = 1.25  # [proposed]
    k_energy: float = 1.0  # [proposed, retuned: the paper's law does not catch on the rig]
    energy_ref: float = 0.0  # [proposed]
    u_max_v: float = 1.5  # [proposed, retuned: gentle catch]
    k_base_rate: float = 0.4  # [proposed]
    k_base_angle: float = 0.0  # [proposed]
    u_max_energy_base_v: float = 2.0  # [proposed]

    def __post_init__(self) -> None:
        if self.law not in SWING_UP_LAWS:
            raise ConfigError(f"swing_up.law {self.law!r} is unknown (known: {', '.join(SWING_UP_LAWS)})")
        for name in ("k_s", "gamma_rad", "k_energy", "u_max_v", "u_max_energy_base_v"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"swing_up.{name} must be a finite number > 0, got {value!r}")
        for name in ("k_base_rate", "k_base_angle"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"swing_up.{name} must be a finite number >= 0, got {value!r}")
        if not math.isfinite(self.energy_ref):
            raise ConfigError(f"swing_up.energy_ref must be finite, got {self.energy_ref!r}")


def swing_up_voltage(params: SwingUpParams, prior: PendulumPrior, x: tuple[float, float, float, float]) -> float:
    """The swing-up input u_s (V) of the law named in ``params``."""
    return SWING_UP_LAWS.get(params.law)(params, prior, x)


@SWING_UP_LAWS.register("paper")
def paper_swing_up(params: SwingUpParams, prior: PendulumPrior, x: tuple[float, float, float, float]) -> float:
    """[P97]'s swing-up as reconstructed in models.md A.4::

        u_s = k_s (Gamma - x3)   if x2 >= 0
        u_s = k_s (-Gamma - x3)  otherwise

    (no clip: u_max_v belongs to the energy law).
    """
    _, x2, x3, _ = x
    target_rad = params.gamma_rad if x2 >= 0.0 else -params.gamma_rad
    return params.k_s * (target_rad - x3)


@SWING_UP_LAWS.register("energy")
def energy_swing_up(params: SwingUpParams, prior: PendulumPrior, x: tuple[float, float, float, float]) -> float:
    """Energy-regulating swing-up on the prior's pendulum energy (models.md A.4, retuned)::

        E   = x2^2 / 2 + a2 (cos x1 - 1)          (per unit inertia; 0 upright at rest)
        u_s = sat( k_E (E - E_ref) sgn(x2 cos x1) )

    In model (3) the input enters the pendulum as -s(x1) a4 u with s(x1) = sgn(cos x1), so
    dE/dt = -a1 x2^2 + s(x1) x2 (a3 x4 - a4 u), and this u gives the input's share
    -a4 k_E |x2| (E - E_ref) >= 0 while E < E_ref (friction and the x4 term aside).
    sgn(0) is taken as +1 so that the law leaves rest.
    """
    x1, x2, _, _ = x
    energy = 0.5 * x2 * x2 + prior.a2 * (math.cos(x1) - 1.0)
    direction = 1.0 if x2 * math.cos(x1) >= 0.0 else -1.0
    return _clip(params.k_energy * (energy - params.energy_ref) * direction, params.u_max_v)


@SWING_UP_LAWS.register("energy_base")
def energy_base_swing_up(params: SwingUpParams, prior: PendulumPrior, x: tuple[float, float, float, float]) -> float:
    """The energy law with the base brought to rest (issue 10: a hand-over a lab would use)::

        u_s = sat_{±u_max_energy_base}( k_E (E - E_ref) sgn(x2 cos x1) - k_q x3 - k_w x4 )

    with E as in :func:`energy_swing_up`. In model (3) the base obeys x4' = -b1 x4 + b2 u, so the
    term -k_q x3 - k_w x4 is a PD that returns the base to its start and damps its rate (closed
    base loop s^2 + (b1 + b2 k_w) s + b2 k_q); the energy term keeps pumping while E < E_ref.
    """
    _, _, x3, x4 = x
    pump = params.k_energy * _energy_error(prior, x) * _pump_direction(x)
    return _clip(pump - params.k_base_angle * x3 - params.k_base_rate * x4, params.u_max_energy_base_v)


def _energy_error(prior: PendulumPrior, x: tuple[float, float, float, float]) -> float:
    """E = x2^2/2 + a2 (cos x1 - 1): the prior's pendulum energy per unit inertia (0 upright at rest)."""
    return 0.5 * x[1] * x[1] + prior.a2 * (math.cos(x[0]) - 1.0)


def _pump_direction(x: tuple[float, float, float, float]) -> float:
    """sgn(x2 cos x1), with sgn(0) := +1 so that the law leaves rest."""
    return 1.0 if x[1] * math.cos(x[0]) >= 0.0 else -1.0


def _clip(u: float, limit: float) -> float:
    return max(-limit, min(limit, u))

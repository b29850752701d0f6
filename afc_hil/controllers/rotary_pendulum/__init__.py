"""Rotary-pendulum control laws of [P97] Sec. II, each behind the swing-up supervisor.

Importing this package registers: ``rip_lqr``, ``rip_fl``, ``rip_afl``, ``rip_iafc``,
``rip_iafc_known``, ``rip_dafc_fl``, ``rip_dafc_lqr``.
"""

from . import afl, dafc, fl, iafc, lqr  # noqa: F401  (importing registers the laws)
from .prior import PendulumPrior
from .supervisor import PendulumController, SupervisorParams
from .swing_up import SWING_UP_LAWS, SwingUpParams

__all__ = ["PendulumController", "PendulumPrior", "SWING_UP_LAWS", "SupervisorParams", "SwingUpParams"]

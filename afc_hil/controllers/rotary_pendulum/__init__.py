"""Rotary-pendulum control laws of [P97] Sec. II, each behind the swing-up supervisor.

Importing this package registers: ``rip_lqr``, ``rip_fl``, ``rip_afl``, ``rip_iafc``,
``rip_iafc_known``, ``rip_dafc_fl``, ``rip_dafc_lqr``.
"""

from importlib import import_module

from .prior import PendulumPrior
from .supervisor import PendulumController, SupervisorParams
from .swing_up import SWING_UP_LAWS, SwingUpParams

_LAWS = ("lqr", "fl", "afl", "iafc", "dafc")

for _name in _LAWS:
    try:
        import_module(f"{__name__}.{_name}")
    except ModuleNotFoundError as exc:  # a law not written yet
        if exc.name != f"{__name__}.{_name}":
            raise

__all__ = ["PendulumController", "PendulumPrior", "SWING_UP_LAWS", "SupervisorParams", "SwingUpParams"]

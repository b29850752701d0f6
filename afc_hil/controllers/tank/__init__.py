"""Tank controllers of [P97] Sec. III: ``tank_fl`` and ``tank_iafc`` (registered on import)."""

from .fl import TankFeedbackLinearizing, TankFLParams, invert_pumps
from .iafc import TankIAFCParams, TankIndirectAdaptiveFuzzy
from .prior import TankPrior

__all__ = [
    "TankFLParams",
    "TankFeedbackLinearizing",
    "TankIAFCParams",
    "TankIndirectAdaptiveFuzzy",
    "TankPrior",
    "invert_pumps",
]

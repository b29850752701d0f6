"""Ball-and-beam controllers of [P97] Sec. IV: ``ballbeam_fuzzy`` and ``ballbeam_dafc``."""

from .dafc import BallBeamDAFC, BallBeamDAFCParams
from .derivative import WindowedDifference
from .fuzzy_controller import BallBeamFuzzy, BallBeamFuzzyParams
from .rule_base import BallBeamRuleBase

__all__ = [
    "BallBeamDAFC",
    "BallBeamDAFCParams",
    "BallBeamFuzzy",
    "BallBeamFuzzyParams",
    "BallBeamRuleBase",
    "WindowedDifference",
]

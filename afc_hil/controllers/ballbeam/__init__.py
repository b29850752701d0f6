"""Ball-and-beam controllers of [P97] Sec. IV: ``ballbeam_fuzzy`` and ``ballbeam_dafc``."""

from .rule_base import BallBeamRuleBase

__all__ = ["BallBeamRuleBase"]

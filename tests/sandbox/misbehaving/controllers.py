"""User controllers that end or stall the run: ``sys.exit`` in compute, a tick that sleeps.

Which misbehaviour, and from which tick, comes from the parameters, so one class serves each test.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

from afc_hil.controllers.base import Controller


@dataclass(frozen=True)
class MisbehaviourParams:
    sensor: str = "y"
    at_tick: int = 3          # the first tick that misbehaves
    exit_code: int = -1       # >= 0: sys.exit(exit_code) in compute
    sleep_s: float = 0.0      # > 0: sleep this long in compute


class Misbehaving(Controller):
    """u = −y, until tick ``at_tick``: then ``sys.exit`` or a long sleep."""

    plant = ""
    Params = MisbehaviourParams

    def reset(self) -> None:
        """Nothing to forget."""

    def compute(self, k, t, sensors, reference):
        if k >= self.params.at_tick:
            if self.params.exit_code >= 0:
                sys.exit(self.params.exit_code)
            if self.params.sleep_s > 0:
                time.sleep(self.params.sleep_s)
        return -sensors[self.params.sensor]

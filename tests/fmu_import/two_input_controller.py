"""A user's controller for a plant with two inputs (force, torque): it returns both commands,
as a mapping by input name (``as_tuple``: as a tuple in the plant's input order)."""

from __future__ import annotations

from dataclasses import dataclass

from afc_hil.controllers.base import Controller


@dataclass(frozen=True)
class TwoInputParams:
    kp: float = 1.5     # force per unit of position error
    kd: float = 0.8     # torque per unit of velocity
    as_tuple: bool = False


class TwoInputFeedback(Controller):
    """force = kp·(r − pos), torque = −kd·vel + 0.1·t."""

    Params = TwoInputParams

    def reset(self) -> None:
        pass

    def compute(self, k, t, sensors, reference):
        force = self.params.kp * (reference.value - sensors["pos"])
        torque = -self.params.kd * sensors["vel"] + 0.1 * t
        return (force, torque) if self.params.as_tuple else {"torque": torque, "force": force}

    def update(self, k, t, sensors, reference):
        # Controller.update checks one finite number; two commands are checked here
        # (until the base class takes several, see docs/user_models.md).
        return self.compute(k, t, sensors, reference)

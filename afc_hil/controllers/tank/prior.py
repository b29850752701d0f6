"""What the tank controllers know of the plant: their prior model (models.md B.2).

These are the controller's own numbers, separate from the plant's true parameters (the
plant may differ: the rig is ≈5 % off the model, models.md B.5). The defaults are the
model values of models.md B.2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from afc_hil.controllers.base import ConfigError


@dataclass(frozen=True)
class TankPrior:
    """The prior model of the fill tank, eqs. (24)–(25) of [P97].

    Attributes
    ----------
    delta1 : float
        Dead zone of the dc fill pump P1 (V).           [proposed] (models.md B.2)
    k1 : float
        Gain of P1 (gal/(s·V)).                        [proposed] (models.md B.2)
    delta3 : float
        Dead zone of the disturbance pump P3 (V).       [proposed] (models.md B.2)
    k3 : float
        Gain of P3 (gal/(s·V)).                        [proposed] (models.md B.2)
    u3_offset, u3_gain : float
        u3 = u3_offset + u3_gain·V (V, V/gal).          [inferred: strong] (models.md B.2)
    u_min, u_max : float
        Range of the control voltage (V).               [seed] "−8.5 to +10.0 V" (models.md B.1)
    """

    delta1: float = 2.0  # [proposed] (models.md B.2)
    k1: float = 0.012  # [proposed] (models.md B.2)
    delta3: float = 3.0  # [proposed] (models.md B.2)
    k3: float = 0.006  # [proposed] (models.md B.2)
    u3_offset: float = 5.0  # [inferred: strong] (models.md B.2)
    u3_gain: float = 0.4  # [inferred: strong] (models.md B.2)
    u_min: float = -8.5  # [seed] (models.md B.1)
    u_max: float = 10.0  # [seed] (models.md B.1)

    def __post_init__(self) -> None:
        for f in fields(self):
            if not math.isfinite(getattr(self, f.name)):
                raise ConfigError(f"tank prior: {f.name} must be finite, got {getattr(self, f.name)}")
        if not self.k1 > 0:
            raise ConfigError(f"tank prior: k1 must be > 0 gal/(s·V), got {self.k1}")
        if self.k3 < 0:
            raise ConfigError(f"tank prior: k3 must be >= 0 gal/(s·V), got {self.k3}")
        if not self.u_min < 0 < self.delta1 < self.u_max:
            raise ConfigError(
                f"tank prior: need u_min < 0 < delta1 < u_max, got {self.u_min}, {self.delta1}, {self.u_max}"
            )

    def disturbance_flow(self, volume_gal: float) -> float:
        """d(V) = k3 (u3 − δ3) if u3 > δ3 else 0, u3 = 5 + 0.4 V (eq. (24), models.md B.2), gal/s."""
        u3_V = self.u3_offset + self.u3_gain * volume_gal
        return self.k3 * (u3_V - self.delta3) if u3_V > self.delta3 else 0.0

    def clip(self, u_V: float) -> float:
        """The control voltage clipped to [u_min, u_max]."""
        return min(max(u_V, self.u_min), self.u_max)

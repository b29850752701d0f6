"""The process-control tank of [P97] Sec. III, eqs. (24)-(25) (models.md B.1-B.2), in Python.

The twin of ``fmus/TankProcess/model.c``: the same functions with the same expressions in the
same order, so that both back ends agree to rounding.

State ``x = [V]``, the liquid volume in the fill tank (gal; time in s, as in the paper).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..plant import PlantError
from ..variables import plant_spec
from . import PYTHON_MODELS
from .base import PythonPlant

#: Volume of the full fill tank (gal); above it the tank overflows. [seed] (models.md B.1)
TANK_CAPACITY_GAL = 10.0
#: Voltage at which the dc pump P1 saturates (V), the top of u's range. [seed] range,
#: saturation form [inferred] (models.md B.2, eq. (25))
PUMP_SATURATION_V = 10.0


def pump_flow(u_V: float, delta1: float, k1: float, delta2: float, q2: float) -> float:
    """Combined flow of pumps P1 and P2, f(u) of eq. (25) of [P97] (models.md B.2).

    .. math::

        f(u) = \\begin{cases} k_1 (\\min(u, 10) - \\delta_1) & u > \\delta_1 \\\\
                              0 & -\\delta_2 \\le u \\le \\delta_1 \\\\
                              -q_2 & u < -\\delta_2 \\end{cases}

    Parameters
    ----------
    u_V : float
        Control voltage u (V).
    delta1, k1 : float
        Dead zone (V) and gain (gal/(s V)) of the dc fill pump P1.
    delta2, q2 : float
        Switching threshold (V) and outflow (gal/s) of the on/off ac drain pump P2.

    Returns
    -------
    float
        Net pump flow into the fill tank (gal/s).
    """
    if u_V > delta1:
        u_sat_V = u_V if u_V < PUMP_SATURATION_V else PUMP_SATURATION_V
        return k1 * (u_sat_V - delta1)
    if u_V < -delta2:
        return -q2
    return 0.0


def disturbance_flow(volume_gal: float, delta3: float, k3: float, u3_offset: float, u3_gain: float) -> float:
    """Outflow of the disturbance pump P3, d(V) of eq. (24) of [P97] (models.md B.2).

    .. math::

        d(V) = k_3 (u_3 - \\delta_3) \\text{ if } u_3 > \\delta_3 \\text{ else } 0,
        \\qquad u_3 = 5 + 0.4 V

    Parameters
    ----------
    volume_gal : float
        Volume V (gal).
    delta3, k3 : float
        Dead zone (V) and gain (gal/(s V)) of P3.
    u3_offset, u3_gain : float
        The affine map u3 = u3_offset + u3_gain V (V, V/gal).

    Returns
    -------
    float
        Outflow through P3 (gal/s), >= 0.
    """
    u3_V = u3_offset + u3_gain * volume_gal
    if u3_V > delta3:
        return k3 * (u3_V - delta3)
    return 0.0


def volume_rate(volume_gal: float, net_flow: float) -> float:
    """dV/dt = f(u) - d(V) - w of eq. (24), bounded by the tank's walls (models.md B.1).

    An empty tank (V <= 0) cannot be drained below empty: the outflows take no more than
    flows in, so a negative net flow gives dV/dt = 0. A full tank (V >= 10 gal) overflows:
    a positive net flow gives dV/dt = 0.
    """
    if volume_gal <= 0.0 and net_flow < 0.0:
        return 0.0
    if volume_gal >= TANK_CAPACITY_GAL and net_flow > 0.0:
        return 0.0
    return net_flow


@PYTHON_MODELS.register("TankProcess")
class TankProcess(PythonPlant):
    """Fill tank, eqs. (24)-(25) of [P97]: input ``voltage`` (V), output ``volume`` (gal).

    Parameters come from ``fmus/TankProcess/variables.toml`` (delta1, k1, delta2, q2,
    delta3, k3, leak, pump_degraded, u3_offset, u3_gain, volume_0, substep).
    """

    spec = plant_spec("TankProcess")

    def validate(self) -> None:
        """Refuse a dead zone of P1 at or above its saturation voltage (P1 could never fill)."""
        super().validate()
        if not self.p["delta1"] < PUMP_SATURATION_V:
            raise PlantError(
                f"TankProcess: parameter delta1 = {self.p['delta1']!r} V must be below the pump's "
                f"saturation voltage {PUMP_SATURATION_V} V"
            )

    def initialize(self) -> None:
        """x = [V(0)] from ``volume_0``."""
        self.x = [self.p["volume_0"]]

    def derivatives(self, t: float, x: Sequence[float]) -> list[float]:
        """[dV/dt] of eq. (24): f(u) - d(V) - w, d only while P3 runs (``pump_degraded``)."""
        p = self.p
        volume_gal = x[0]
        f_in = pump_flow(self.u, p["delta1"], p["k1"], p["delta2"], p["q2"])
        d_out = 0.0
        if p["pump_degraded"] == 1:
            d_out = disturbance_flow(volume_gal, p["delta3"], p["k3"], p["u3_offset"], p["u3_gain"])
        net_flow = f_in - d_out - p["leak"]
        return [volume_rate(volume_gal, net_flow)]

    def end_substep(self, t: float, h: float) -> None:
        """Keep V inside the tank: 0 <= V <= 10 gal (empty stays empty, full overflows)."""
        if self.x[0] < 0.0:
            self.x[0] = 0.0
        elif self.x[0] > TANK_CAPACITY_GAL:
            self.x[0] = TANK_CAPACITY_GAL

    def output_values(self) -> tuple[float]:
        """(volume,) in gal."""
        return (self.x[0],)

"""Parameters of the ``cartpole_dfls`` controller ([H13] Sec. 5, models.md D.3–D.6).

Bad values raise :class:`~afc_hil.controllers.base.ConfigError` (a ValueError) naming the
field. Every default carries its provenance tag: [seed] is Hamdy's printed value, [proposed] is
ours (models.md D.6–D.7). The ``fix*`` fields override single corrections of the chosen
``reading`` (see :mod:`.readings`); None keeps the reading's value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..base import ConfigError
from .readings import FIELD_NAMES, READINGS


def h13_input_gain(m_c: float, m: float, l: float, pole_angle_rad: float = 0.0) -> float:
    """The cart-pole's input gain g(x1) of [H13] (45) (models.md D.1), rad/(s²·N).

    g(x1) = [cos x1/(m_c + m)] / [l (4/3 − m cos² x1/(m_c + m))]; g(0) = 1/41 for
    (m_c, m, l) = (10, 1, 3) and 60/41 for the classic (1, 0.1, 0.5).
    """
    for name, value in (("m_c", m_c), ("m", m), ("l", l)):
        if not (value > 0 and math.isfinite(value)):
            raise ValueError(f"h13_input_gain: {name} must be finite and > 0, got {value!r}")
    cos_x1 = math.cos(pole_angle_rad)
    total_mass_kg = m_c + m
    return (cos_x1 / total_mass_kg) / (l * (4.0 / 3.0 - m * cos_x1**2 / total_mass_kg))


@dataclass(frozen=True)
class DflsParams:
    """Constants of Hamdy's observer-based DFLS controller.

    Attributes
    ----------
    reading : str
        "corrected" (models.md D.7's minimal correction set, the default) or "printed".
    k_c : tuple of float
        K_c = [k2, k1] on [e1, e2]: k1 = 4, k2 = 10 [seed, Step 1].
    k_o : tuple of float
        K0 = [k01, k02]: 40, 200 [seed, Step 1; "k2 = 200" read as k02, models.md D.3].
    q_diag : tuple of float
        Q = diag(10, 10) [seed, Step 2].
    rho : float
        Attenuation level ρ = 0.1 [seed, Step 2].
    lam : float
        λ = 0.01 [seed, Step 2].
    alpha : float
        DFLS pole α = 9 [seed, Step 5 "α1 = 9"; α2 is a MIMO leftover, D.5 #15].
    eta1, eta2 : float
        Adaptation gains η1 = η2 = 1 [seed, Step 5]; 0 freezes Y resp. θ_g.
    theta_g0 : float
        Every entry of θ_g(0): the prior's nominal g(0) = 1/41 of (10, 1, 3)
        [proposed, fixes #10; the printed 0 divides by zero]. Must be > 0.
    g_min_fraction : float
        Projection floor g_min = g_min_fraction · theta_g0 [proposed] (used when #10 is on).
    u_max_N : float
        The controller saturates its command at ±u_max_N and adapts with the saturated u:
        2000 N [proposed, D.6] for (10, 1, 3); 33.3 N for the classic plant (D.7).
    e_hat0 : tuple of float
        ê(0) = (0, 0) [proposed, D.6; not given in H13].
    fix2_u_set_range_N … fix26_theta_g_sign_from_proof
        Single corrections (models.md D.5 / D.7 numbers); None = as ``reading`` says.
    """

    reading: str = "corrected"
    k_c: tuple[float, ...] = (10.0, 4.0)  # [seed] k2 = 10, k1 = 4
    k_o: tuple[float, ...] = (40.0, 200.0)  # [seed] k01 = 40, k02 = 200
    q_diag: tuple[float, ...] = (10.0, 10.0)  # [seed] Q = diag{10, 10}
    rho: float = 0.1  # [seed]
    lam: float = 0.01  # [seed]
    alpha: float = 9.0  # [seed] α1 = 9
    eta1: float = 1.0  # [seed]
    eta2: float = 1.0  # [seed]
    theta_g0: float = 1.0 / 41.0  # [proposed, fixes #10] nominal g(0) of (10, 1, 3)
    g_min_fraction: float = 0.5  # [proposed]
    u_max_N: float = 2000.0  # [proposed] D.6
    e_hat0: tuple[float, ...] = (0.0, 0.0)  # [proposed] D.6
    fix2_u_set_range_N: float | None = None
    fix8_kc_in_control: bool | None = None
    fix9_brunovsky_observer: bool | None = None
    fix10_projection: bool | None = None
    fix11_ur_negative: bool | None = None
    fix13_riccati_P: bool | None = None
    fix16_h: float | None = None
    fix17_estimate_minus_true: bool | None = None
    fix25_observer_robust_terms: bool | None = None
    fix26_theta_g_sign_from_proof: bool | None = None

    def __post_init__(self) -> None:
        if self.reading not in READINGS:
            raise ConfigError(f"cartpole_dfls: reading must be one of {sorted(READINGS)}, got {self.reading!r}")
        for name in ("k_c", "k_o", "q_diag", "e_hat0"):
            _check_vector(name, getattr(self, name), length=2)
        for name in ("k_c", "k_o", "q_diag"):
            if not all(v > 0 for v in getattr(self, name)):
                raise ConfigError(f"cartpole_dfls: {name} must be > 0 element-wise, got {getattr(self, name)}")
        for name in ("rho", "lam", "alpha", "theta_g0", "u_max_N"):
            _check_positive(name, getattr(self, name), allow_inf=name == "u_max_N")
        for name in ("eta1", "eta2"):  # 0 switches the adaptation off (a comparison run)
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"cartpole_dfls: {name} must be a finite number >= 0, got {value!r}")
        if not (0.0 <= self.g_min_fraction < 1.0):
            raise ConfigError(f"cartpole_dfls: g_min_fraction must be in [0, 1), got {self.g_min_fraction!r}")
        self._check_fixes()

    def _check_fixes(self) -> None:
        for name in FIELD_NAMES:
            value = getattr(self, name)
            if value is None:
                continue
            if name in ("fix2_u_set_range_N", "fix16_h"):
                _check_positive(name, value, allow_inf=False)
            elif not isinstance(value, bool):
                raise ConfigError(f"cartpole_dfls: {name} must be true or false, got {value!r}")

    def overrides(self) -> dict[str, object]:
        """The ``fix*`` fields by name (None where the reading decides)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name in FIELD_NAMES}


def _check_vector(name: str, values: tuple, length: int) -> None:
    if len(values) != length or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
        raise ConfigError(f"cartpole_dfls: {name} must be {length} finite numbers, got {values!r}")


def _check_positive(name: str, value: object, allow_inf: bool) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0
    if not ok or (not allow_inf and not math.isfinite(value)):
        raise ConfigError(f"cartpole_dfls: {name} must be a finite number > 0, got {value!r}")

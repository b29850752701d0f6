"""Readings of [H13]: the printed one, and the corrected one of models.md D.7.

H13's law, as printed, has typos and sign errors (models.md D.5, inconsistencies #1–#24, and
D.7, #25–#26). Each one that changes the numbers is a field of :class:`Corrections`, named
after its number; the two complete readings are

* :data:`PRINTED`: everything as printed, except θ_g(0) (see the controller's ``theta_g0``),
  because the printed θ_g(0) = 0 gives ĝ = 0 and u = 1/0 at t = 0 (#10);
* :data:`CORRECTED`: models.md D.7's minimal correction set (P from (29) with +Q; θ_g(0) > 0
  with the projection θ_g ≥ g_min; u_r = −(1/λ)BᵀPê; the observer carrying
  B(−K_cᵀê + u_r + u_s); h = 0.1; identification error ŷ − y), on top of D.3's consistent
  reading of #2, #8 and #9. #26 stays as printed in both (D.7: the printed sign of (31)
  contradicts the proof but simulates better).

Inconsistencies that only rename or renumber (#1, #3–#7, #14, #15, #18–#24) have one reading
and no switch: five diagonal rules, p = 1, α = 9, one ρ.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..base import ConfigError


@dataclass(frozen=True)
class Corrections:
    """One value per correction of models.md D.5 / D.7 (the field's number is the row's).

    Attributes
    ----------
    fix2_u_set_range_N : float or None
        #2: range of the five u-sets of (47) (centres 0, ±r/2, ±r). Printed: π/6, the
        state sets' range. Corrected: None, meaning the controller's ``u_max_N`` [proposed].
    fix8_kc_in_control : bool
        #8: add −K_cᵀê to u (19). Printed: absent.
    fix9_brunovsky_observer : bool
        #9: the observer (25) uses the Brunovsky A0. Printed: the companion A (= A_c), so
        K_c acts twice.
    fix10_projection : bool
        #10: project θ_g ≥ g_min after every update. Printed: none.
    fix11_ur_negative : bool
        #11: u_r = −(1/λ)BᵀPê (27) for e = x − Y_d. Printed: +(1/λ)BᵀPê.
    fix13_riccati_P : bool
        #12–#13: P solves (29) with +Q (scipy). Printed: the P of Step 3.
    fix16_h : float
        #16: the identifier weight h in (30). Printed: 100 [seed]; corrected: 0.1
        [proposed, meets h ≤ 2αρ² = 0.18].
    fix17_estimate_minus_true : bool
        #17 / D.7: the identification error in (30) is ŷ − y (estimate minus true, the sign
        of (18)). Printed: ẽ1 = e1 − ê1 = y − ŷ (#17's measurable stand-in for ẽ).
    fix25_observer_robust_terms : bool
        #25: the observer carries B(u_r + u_s). Printed (25): it does not.
    fix26_theta_g_sign_from_proof : bool
        #26: (31) with "+", the sign (26) and the proof need. Printed "−", kept in both
        readings (D.7).
    """

    fix2_u_set_range_N: float | None
    fix8_kc_in_control: bool
    fix9_brunovsky_observer: bool
    fix10_projection: bool
    fix11_ur_negative: bool
    fix13_riccati_P: bool
    fix16_h: float
    fix17_estimate_minus_true: bool
    fix25_observer_robust_terms: bool
    fix26_theta_g_sign_from_proof: bool


#: [H13] as printed (models.md D.5, D.7).
PRINTED = Corrections(
    fix2_u_set_range_N=math.pi / 6,  # [seed] the Step 4 sets, applied to u as (47) prints
    fix8_kc_in_control=False,
    fix9_brunovsky_observer=False,
    fix10_projection=False,
    fix11_ur_negative=False,
    fix13_riccati_P=False,
    fix16_h=100.0,  # [seed] "h1 = 100"
    fix17_estimate_minus_true=False,
    fix25_observer_robust_terms=False,
    fix26_theta_g_sign_from_proof=False,
)

#: models.md D.7's minimal correction set on D.3's consistent reading.
CORRECTED = Corrections(
    fix2_u_set_range_N=None,  # [proposed] = u_max_N
    fix8_kc_in_control=True,
    fix9_brunovsky_observer=True,
    fix10_projection=True,  # [proposed, fixes #10]
    fix11_ur_negative=True,
    fix13_riccati_P=True,
    fix16_h=0.1,  # [proposed] h ≤ 2αρ² = 0.18 (D.5 #16, D.7)
    fix17_estimate_minus_true=True,  # [proposed] D.7
    fix25_observer_robust_terms=True,  # [proposed] D.7 #25
    fix26_theta_g_sign_from_proof=False,  # [seed] printed sign kept (D.7 #26)
)

#: The readings by the name the controller's ``reading`` parameter takes.
READINGS = {"corrected": CORRECTED, "printed": PRINTED}

FIELD_NAMES = tuple(f.name for f in dataclasses.fields(Corrections))


def resolve(reading: str, overrides: dict[str, object]) -> Corrections:
    """The reading named ``reading`` with the non-None ``overrides`` (field name → value).

    Raises
    ------
    ConfigError
        For an unknown reading or field name.
    """
    if reading not in READINGS:
        raise ConfigError(f"cartpole_dfls: unknown reading {reading!r} (known: {', '.join(READINGS)})")
    unknown = sorted(set(overrides) - set(FIELD_NAMES))
    if unknown:
        raise ConfigError(f"cartpole_dfls: unknown corrections {unknown}")
    chosen = {k: v for k, v in overrides.items() if v is not None}
    return dataclasses.replace(READINGS[reading], **chosen)

"""The findings behind every failed claim: what the paper says, why the bench disagrees, and the
targeted runs (labelled variants) that show it. docs/reproduction.md has the discussion; the
report renders these (:mod:`afc_hil.reproduction.why`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from afc_hil.reproduction.claims import BOLTS, IMPL, WATER


@dataclass(frozen=True)
class Probe:
    """A targeted experiment: one file's runs under variants (``""``: the bench's settings)."""

    experiment: str
    conditions: str
    disturbances: tuple[str, ...]
    variants: tuple[str, ...]
    columns: tuple[str, ...]


@dataclass(frozen=True)
class Finding:
    """Why a claim fails, and the targeted experiments that show it (docs/reproduction.md).

    ``substitute`` names an alternative verdict: the claim's rule evaluated with one run
    replaced by a variant's, ``(controller, variant)``.
    """

    claim: str
    paper: str
    why: str
    probes: tuple[Probe, ...]
    substitute: tuple[str, str] | None = None


def rig_volts_per_base_rate() -> float:
    """Steady input per unit base rate on the rig, from the variables table's defaults (V·s/rad).

    With the pendulum upright and the base turning at a constant ω, the motor torque
    (N K_t / R_m)(k_a u − N K_b ω) balances the viscous b0 ω (models.md A.12), so
    u = (b0 R_m / (N K_t) + N K_b) ω / k_a.
    """
    from plant_emulators.variables import plant_spec

    p = plant_spec("RotaryPendulum").parameter_defaults
    return (p["b0"] * p["R_m"] / (p["N"] * p["K_t"]) + p["N"] * p["K_b"]) / p["k_a"]


def _u_per_rate(m: Mapping[str, float]) -> float:
    rate = m.get("base_rate_final", math.nan)
    return m.get("mean_u_final", math.nan) / rate if rate and abs(rate) > 0.05 else math.nan


#: Columns computed from a run's metrics (name -> function of the metrics).
DERIVED_COLUMNS: Mapping[str, Callable[[Mapping[str, float]], float]] = {"u_per_base_rate": _u_per_rate}

_PEND = ("balanced", "saturated_fraction", "max_abs_u", "base_excursion_final", "mean_u", "time_to_first_saturation")
_RATE = ("balanced", "mean_u_final", "base_rate_final", "u_per_base_rate")
_BALL = ("overshoot_step1", "overshoot_step2", "settling_time_step1", "settling_time_step2", "steady_state_error",
         "iae", "input_total_variation")
_ND = ("nominal", BOLTS, WATER)

FINDINGS: tuple[Finding, ...] = (
    Finding("P97-1", "The LQR balances the nominal pendulum but fails with the bolts and with the water.",
            "The bench agrees with models.md A.11-A.12, not with [P97]: on the faithful rig a tip load lowers the "
            "input gain while the LQR's margin covers it, the slosh mode lies inside its bandwidth and the rattle's "
            "torque is small against the motor's; the LQR fails only at the sweeps' stronger disturbances, where the "
            "adaptive designs fail too (sweeps above). A.12's cheap conjectures, run as labelled alternatives, do not "
            "produce the paper's pattern either: a faster hand-tuned LQR saturates nominally first, a static tilt of "
            "the equilibrium only shifts the LQR's base, one sample of delay leaves the LQR balancing. Where the "
            "paper and the bench part is the model (a rig faithful to physics at plausible constants), not the "
            "LQR's implementation.",
            (Probe("p97_rip_lqr", IMPL, _ND, ("", "fast_q", "faster_q", "static_tilt", "delay_1"), _PEND),)),
    Finding("P97-2", "FL balances while the base keeps turning at a nearly constant rate, its input settles at a "
            "non-zero value, and in simulation (no input bound) it peaks at 6 V.",
            "On the rig a base turning steadily at ω with the pendulum upright needs u = (b0 R_m/(N K_t) + N K_b) ω / "
            "k_a = {c:.3g} V·s/rad × ω (back-EMF and viscous friction): the settled input is set by the base rate "
            "(column u_per_base_rate, measured, against {c:.3g}). With the retuned -6 poles the base turns at about "
            "1 rad/s, which needs a non-zero input below the 0.2 V threshold (ours, not the paper's). The 6 V peak: "
            "from the catch on the ideal FL input stays below 1 V with the -6 poles and grows with slower poles as the "
            "base speeds up; the catch angle hardly changes it (the swing-up brings the pendulum up slowly). A 6 V "
            "input would need a base near 6/{c:.3g} ≈ {w:.0f} rad/s. The constants (poles, catch, model) are lost "
            "from [P97]; the law is FL (4) as written; the bench's proposed constants give a smaller input.",
            (Probe("p97_rip_fl", "ideal", ("nominal",), ("", "poles_3", "poles_2", "catch_0.6", "catch_1.0"),
                   ("max_abs_u_balance",) + _RATE),
             Probe("p97_rip_fl", IMPL, ("nominal",), ("", "poles_3"), ("max_abs_u_balance", "mean_u") + _RATE))),
    Finding("P97-3", "AFL works nominally, and with the bolts its input reaches the 5 V limit within 6 s.",
            "AFL balances nominally, and with the default bolts its input reaches the limit at about 4.2 s under two "
            "of the three seeds (the paper's outcome), but under the third the same design with the same rattle "
            "strength keeps balance and never comes near the limit (rows below, one per seed). The bolts sweep "
            "shows, strength by strength, under how many seeds AFL keeps balance. The claim rests on one realization of a random "
            "rattle (the paper made one experiment per case); on the bench, at the proposed default strength, its "
            "outcome depends on the seed, so under the rule 'holds under every seed' it fails. The implementation "
            "is AFL (5)-(7) as written; what decides is the rattle's realization at a strength that is [proposed].",
            (Probe("p97_rip_afl", IMPL, _ND, ("",), _PEND),)),
    Finding("P97-4", "IAFC without plant knowledge (design 1) behaves like AFL: with the bolts its input hits the "
            "5 V limit.",
            "Design 1 starts its fuzzy systems at the prior (16) and design 2 adds the same prior as its known part "
            "(19)-(20): both start from the same α̂, β̂, and their projections keep them near it, so on the bench they "
            "behave alike (rip_iafc and rip_iafc_known rows of the RotaryPendulum table). With the prior the bench "
            "uses (the rig's linearization, A.12) neither reaches 5 V with the default bolts, with the lab or the "
            "simulation gains; the bolts sweep shows where each design first saturates. The paper's design 1 started "
            "from its own identified model, 'a relatively poor approximation': the identified-prior alternative "
            "(A.12's least-squares fit) tests that reading: its rows below show that it degrades both designs "
            "together (they stay alike on the bench: the base runs away even nominally, and the water is lost), so a "
            "poorer prior does not separate design 1 from design 2. The constants of the prior, not the implementation, decide this "
            "claim; the paper's contrast between the two designs is not reproduced.",
            (Probe("p97_rip_iafc", IMPL, _ND, ("", "simulation_gains", "identified_prior"), _PEND),
             Probe("p97_rip_iafc_known", IMPL, _ND, ("", "identified_prior"), _PEND))),
    Finding("P97-6", "DAFC with the FL known controller keeps balance with the bolts and the water, its input small "
            "around zero, the base still drifting.",
            "As for claim 2, a base that turns at ω needs {c:.3g} V·s/rad × ω of steady input on the rig, so an input "
            "'small around zero' (|mean u| < 0.2 V) and a drifting base are compatible only below ω ≈ {lim:.2g} "
            "rad/s. DAFC-FL keeps balance in every case; where its base turns faster than that its mean input "
            "exceeds 0.2 V, as the physics demands (u_per_base_rate against {c:.3g}). The rule's threshold, not the "
            "design, decides this part.",
            (Probe("p97_rip_dafc_fl", IMPL, _ND, ("",), ("mean_u",) + _RATE),)),
    Finding("P97-7", "DAFC initialized as the LQR is the only design that also rejects the bolts and the water with "
            "the base bounded.",
            "DAFC-LQR does everything the claim says; the LQR does it too (claim 1's finding), so 'the only design' "
            "fails. Under A.12's static-tilt alternative the LQR and DAFC-LQR keep balance and IAFC with knowledge "
            "fails; with one sample of delay the LQR keeps balance and DAFC-LQR loses it (A.11 saw the same): no "
            "alternative tried makes DAFC-LQR the only robust design.",
            (Probe("p97_rip_lqr", IMPL, _ND, ("", "static_tilt", "delay_1"), _PEND),
             Probe("p97_rip_dafc_lqr", IMPL, _ND, ("", "static_tilt", "delay_1"), _PEND),
             Probe("p97_rip_iafc_known", IMPL, _ND, ("", "static_tilt", "delay_1"), _PEND))),
    Finding("P97-9", "In implementation DAFC cuts settling time, overshoot and steady-state error compared with the "
            "fuzzy controller.",
            "Settling and steady error are cut; overshoot is not, as models.md C.7 found: the first step's overshoot "
            "arises in the first, saturated transient, before adaptation has acted, so DAFC with η_c = 1e-3 overshoots "
            "almost as much. The degradation itself comes from the levelling offset [proposed, C.7]: without it both "
            "controllers settle in about 1.2 s without overshoot. Faster adaptation (η_c = 3e-3) cuts the first "
            "overshoot enough for all three parts to hold (alternative verdict below), but settles the first step "
            "later than η_c = 1e-3 and varies its input more; η_c = 1e-2 overshoots the second step. The bench keeps "
            "the controller's default: retuning it to pass the claim would bend the bench to the paper. The constants (offset, η_c), not the implementation, decide it.",
            (Probe("p97_ballbeam_dafc", IMPL, ("nominal",), ("", "eta_c_3e-3", "eta_c_1e-2", "no_offset"), _BALL),
             Probe("p97_ballbeam_fuzzy", IMPL, ("nominal",), ("", "no_offset"), _BALL)),
            substitute=("ballbeam_dafc", "eta_c_3e-3")),
    Finding("H13", "Every signal stays bounded, the output tracks, and the state estimation errors converge.",
            "Bounded and tracking hold; the velocity estimate's error does not converge (models.md D.7: it stays at "
            "0.02-0.1 rad/s; only feeding (30) the unmeasurable true identification error makes it converge). The "
            "position estimate's error is below 0.01; the paper's h = 100 and adaptation switched off give about the "
            "same velocity error. The paper's convergence claim, not the implementation, fails (the 0.01 threshold "
            "is ours; the paper gives no number).",
            (Probe("h13_cartpole_dfls", "ideal", ("nominal",), ("", "h_100", "no_adaptation"),
                   ("estimation_error_e1", "estimation_error_e2", "max_abs_error_after_10s", "rms_error_after_10s")),)),
    Finding("H13-printed", "The same, with the equations as printed.",
            "As printed the law has no -K_cᵀê in (19), divides by ĝ = 0 at t = 0 unless θ_g(0) > 0, and its printed P "
            "does not solve (29) and makes the loop unstable (models.md D.5, D.7): the pole falls. The paper's "
            "printed equations are at fault.",
            (Probe("h13_cartpole_dfls", "ideal", ("nominal",), ("printed",),
                   ("all_finite", "max_abs_pole_angle", "max_abs_error_after_10s")),)),
)

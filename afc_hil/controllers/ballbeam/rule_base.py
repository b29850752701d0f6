"""The ball-and-beam rule base of [P97] Sec. IV-B with the retuned sets of models.md C.7.

Inputs e = r_d − y (photodiode units) and ė (units/s); output θ_r, the beam-angle
reference (rad). "Five triangular membership functions [on e]; for [ė] we use three, and we
make a standard choice for the rule base" [seed]. The standard choice (models.md C.5):
rule (i_e, i_ė) → output set clip(i_e + i_ė, −2, 2), i_e ∈ {−2..2}, i_ė ∈ {−1, 0, 1}.

Constants:

* e centres 0, ±4, ±8 units, outer sets saturating  [proposed, retuned: models.md C.7, the
  C.5 centres ±3, ±6 gave ζ ≈ 0.33 and 30 % overshoot]
* ė centres 0, ±4 units/s, outer sets saturating    [proposed, retuned: models.md C.7, the
  C.5 centres ±10 let ė spikes saturate the sets]
* output centres 0, ±0.04, ±0.08 rad of beam angle, symmetric triangles of half-width
  0.04 rad                                           [proposed: models.md C.5, C.7]
* output universe [−0.125, 0.125] rad, 1001 points (step 0.25 mrad, so every vertex of
  the output sets is a sample)                       [proposed: this module]
"""

from __future__ import annotations

from dataclasses import dataclass

from afc_hil.fuzzy import MamdaniRule, MamdaniSystem, TakagiSugeno, TriangularPartition


@dataclass(frozen=True)
class BallBeamRuleBase:
    """Sets and rule table of the ball-and-beam fuzzy controller (models.md C.5/C.7)."""

    error_centres_units: tuple[float, ...] = (-8.0, -4.0, 0.0, 4.0, 8.0)  # [proposed, retuned: C.7]
    error_rate_centres_units_s: tuple[float, ...] = (-4.0, 0.0, 4.0)  # [proposed, retuned: C.7]
    output_centres_rad: tuple[float, ...] = (-0.08, -0.04, 0.0, 0.04, 0.08)  # [proposed: C.5, C.7]
    universe_rad: tuple[float, float] = (-0.125, 0.125)  # [proposed: covers the output sets' feet ±0.12]
    n_points: int = 1001  # [proposed: the task's sampling of the output universe]
    #: The Mamdani defuzzification (afc_hil.fuzzy.mamdani.DEFUZZIFICATIONS): "centre_of_gravity"
    #: [proposed, issue 10: the seed names min premise, product implication and centroid; the
    #: centroid of the individual implied sets is its authors' textbook's, and DAFC starts from
    #: exactly it] or "centroid_of_max" (max aggregation, before issue 10).
    defuzzification: str = "centre_of_gravity"

    def premises(self) -> tuple[TriangularPartition, TriangularPartition]:
        """The e and ė partitions (triangles, outer sets saturating)."""
        return (
            TriangularPartition(self.error_centres_units, shoulders=True),
            TriangularPartition(self.error_rate_centres_units_s, shoulders=True),
        )

    def output_sets(self) -> TriangularPartition:
        """Equal symmetric output triangles (no shoulders: their outer feet are ±0.12 rad)."""
        return TriangularPartition(self.output_centres_rad, shoulders=False)

    def table(self) -> tuple[tuple[int, int, int], ...]:
        """(e set, ė set, output set) per rule, in grid order (ė varies fastest).

        Output set = clip(i_e + i_ė, −2, 2) shifted to 0-based indices (models.md C.5).
        """
        n_e, n_de, n_out = (len(self.error_centres_units), len(self.error_rate_centres_units_s),
                            len(self.output_centres_rad))
        mid_e, mid_de, mid_out = n_e // 2, n_de // 2, n_out // 2
        rows = []
        for je in range(n_e):
            for jde in range(n_de):
                k = min(max((je - mid_e) + (jde - mid_de), -mid_out), mid_out) + mid_out
                rows.append((je, jde, k))
        return tuple(rows)

    def mamdani(self) -> MamdaniSystem:
        """The Mamdani controller of [P97] Sec. IV-B (min premise, product, ``defuzzification``)."""
        rules = [MamdaniRule((je, jde), k) for je, jde, k in self.table()]
        return MamdaniSystem(self.premises(), self.output_sets(), rules, self.universe_rad, self.n_points,
                             self.defuzzification)

    def standard(self) -> TakagiSugeno:
        """The standard fuzzy system on the same rules (product premise, centre average)."""
        return TakagiSugeno.standard(self.premises(), [(je, jde) for je, jde, _ in self.table()])

    def initial_centres(self) -> tuple[float, ...]:
        """c_i(0): each rule's output centre, the DAFC's initial consequents (models.md C.6)."""
        return tuple(self.output_centres_rad[k] for _, _, k in self.table())

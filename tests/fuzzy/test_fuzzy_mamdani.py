"""Mamdani inference against scikit-fuzzy (a test oracle only) on the ball-and-beam rule base.

The oracle is built here from skfuzzy's own membership functions, fmin/fmax and its
centroid defuzzifier, with the rule table written out independently of the code under test.
skfuzzy aggregates with max before the centroid, so the oracle checks the rule base's
``"centroid_of_max"`` defuzzification (the ball-beam controller's default before issue 10); the
default since then, the centre of gravity of the individual implied sets, is checked against
a numerical integral of each implied set here and against the centre average in
tests/controllers/test_ballbeam_controllers.py.
"""

import numpy as np
import pytest
import skfuzzy as fuzz

from afc_hil.controllers.ballbeam import BallBeamRuleBase
from afc_hil.fuzzy import (
    FuzzyInferenceError,
    MamdaniRule,
    MamdaniSystem,
    TriangularPartition,
    centroid,
)

UNIVERSE = np.linspace(-0.125, 0.125, 1001)
E_CENTRES = [-8.0, -4.0, 0.0, 4.0, 8.0]
DE_CENTRES = [-4.0, 0.0, 4.0]
OUT_CENTRES = [-0.08, -0.04, 0.0, 0.04, 0.08]
FAR = 1e9
MAX_AGGREGATION = BallBeamRuleBase(defuzzification="centroid_of_max")


def _skfuzzy_sets(centres):
    """Triangles with neighbouring feet; outer sets are skfuzzy trapezoids open to ±FAR."""
    sets = []
    for i, c in enumerate(centres):
        if i == 0:
            sets.append(lambda x, c=c: fuzz.trapmf(x, [-FAR, -FAR, c, centres[1]]))
        elif i == len(centres) - 1:
            sets.append(lambda x, c=c: fuzz.trapmf(x, [centres[-2], c, FAR, FAR]))
        else:
            sets.append(lambda x, i=i, c=c: fuzz.trimf(x, [centres[i - 1], c, centres[i + 1]]))
    return sets


def skfuzzy_ballbeam(e, de):
    e_sets, de_sets = _skfuzzy_sets(E_CENTRES), _skfuzzy_sets(DE_CENTRES)
    aggregated = np.zeros_like(UNIVERSE)
    for ie, e_set in enumerate(e_sets):
        for ide, de_set in enumerate(de_sets):
            strength = np.fmin(e_set(np.array([e]))[0], de_set(np.array([de]))[0])
            k = int(np.clip((ie - 2) + (ide - 1), -2, 2)) + 2
            c = OUT_CENTRES[k]
            implied = strength * fuzz.trimf(UNIVERSE, [c - 0.04, c, c + 0.04])
            aggregated = np.fmax(aggregated, implied)
    return fuzz.defuzz(UNIVERSE, aggregated, "centroid")


INPUTS = [
    (0.0, 0.0), (2.3, -1.7), (-5.0, 3.2), (1.0, 1.0), (3.99, -0.01), (-7.5, 2.5),
    (6.0, 2.0), (-2.0, -3.0), (15.0, 9.0), (-20.0, -10.0), (8.0, 4.0), (30.0, -30.0),
    (-9.0, 0.5), (0.5, 12.0),
]


@pytest.fixture(scope="module")
def mamdani():
    return MAX_AGGREGATION.mamdani()


def centre_of_gravity_of_implied_sets(e, de):
    """sum_k integral(y mu_k) / sum_k integral(mu_k) over the individual implied sets
    mu_k = w_k B_k(y) (no aggregation), integrated on a fine grid."""
    y = np.linspace(-0.125, 0.125, 20001)
    e_sets, de_sets = _skfuzzy_sets(E_CENTRES), _skfuzzy_sets(DE_CENTRES)
    moment = mass = 0.0
    for ie, e_set in enumerate(e_sets):
        for ide, de_set in enumerate(de_sets):
            w = min(e_set(np.array([e]))[0], de_set(np.array([de]))[0])
            c = OUT_CENTRES[int(np.clip((ie - 2) + (ide - 1), -2, 2)) + 2]
            implied = w * fuzz.trimf(y, [c - 0.04, c, c + 0.04])
            moment += np.trapezoid(y * implied, y)
            mass += np.trapezoid(implied, y)
    return moment / mass


@pytest.mark.parametrize("e, de", INPUTS)
def test_the_default_is_the_centre_of_gravity_of_the_implied_sets(e, de):
    assert BallBeamRuleBase().mamdani().infer((e, de)) == pytest.approx(centre_of_gravity_of_implied_sets(e, de),
                                                                       abs=1e-9)


@pytest.mark.parametrize("e, de", INPUTS)
def test_matches_skfuzzy_on_the_ballbeam_rule_base(mamdani, e, de):
    assert mamdani.infer((e, de)) == pytest.approx(skfuzzy_ballbeam(e, de), abs=1e-9)


def test_matches_skfuzzy_on_random_inputs(mamdani):
    rng = np.random.default_rng(7)
    for e, de in rng.uniform([-12.0, -8.0], [12.0, 8.0], size=(40, 2)):
        assert mamdani.infer((e, de)) == pytest.approx(skfuzzy_ballbeam(e, de), abs=1e-9)


def test_rule_table_is_the_standard_choice():
    table = BallBeamRuleBase().table()
    assert len(table) == 15
    assert (0, 0, 0) in table and (4, 2, 4) in table and (2, 1, 2) in table and (0, 2, 1) in table
    assert (3, 2, 4) in table and (1, 0, 0) in table


def test_centroid_is_exact_for_piecewise_linear_sets():
    y = np.linspace(0.0, 3.0, 7)
    triangle = fuzz.trimf(y, [0.0, 1.0, 3.0])
    assert centroid(y, triangle) == pytest.approx(4.0 / 3.0, rel=1e-14)  # (0 + 1 + 3)/3
    assert centroid(y, np.ones_like(y)) == pytest.approx(1.5)
    with pytest.raises(FuzzyInferenceError, match="no rule fired"):
        centroid(y, np.zeros_like(y))


def test_max_aggregation_differs_from_centre_average_where_sets_overlap(mamdani):
    rb = BallBeamRuleBase()
    standard, centres = rb.standard(), rb.initial_centres()
    # One rule fires fully: both give that rule's centre.
    assert mamdani.infer((8.0, 0.0)) == pytest.approx(0.08, abs=1e-12)
    assert standard.centre_average((8.0, 0.0), centres) == pytest.approx(0.08, abs=1e-12)
    # Two adjacent output sets at 1/2 each: the max-aggregated shape is symmetric about 0.02.
    assert mamdani.infer((2.0, 0.0)) == pytest.approx(0.02, abs=1e-12)
    # Unequal weights 3/4, 1/4 on sets 0 and 0.04: centre average 0.01; max aggregation
    # keeps the full 1/4-high triangle's tail only where it exceeds the 3/4 set.
    assert standard.centre_average((1.0, 0.0), centres) == pytest.approx(0.01, abs=1e-15)
    assert mamdani.infer((1.0, 0.0)) != pytest.approx(0.01, abs=1e-4)


def test_activation_and_errors():
    m = BallBeamRuleBase().mamdani()
    fired = m.activation((2.0, 2.0))
    assert {(a.premise, a.consequent) for a in fired} == {((2, 1), 2), ((2, 2), 3), ((3, 1), 3), ((3, 2), 4)}
    assert all(a.strength == pytest.approx(0.5) for a in fired)
    with pytest.raises(FuzzyInferenceError, match="expected 2 inputs"):
        m.infer((1.0,))
    with pytest.raises(FuzzyInferenceError, match="NaN"):
        m.infer((float("nan"), 0.0))
    with pytest.raises(FuzzyInferenceError, match="rule 0"):
        MamdaniSystem([TriangularPartition([0.0, 1.0])], TriangularPartition([0.0, 1.0]),
                      [MamdaniRule((0,), 5)], (0.0, 1.0))
    with pytest.raises(FuzzyInferenceError, match="universe"):
        MamdaniSystem([TriangularPartition([0.0, 1.0])], TriangularPartition([0.0, 1.0]),
                      [MamdaniRule((0,), 0)], (1.0, 0.0))


def test_inference_from_given_strengths_and_the_precomputed_centroid_are_bit_identical():
    m = MAX_AGGREGATION.mamdani()
    for e, de in [(2.0, 2.0), (1.0, 0.0), (-7.3, 3.1), (0.0, 0.0), (12.0, -5.0)]:
        w = m.strengths((e, de))
        assert m.infer_strengths(w) == m.infer((e, de))
        assert m.infer((e, de)) == centroid(m.universe, m.aggregate((e, de)))
        assert np.array_equal(m.aggregate_strengths(w), m.aggregate((e, de)))

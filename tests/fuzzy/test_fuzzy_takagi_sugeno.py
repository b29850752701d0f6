"""Takagi–Sugeno systems F = zᵀAᵀξ against hand computation (models.md A.8)."""

import math

import numpy as np
import pytest

from afc_hil.fuzzy import (
    FuzzyInferenceError,
    GaussianPartition,
    TakagiSugeno,
    TriangularPartition,
    normalized_basis,
)


def test_normalized_basis_divides_by_the_sum_and_refuses_zero():
    assert normalized_basis((1.0, 3.0)) == (0.25, 0.75)
    with pytest.raises(FuzzyInferenceError, match="no rule fires"):
        normalized_basis((0.0, 0.0))


def test_value_equals_hand_computed_z_A_xi_one_input():
    # Five sets on x1 as in models.md A.8: x1 = 0.1 lies 2/3 of the way from 0 to 0.15.
    ts = TakagiSugeno([TriangularPartition([-0.3, -0.15, 0.0, 0.15, 0.3])], n_regressors=4)
    x1 = 0.1
    xi = (0.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 0.0)
    assert ts.basis([x1]) == pytest.approx(xi)
    z = np.array([1.0, math.sin(x1), 0.5, -2.0])
    A = np.arange(20.0).reshape(5, 4) / 10.0
    g = [sum(A[i, j] * z[j] for j in range(4)) for i in range(5)]  # g_i = a_i1 z_1 + ... + a_im z_m
    hand = sum(g[i] * xi[i] for i in range(5))
    assert ts.value([x1], z, A) == pytest.approx(hand, rel=1e-14)


def test_product_inference_on_a_grid_two_inputs():
    pe = TriangularPartition([-1.0, 0.0, 1.0])
    pd = GaussianPartition([-1.0, 1.0], 1.0)
    ts = TakagiSugeno([pe, pd], n_regressors=1)
    assert ts.n_rules == 6 and ts.rules[1] == (0, 1)
    x = (0.25, 0.3)
    ge, gd = pe.grades(x[0]), pd.grades(x[1])
    mu = [ge[i] * gd[j] for i in range(3) for j in range(2)]
    total = sum(mu)
    centres = [0.1, -0.2, 0.3, 0.7, -0.5, 0.9]
    assert ts.basis(x) == pytest.approx([m / total for m in mu], rel=1e-14)
    assert ts.centre_average(x, centres) == pytest.approx(sum(c * m for c, m in zip(centres, mu)) / total)
    assert ts.value(x, [1.0], np.array(centres)[:, None]) == pytest.approx(ts.centre_average(x, centres))


def test_given_rule_list_and_vectorized_basis():
    p = TriangularPartition([-1.0, 0.0, 1.0])
    ts = TakagiSugeno([p, p], 2, rules=[(0, 0), (1, 1), (2, 2), (0, 2)])
    pts = np.array([[-0.5, -0.2], [0.4, 0.9], [-0.9, 0.8]])
    vec = ts.basis_array(pts)
    for row, x in zip(vec, pts):
        assert tuple(row) == pytest.approx(ts.basis(x), rel=1e-14)


def test_regressor_outer_is_xi_z_transposed():
    ts = TakagiSugeno([TriangularPartition([0.0, 5.0, 10.0])], n_regressors=2)
    xi = ts.basis([2.0])
    M = ts.regressor_outer(xi, [1.0, 3.0])
    assert M.shape == (3, 2)
    assert M[0, 1] == pytest.approx(0.6 * 3.0) and M[1, 0] == pytest.approx(0.4)


def test_activation_lists_the_fired_rules_strongest_first():
    ts = TakagiSugeno([TriangularPartition([-1.0, 0.0, 1.0])] * 2, 1)
    fired = ts.activation([0.25, -0.25])
    assert [a.sets for a in fired] == [(1, 1), (1, 0), (2, 1), (2, 0)]
    assert fired[0].grade == pytest.approx(0.75 * 0.75)
    assert sum(a.basis for a in fired) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda ts: ts.value([0.0, 1.0], [1.0], [[0.0]] * 3), "expected 1 inputs"),
        (lambda ts: ts.value([0.0], [1.0, 2.0], [[0.0]] * 3), "z must have"),
        (lambda ts: ts.value([0.0], [1.0], [[0.0]] * 2), "A must be"),
        (lambda ts: ts.basis([math.nan]), "NaN"),
    ],
)
def test_bad_inputs_name_the_problem(call, message):
    ts = TakagiSugeno([TriangularPartition([-1.0, 0.0, 1.0])], 1)
    with pytest.raises(FuzzyInferenceError, match=message):
        call(ts)


def test_bad_rules_are_refused():
    with pytest.raises(FuzzyInferenceError, match="rule 0"):
        TakagiSugeno([TriangularPartition([-1.0, 1.0])], 1, rules=[(2,)])
    with pytest.raises(FuzzyInferenceError, match="no rule fires"):
        TakagiSugeno([TriangularPartition([-1.0, 1.0], shoulders=False)], 1).basis([5.0])


def test_default_rules_are_the_product_grid_and_a_given_grid_is_recognised():
    import itertools

    from afc_hil.fuzzy import TakagiSugeno, TriangularPartition

    parts = [TriangularPartition([-1.0, 0.0, 1.0]), TriangularPartition([0.0, 1.0])]
    grid = list(itertools.product(range(3), range(2)))
    default, given, other = (TakagiSugeno(parts, 1), TakagiSugeno(parts, 1, grid),
                             TakagiSugeno(parts, 1, grid[::-1]))
    assert default.rules == given.rules == tuple(grid)
    assert default._grid and given._grid and not other._grid
    one = TakagiSugeno([parts[0]], 1)
    assert one.grades([0.25]) == parts[0].grades(0.25)

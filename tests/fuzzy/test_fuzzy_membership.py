"""Membership functions and partitions: shapes, sums, shoulders, scalar == vectorized."""

import math

import numpy as np
import pytest
import skfuzzy
from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.fuzzy import (
    GaussianPartition,
    MembershipError,
    TriangularPartition,
    gaussian,
    trapezoidal,
    triangular,
)

X = np.linspace(-12.0, 12.0, 2401)


def test_triangular_matches_skfuzzy_trimf():
    assert np.allclose(triangular(X, -3.0, 1.0, 4.0), skfuzzy.trimf(X, [-3.0, 1.0, 4.0]), atol=1e-15)
    assert triangular(1.0, -3.0, 1.0, 4.0) == 1.0
    assert triangular(-1.0, -3.0, 1.0, 4.0) == pytest.approx(0.5)
    assert triangular(5.0, -3.0, 1.0, 4.0) == 0.0


def test_trapezoidal_matches_skfuzzy_trapmf():
    ref = skfuzzy.trapmf(X, [-5.0, -2.0, 1.0, 6.0])
    assert np.allclose(trapezoidal(X, -5.0, -2.0, 1.0, 6.0), ref, atol=1e-15)
    assert [trapezoidal(float(x), -5.0, -2.0, 1.0, 6.0) for x in X] == pytest.approx(list(ref), abs=1e-15)


def test_gaussian_is_hamdys_form():
    assert gaussian(1.5, 1.0, 0.5) == pytest.approx(math.exp(-1.0))
    assert np.allclose(gaussian(X, 2.0, 3.0), np.exp(-(((X - 2.0) / 3.0) ** 2)))
    # skfuzzy's gaussmf is exp(-(x-c)^2 / (2 s^2)): the same curve with s = width / sqrt 2
    assert np.allclose(gaussian(X, 2.0, 3.0), skfuzzy.gaussmf(X, 2.0, 3.0 / math.sqrt(2.0)))


@pytest.mark.parametrize(
    "call",
    [
        lambda: triangular(0.0, 1.0, 0.0, 2.0),
        lambda: trapezoidal(0.0, 0.0, 2.0, 1.0, 3.0),
        lambda: gaussian(0.0, 0.0, 0.0),
        lambda: triangular(math.nan, -1.0, 0.0, 1.0),
        lambda: TriangularPartition([0.0, 0.0, 1.0]),
        lambda: TriangularPartition([1.0]),
        lambda: GaussianPartition([0.0, 1.0], [1.0]),
        lambda: TriangularPartition([-1.0, 0.0, 1.0]).grades(math.nan),
    ],
)
def test_bad_parameters_and_nan_are_named_errors(call):
    with pytest.raises(MembershipError):
        call()


def test_shoulder_partition_sums_to_one_everywhere_and_saturates():
    p = TriangularPartition([-8.0, -4.0, 0.0, 4.0, 8.0])
    g = p.grades_array(np.linspace(-100.0, 100.0, 4001))
    assert np.allclose(g.sum(axis=-1), 1.0, atol=1e-15)
    assert p.grades(-50.0) == (1.0, 0.0, 0.0, 0.0, 0.0)
    assert p.grades(9.0) == (0.0, 0.0, 0.0, 0.0, 1.0)
    assert p.grades(2.0) == pytest.approx((0.0, 0.0, 0.5, 0.5, 0.0))


def test_partition_without_shoulders_sums_to_one_inside_and_vanishes_outside():
    p = TriangularPartition([-0.08, -0.04, 0.0, 0.04, 0.08], shoulders=False)
    inside = np.linspace(-0.08, 0.08, 801)
    assert np.allclose(p.grades_array(inside).sum(axis=-1), 1.0, atol=1e-12)
    assert sum(p.grades(-0.10)) == pytest.approx(0.5)  # on the outer set's flank
    assert sum(p.grades(0.13)) == 0.0
    ref = skfuzzy.trimf(X / 100, [0.04, 0.08, 0.12])
    assert np.allclose(p.grades_array(X / 100)[:, 4], ref, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(st.floats(-20.0, 20.0, allow_nan=False), st.booleans())
def test_scalar_fast_path_equals_vectorized(x, shoulders):
    p = TriangularPartition([-7.0, -2.5, 0.0, 1.0, 6.0], shoulders=shoulders)
    assert p.grades(x) == tuple(p.grades_array(np.array([x]))[0])
    gp = GaussianPartition([-1.0, 0.0, 2.0], [0.5, 1.0, 2.0])
    # libm's exp and numpy's differ by ulps of the exponent -((x - c)/w)^2, which is large in
    # the far tails: compare the exponents (log of the grades), relative to their size.
    for scalar, vector in zip(gp.grades(x), gp.grades_array(np.array(x))):
        if min(scalar, vector) < 1e-300:  # at underflow, subnormals carry no relative precision
            assert abs(scalar - vector) < 1e-300
        else:
            assert abs(math.log(scalar) - math.log(vector)) <= 1e-13 * max(1.0, abs(math.log(vector)))


def test_grades_array_keeps_leading_shape():
    p = TriangularPartition([-1.0, 0.0, 1.0])
    grid = np.zeros((4, 6))
    assert p.grades_array(grid).shape == (4, 6, 3)
    assert GaussianPartition([0.0, 1.0], 1.0).grades_array(grid).shape == (4, 6, 2)


def test_triangle_feet_are_neighbouring_centres():
    p = TriangularPartition([-3.0, 0.0, 1.0, 5.0])
    assert p.feet(1) == (-3.0, 0.0, 1.0)
    assert p.grades(0.5)[1] == pytest.approx(0.5)
    assert p.grades(-1.5)[1] == pytest.approx(0.5)
    assert p.grades(3.0)[2] == pytest.approx(0.5)


def test_gaussian_log_grades_are_the_exponent_of_grades_array():
    gp = GaussianPartition([-1.0, 0.0, 2.0], [0.5, 1.0, 2.0])
    xs = np.array([-3.0, -0.2, 0.0, 1.7, 40.0])
    assert np.array_equal(gp.grades_array(xs), np.exp(gp.log_grades(xs)))
    for x in xs:
        assert np.array_equal(gp.log_grades(float(x)), gp.log_grades(xs)[list(xs).index(x)])
        assert np.array_equal(gp.log_grades(float(x)), -(((x - np.array([-1.0, 0.0, 2.0])) / np.array([0.5, 1.0, 2.0])) ** 2))
    with pytest.raises(MembershipError, match="NaN"):
        gp.log_grades(math.nan)
    with pytest.raises(MembershipError, match="NaN"):
        gp.log_grades(np.array([0.0, math.nan]))

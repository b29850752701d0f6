"""The log-form basis (46)–(47) against the fuzzy core's quotient (models.md D.4, D.7)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.controllers.cartpole.basis import H13_STATE_CENTRES, h13_basis, u_partition
from afc_hil.fuzzy.membership import GaussianPartition, gaussian
from afc_hil.fuzzy.takagi_sugeno import normalized_basis

STATE_SETS = GaussianPartition(H13_STATE_CENTRES, math.pi / 24)
bounded = st.floats(-math.pi / 4, math.pi / 4)


def quotient_46(x1, x2):
    """(46) as printed in its consistent reading, through the fuzzy core."""
    g1, g2 = STATE_SETS.grades(x1), STATE_SETS.grades(x2)
    return np.array(normalized_basis([a * b for a, b in zip(g1, g2)]))


def quotient_47(x1, x2, u, u_sets):
    g1, g2, gu = STATE_SETS.grades(x1), STATE_SETS.grades(x2), u_sets.grades(u)
    return np.array(normalized_basis([a * b * c for a, b, c in zip(g1, g2, gu)]))


def test_state_sets_are_hamdys():
    # Step 4: μ_F3 = exp(−(x/(π/24))²), μ_F4 centred at π/12
    assert STATE_SETS.grades(math.pi / 24)[2] == pytest.approx(math.exp(-1.0))
    assert STATE_SETS.grades(math.pi / 12)[3] == 1.0
    assert gaussian(math.pi / 6 + math.pi / 24, math.pi / 6, math.pi / 24) == pytest.approx(math.exp(-1.0))


@settings(max_examples=60, deadline=None)
@given(bounded, bounded)
def test_phi_46_equals_core_quotient(x1, x2):
    basis = h13_basis(2000.0)
    np.testing.assert_allclose(basis.phi(np.array([x1, x2])), quotient_46(x1, x2), rtol=1e-9, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(bounded, bounded, st.floats(-2000.0, 2000.0))
def test_phi_47_equals_core_quotient(x1, x2, u):
    basis = h13_basis(2000.0)
    expected = quotient_47(x1, x2, u, u_partition(2000.0))
    np.testing.assert_allclose(basis.phi_u(np.array([x1, x2]), u), expected, rtol=1e-9, atol=1e-15)


def test_phi_47_printed_u_sets_defined_where_quotient_is_zero_over_zero():
    """D.7: with the u-sets on ±π/6, (47) is 0/0 once |u| ≳ 4 N; the log form is not."""
    printed_u = u_partition(math.pi / 6)
    with pytest.raises(ValueError):
        quotient_47(0.1, 0.0, 10.0, printed_u)
    phi = h13_basis(math.pi / 6).phi_u(np.array([0.1, 0.0]), 10.0)
    assert np.all(np.isfinite(phi)) and phi.sum() == pytest.approx(1.0)
    assert np.argmax(phi) == 4  # the set nearest to u = +10 N wins


def test_far_state_selects_the_outer_rule():
    phi = h13_basis(2000.0).phi(np.array([-3.0, -5.0]))
    assert phi[0] == pytest.approx(1.0) and np.all(np.isfinite(phi))


def test_u_partition_shape_and_bad_range():
    sets = u_partition(2000.0)
    assert sets.centres == (-2000.0, -1000.0, 0.0, 1000.0, 2000.0)
    assert sets.widths == (500.0,) * 5
    with pytest.raises(ValueError, match="u-set range"):
        u_partition(0.0)
    with pytest.raises(ValueError, match="not finite"):
        h13_basis(2000.0).phi(np.array([math.nan, 0.0]))


def test_u0_log_grades_is_the_constant_u_log_grades_of_zero():
    basis = h13_basis(2000.0)
    assert np.array_equal(basis.u0_log_grades, basis.u_log_grades(0.0))
    assert not basis.u0_log_grades.flags.writeable

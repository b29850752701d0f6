"""Scalar helpers shared by the control laws."""

import math

from afc_hil.controllers.scalar import sgn


def test_sgn_is_zero_at_both_zeros_and_keeps_the_sign_elsewhere():
    assert [sgn(v) for v in (2.0, 5e-324, -5e-324, -3.0, math.inf, -math.inf)] == [1.0, 1.0, -1.0, -1.0, 1.0, -1.0]
    for zero in (0.0, -0.0):
        assert sgn(zero) == 0.0 and math.copysign(1.0, sgn(zero)) == 1.0
    assert sgn(math.nan) == 0.0

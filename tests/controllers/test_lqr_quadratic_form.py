"""The LQR's V = x^T P x written out (afc_hil/controllers/rotary_pendulum/lqr.py) is the double
sum over its 16 terms in row order, to the bit, signed zeros included."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.controllers.rotary_pendulum.lqr import _quadratic_form

values = st.floats(-1e6, 1e6, allow_subnormal=True)
vectors = st.tuples(values, values, values, values)


@settings(max_examples=500, deadline=None)
@given(x=vectors, P=st.tuples(vectors, vectors, vectors, vectors))
def test_the_written_out_form_is_the_row_by_row_sum_to_the_bit(x, P):
    reference = sum(x[i] * P[i][j] * x[j] for i in range(4) for j in range(4))
    assert _quadratic_form(x, P).hex() == float(reference).hex()


def test_a_zero_state_gives_plus_zero_as_the_sum_from_zero_does():
    P = ((-1.0, 0.0, 0.0, 0.0),) * 4
    assert _quadratic_form((0.0, -0.0, 0.0, 0.0), P).hex() == (0.0).hex()

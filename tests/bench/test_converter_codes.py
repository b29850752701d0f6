"""The converters make q and the top code once (plant_emulators/instruments/converters.py,
docs/performance.md round 9): their code and value are quantize_code's and code_value's, to the
bit, over any range, resolution and input, and a NaN or infinite input is still refused by name."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plant_emulators.instruments.base import InstrumentError
from plant_emulators.instruments.converters import Adc, Dac, code_value, quantize_code

ranges = st.tuples(st.floats(-1e3, 1e3), st.floats(1e-6, 2e3)).map(lambda lo_span: (lo_span[0], lo_span[0] + lo_span[1]))


@settings(max_examples=400, deadline=None)
@given(bits=st.integers(1, 32), lo_hi=ranges, x=st.floats(-3e3, 3e3), kind=st.sampled_from([Dac, Adc]))
def test_code_and_value_are_the_functions_of_the_equations_to_the_bit(bits, lo_hi, x, kind):
    lo, hi = lo_hi
    if not lo < hi:
        return
    conv = kind(bits=bits, lo=lo, hi=hi)
    c = conv.read(x, 0.0)
    assert type(c) is int and c == quantize_code(x, lo, hi, bits)
    assert 0 <= c <= (1 << bits) - 1
    assert conv.convert(c).hex() == code_value(c, lo, hi, bits).hex()


@pytest.mark.parametrize("x", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("kind", [Dac, Adc])
def test_a_nan_or_infinite_input_is_refused_naming_it(kind, x):
    with pytest.raises(InstrumentError, match=rf"input is {x!r} at t = 0.25 s"):
        kind(bits=12, lo=-5.0, hi=5.0).read(x, 0.25)


def test_a_copy_for_the_controller_has_the_same_constants():
    import dataclasses

    dac = Dac(bits=16, lo=-10.0, hi=10.0)
    copy = dataclasses.replace(dac)
    us = (-11.0, -0.123, 0.0, 4.99, 12.0)
    assert [copy.read(u, 0.0) for u in us] == [quantize_code(u, -10.0, 10.0, 16) for u in us]
    assert copy.read(-11.0, 0.0) == 0 and copy.read(12.0, 0.0) == 65535  # saturates at the end codes
    assert copy.convert(65535) == 10.0 and copy.convert(0) == -10.0

"""The controller side calls a reference object through its bound ``__call__`` (a function as
it is): the same values, for every kind of reference an experiment can name."""

from __future__ import annotations

from types import MethodType

from afc_hil.loop.controller_side import _bound_call
from afc_hil.loop.references import REFERENCES


def test_an_instance_gives_its_bound_call_and_a_function_itself():
    def ramp(t):
        return (t, 1.0, 0.0)

    assert _bound_call(ramp) is ramp
    assert _bound_call(print) is print
    const = REFERENCES.get("constant")({"value": 0.25})
    call = _bound_call(const)
    assert isinstance(call, MethodType) and call.__self__ is const
    assert call(3.0) == const(3.0) == (0.25, 0.0, 0.0)


OPTIONS = {
    "constant": {"value": 0.25},
    "steps": {"times_s": [0.0, 1.0], "values": [0.0, 0.5]},
    "exponential": {"initial": 3.0, "final": 6.0, "tau_s": 40.0, "t0_s": 0.0},
    "sine": {"amplitude": 0.2, "omega_rad_s": 2.0, "phase_rad": 0.1, "offset": 0.05},
    "piecewise": {"segments": [{"from_s": 0.0, "kind": "exponential", "initial": 3.0, "final": 6.0, "tau_s": 40.0},
                               {"from_s": 2.0, "kind": "constant", "value": 4.0}]},
}


def test_every_registered_reference_answers_the_same_through_it():
    assert sorted(OPTIONS) == sorted(REFERENCES.names())  # a new kind gets a line here
    for name, options in OPTIONS.items():
        ref = REFERENCES.get(name)(options)
        for t in (0.0, 0.37, 1.0, 2.5, 9.99):
            assert _bound_call(ref)(t) == ref(t), (name, t)

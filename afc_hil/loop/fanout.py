"""Per-sensor work of one tick as one call: each sensor's function on its own value, the
results as one tuple (and, for the controller, the name -> value dict it reads).

Written out for one and two sensors (the usual counts: a generic comprehension, ``map`` or
``dict(zip(...))`` costs several times a written-out tuple on the hot path); any other count
takes the generic form. The same numbers either way.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from itertools import repeat

#: (y, t) -> the raw readings, one per sensor.
Readings = Callable[[Sequence[float], float], tuple]
#: (raw readings, t) -> (values, {name: value}).
Observation = Callable[[Sequence, float], tuple[tuple, dict]]


def readings(reads: Sequence[tuple[int, Callable[[float, float], int | float]]]) -> Readings:
    """``(y, t) -> (read_0(y[i_0], t), read_1(y[i_1], t), ...)`` for ``reads = ((i, read), ...)``."""
    reads = tuple(reads)
    if len(reads) == 1:
        ((i0, r0),) = reads
        return lambda y, t: (r0(y[i0], t),)
    if len(reads) == 2:
        (i0, r0), (i1, r1) = reads
        return lambda y, t: (r0(y[i0], t), r1(y[i1], t))
    return lambda y, t: tuple([read(y[i], t) for i, read in reads])


def observation(names: Sequence[str], converts: Sequence[Callable | None] | None, timed: bool) -> Observation:
    """``(raw, t) -> (values, {name: value})``: each raw reading converted.

    Parameters
    ----------
    names : sequence of str
        The sensors' names, in reading order.
    converts : sequence of (callable or None), or None
        Per sensor, ``raw -> value`` (``timed`` False) or ``(raw, t) -> value`` (``timed``
        True); None (the whole sequence, or one entry): the raw reading is the value.
    timed : bool
        Whether the conversions take ``t``.
    """
    names = tuple(names)
    if converts is None:
        return _named(names)
    as_is = _as_is_at if timed else _as_is
    cs = tuple(as_is if c is None else c for c in converts)
    if len(names) == 1:
        (n0,), (c0,) = names, cs
        if timed:
            def one(raw, t):
                v0 = c0(raw[0], t)
                return (v0,), {n0: v0}
        else:
            def one(raw, t):
                v0 = c0(raw[0])
                return (v0,), {n0: v0}
        return one
    if len(names) == 2:
        (n0, n1), (c0, c1) = names, cs
        if timed:
            def two(raw, t):
                v0, v1 = c0(raw[0], t), c1(raw[1], t)
                return (v0, v1), {n0: v0, n1: v1}
        else:
            def two(raw, t):
                v0, v1 = c0(raw[0]), c1(raw[1])
                return (v0, v1), {n0: v0, n1: v1}
        return two
    call, n = operator.call, len(names)
    if timed:
        def generic(raw, t):
            values = tuple(map(call, cs, raw, repeat(t, n)))
            return values, dict(zip(names, values))
    else:
        def generic(raw, t):
            values = tuple(map(call, cs, raw))
            return values, dict(zip(names, values))
    return generic


def _named(names: tuple[str, ...]) -> Observation:
    """Raw readings that are the values: ``(raw, t) -> (raw as a tuple, {name: raw value})``."""
    if len(names) == 1:
        (n0,) = names
        return lambda raw, t: ((raw[0],), {n0: raw[0]})
    if len(names) == 2:
        n0, n1 = names
        return lambda raw, t: ((raw[0], raw[1]), {n0: raw[0], n1: raw[1]})
    return lambda raw, t: (tuple(raw), dict(zip(names, raw)))


def _as_is(raw):
    return raw


def _as_is_at(raw, t):
    return raw

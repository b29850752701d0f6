"""Tick rows without numpy: the message type and the value picker the master, the encoder and
the writer process share (the writer process imports nothing heavier than this and mcap)."""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping, Sequence

__all__ = ["Message", "values_at"]

#: One channel's values at one tick, by field name.
Message = Mapping[str, float | int | str]


def values_at(keys: Sequence) -> Callable[[object], tuple]:
    """row or mapping -> its values at ``keys`` (positions or names), always a tuple (IndexError
    or KeyError for a missing one): the master's sensor and diagnostics rows, the MCAP row
    template's numbers."""
    if len(keys) == 1:
        key = keys[0]
        return lambda row: (row[key],)
    if not keys:
        return lambda row: ()
    return operator.itemgetter(*keys)

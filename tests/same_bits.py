"""Two runs' recorded data compared to the bit: the check of every second path that must give
the first one's numbers (the compiled laws, the C tick)."""

from __future__ import annotations

import numpy as np


def bits(values: np.ndarray) -> list:
    """A column as its float64 bit patterns (an object column, e.g. a mode, as its values)."""
    return list(values) if values.dtype == object else values.astype(np.float64).view(np.int64).tolist()


def assert_same_bits(reference, other) -> None:
    """Every channel and field of ``other`` (a SessionData) is ``reference``'s, to the bit."""
    assert reference.channels.keys() == other.channels.keys()
    for channel, fields in reference.channels.items():
        assert fields.keys() == other.channels[channel].keys(), channel
        for field, values in fields.items():
            assert bits(values) == bits(other.channels[channel][field]), f"{channel} {field}"

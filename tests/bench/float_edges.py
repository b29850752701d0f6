"""Floats where a number's text is most likely to go wrong, for the tests of the session's JSON."""

from __future__ import annotations

import numpy as np


def binade_edges() -> list[float]:
    """Floats at every power of ten and two, just above and below, both signs, subnormals, the
    zeros, and the edges of repr's fixed notation (1e-4, 1e-5, 1e15, 1e16)."""
    values = [5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 0.0, -0.0, 1e-4, 1e-5, 1e16, 1e15]
    for k in range(-323, 309):
        for m in (1.0, 1.5, 9.999999999999999, 1.0000000000000002, 0.9999999999999999, 3.3333333333333335):
            values.append(m * 10.0 ** k)
    values += [2.0 ** k for k in range(-1074, 1024)]
    values = [v for v in values if np.isfinite(v)]
    return values + [-v for v in values]

"""How a plant's sessions are drawn: the :class:`FigureStyle` a plant's profile holds.

Kept apart from :mod:`afc_hil.review.figures` so that reading a profile (every experiment file
load does) does not import matplotlib.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FigureStyle:
    """How a plant's sessions are drawn.

    Attributes
    ----------
    horizon_s : float or None
        The window the paper plots (marked with a dotted line and named on the time axis;
        the whole run is drawn). None: no mark.
    wrapped : tuple of str
        ``/plant/state`` fields drawn wrapped to (−π, π] (continuous angles).
    measured : tuple of str
        ``/sensors`` fields drawn (as held samples) on the output's axes, in its units
        (besides the sensor fields named like a state, which are drawn on that state's axes).
    """

    horizon_s: float | None = None
    wrapped: tuple[str, ...] = ()
    measured: tuple[str, ...] = ()

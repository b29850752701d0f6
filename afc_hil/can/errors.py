"""Typed errors of the CAN codec: every rejected frame raises a :class:`FrameError`.

Each subclass carries a fixed ``reason`` string, the key of the codec's per-reason
counters of rejected frames.
"""

from __future__ import annotations


class FrameError(ValueError):
    """A frame that the codec refuses to encode or decode.

    Parameters
    ----------
    frame : str
        The frame's name (or its id in hex when the id is unknown).
    detail : str
        What is wrong, in one line.
    """

    reason = "frame_error"

    def __init__(self, frame: str, detail: str) -> None:
        self.frame = frame
        self.detail = detail
        super().__init__(f"CAN frame {frame}: {detail} ({self.reason})")


class BadCrcError(FrameError):
    """The CRC byte does not match the CRC-8 of the payload."""

    reason = "bad_crc"


class BadLengthError(FrameError):
    """The data length is not the DBC's length of the frame (or it is a remote frame)."""

    reason = "bad_length"


class UnknownIdError(FrameError):
    """The identifier is not a frame this node receives (or not a classical 11-bit frame)."""

    reason = "unknown_id"


class OutOfRangeError(FrameError):
    """A signal value outside its DBC minimum/maximum, or a non-zero unused bit."""

    reason = "out_of_range"


class StaleAliveError(FrameError):
    """The frame's counter (its alive value, or a Command's tick) is behind, or further ahead than the window allows."""

    reason = "stale_alive"


class RepeatedAliveError(FrameError):
    """The frame's counter (its alive value, or a Command's tick) repeats the previous frame's."""

    reason = "repeated_alive"


class AliveNotTickError(FrameError):
    """A frame with a wider sequence number (the Command's tick) whose alive is not that number mod 16."""

    reason = "alive_not_tick"


FRAME_ERRORS: tuple[type[FrameError], ...] = (
    BadCrcError,
    BadLengthError,
    UnknownIdError,
    OutOfRangeError,
    StaleAliveError,
    RepeatedAliveError,
    AliveNotTickError,
)
"""Every kind of rejection, one per ``reason``."""

REASONS: tuple[str, ...] = tuple(e.reason for e in FRAME_ERRORS)

"""The per-tick timing record that the real-time loop hands to the session writer
(the ``/timing`` channel).

For tick ``k`` of a pacer started at ``t0`` with period ``P`` (all integer nanoseconds of one
monotonic clock):

- ``scheduled_ns`` :math:`S_k = t_0 + \\lfloor k P \\rfloor`, the tick's deadline;
- ``woke_ns`` :math:`W_k`, the first clock reading at or after :math:`S_k` (end of the spin);
- ``lateness_ns`` :math:`L_k = W_k - S_k \\ge 0`, the period jitter of the tick's start;
- ``exec_ns`` :math:`E_k = F_k - W_k`, from the wake-up to the tick's end :math:`F_k`;
- ``overruns_so_far``, the pacer's overrun count including this tick.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["TIMING_FIELDS", "TimingRecord"]


class TimingRecord(NamedTuple):
    """One tick's timing: a plain tuple, cheap to build and to pickle."""

    tick: int
    scheduled_ns: int
    woke_ns: int
    lateness_ns: int
    exec_ns: int
    overruns_so_far: int


#: The record's column names, in order (a session channel's fields).
TIMING_FIELDS: tuple[str, ...] = TimingRecord._fields

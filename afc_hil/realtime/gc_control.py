"""Keeping Python's cyclic garbage collector out of the tick.

At the end of start-up :func:`freeze_heap` collects once, moves every surviving object to
the permanent generation (``gc.freeze()``, so later collections never traverse them) and
disables automatic collection; the loop then calls :func:`collect_if_idle` after a tick,
which collects the youngest generation only when the time left before the next deadline
exceeds a budget. Reference counting still frees acyclic garbage at once; only cycles wait for
idle time. Survivors of generation 0 move to generation 1, which is never collected while
automatic collection is off: a loop that makes cyclic garbage every tick should pass
``generation=1`` now and then.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol

__all__ = ["automatic_gc_disabled", "collect_if_idle", "freeze_heap"]

NS_PER_S = 1_000_000_000


class HasIdleTime(Protocol):
    """What :func:`collect_if_idle` needs: a :class:`~afc_hil.realtime.pacer.Pacer`."""

    def time_left_ns(self) -> int:
        """Nanoseconds until the next deadline."""
        ...


def freeze_heap(disable: bool = True) -> int:
    """Collect, freeze the heap of start-up and (by default) disable automatic collection.

    Returns
    -------
    int
        The number of objects in the permanent generation.
    """
    gc.collect()
    gc.freeze()
    if disable:
        gc.disable()
    return gc.get_freeze_count()


@contextmanager
def automatic_gc_disabled() -> Iterator[None]:
    """Disable automatic collection inside the block; restore the previous state after."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


@contextmanager
def gc_state_restored() -> Iterator[None]:
    """The process's collector as it was before the block, after it: automatic collection on or
    off as it was, and the heap unfrozen if nothing was frozen before (a real-time node's
    :func:`freeze_heap` in a thread of this process, as the arming tests run the rig, would
    otherwise leave the process with collection off and its objects frozen for what follows)."""
    was_enabled, frozen_before = gc.isenabled(), gc.get_freeze_count()
    try:
        yield
    finally:
        if frozen_before == 0 and gc.get_freeze_count():
            gc.unfreeze()
        (gc.enable if was_enabled else gc.disable)()


def collect_if_idle(pacer: HasIdleTime, budget_s: float = 0.002, generation: int = 0) -> bool:
    """Run ``gc.collect(generation)`` if at least ``budget_s`` is left before the next
    deadline; return whether it ran.

    A young-generation collection of a frozen heap takes tens of microseconds; the budget
    should be that plus the spin margin, so that the collection cannot make the next tick late.
    """
    if pacer.time_left_ns() < budget_s * NS_PER_S:
        return False
    gc.collect(generation)
    return True

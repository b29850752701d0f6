"""A bounded hand-off of records from the real-time thread to a writer thread, that never
makes the real-time thread wait.

Policy: **drop newest, counted.** When the queue holds ``capacity`` records, :meth:`put`
refuses the new record, adds one to :attr:`dropped` and returns ``False`` at once; the
records already queued are kept (the writer gets an unbroken prefix of the run plus a count
of what is missing). ``collections.deque(maxlen=...)`` is not used for the bound because it
discards the *oldest* record silently.

One producer and one consumer (threads of one process). No lock is taken: under the GIL a
``deque.append`` or ``popleft`` is atomic, the producer alone grows the queue and alone
writes :attr:`dropped`, and the consumer only shrinks it, so the length the producer checks
can only be an over-estimate and the bound holds. The consumer polls (:meth:`drain`),
typically every few milliseconds, and forwards the batch to the session's writer process;
waking it by a condition variable would make the producer take a lock.
"""

from __future__ import annotations

from collections import deque
from typing import Generic, TypeVar

__all__ = ["DropNewestQueue"]

T = TypeVar("T")


class DropNewestQueue(Generic[T]):
    """A bounded single-producer single-consumer queue whose :meth:`put` never blocks.

    Parameters
    ----------
    capacity : int
        The most records held at once (>= 1).

    Examples
    --------
    >>> q = DropNewestQueue(2)
    >>> [q.put(r) for r in "abc"], q.dropped, q.drain()
    ([True, True, False], 1, ['a', 'b'])
    """

    def __init__(self, capacity: int) -> None:
        if isinstance(capacity, bool) or not isinstance(capacity, int) or capacity < 1:
            raise ValueError(f"queue capacity must be an integer >= 1, got {capacity!r}")
        self.capacity = capacity
        self.dropped = 0  #: records refused because the queue was full
        self._items: deque[T] = deque()

    def put(self, record: T) -> bool:
        """Queue ``record``; when full, drop it, count it and return ``False`` (never waits)."""
        if len(self._items) >= self.capacity:
            self.dropped += 1
            return False
        self._items.append(record)
        return True

    def drain(self, limit: int | None = None) -> list[T]:
        """Remove and return the queued records, oldest first (at most ``limit``); never waits."""
        items = self._items
        n = len(items) if limit is None else min(limit, len(items))
        return [items.popleft() for _ in range(n)]

    def __len__(self) -> int:
        return len(self._items)

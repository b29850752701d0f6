"""A stop request that a signal handler may set: a plain attribute, no lock.

:class:`threading.Event` takes its lock in ``set()``. A handler calling it runs in the thread
the signal interrupted, between two of its bytecodes or inside a blocking lock acquire: if that
thread was itself inside the same Event's ``set()`` (an earlier handler of a repeated SIGTERM),
the handler waits for a lock its own thread holds, forever. A HIL kill test left a rig node so,
three ``RigNode.stop`` frames deep in ``Event.set`` (docs/rig.md, "Stopping a node"). A node's
loop only polls the request between ticks, so a flag is all it needs.
"""

from __future__ import annotations

__all__ = ["StopFlag"]


class StopFlag:
    """``set()`` once any number of times, from any thread or signal handler; ``is_set()`` polls."""

    __slots__ = ("_set",)

    def __init__(self) -> None:
        self._set = False

    def set(self) -> None:
        self._set = True  # one store: nothing to wait for, whoever is interrupted where

    def is_set(self) -> bool:
        return self._set

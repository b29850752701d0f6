"""The 4-bit alive counter of every frame: the sender's counter and the receiver's check.

Rule (receiver side, per frame id): the first frame of an id is accepted with any
value; after it, each frame's counter must be the previous accepted one plus 1 mod 16.

* the same value again is ``repeated_alive`` (a frame sent twice, or a sender stuck);
  the reference is kept;
* any other value is ``stale_alive`` (frames lost, or an old frame replayed); the
  frame is rejected but its value becomes the reference, so the receiver
  resynchronizes by itself: the next frame in sequence is accepted again (a jump
  costs exactly one frame);
* :meth:`AliveCheck.resync` forgets the reference of one id (or of all), so that the
  next frame is accepted as a first frame, e.g. after the peer restarted.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from afc_hil.can.errors import RepeatedAliveError, StaleAliveError

ALIVE_MODULUS = 16


@dataclass
class AliveCounter:
    """Sender side: the next alive value, 0, 1, ..., 15, 0, ...

    Parameters
    ----------
    value : int
        The value the next call of :meth:`next` returns.
    """

    value: int = 0

    def next(self) -> int:
        """Return the current value and advance it by 1 mod 16."""
        current = self.value
        self.value = (current + 1) % ALIVE_MODULUS
        return current


@dataclass
class AliveCheck:
    """Receiver side: check that each frame id's counter advances by exactly 1 mod 16."""

    last: dict[int, int] = field(default_factory=dict)

    def check(self, frame_id: int, alive: int, frame: str) -> None:
        """Accept ``alive`` for ``frame_id`` or raise; see the module docstring for the rule.

        Raises
        ------
        RepeatedAliveError
            ``alive`` equals the previous accepted value.
        StaleAliveError
            ``alive`` is neither the previous value nor the previous value + 1 mod 16.
        """
        previous = self.last.get(frame_id)
        if previous is None or alive == (previous + 1) % ALIVE_MODULUS:
            self.last[frame_id] = alive
            return
        if alive == previous:
            raise RepeatedAliveError(frame, f"alive counter {alive} repeats the previous frame's")
        self.last[frame_id] = alive
        expected = (previous + 1) % ALIVE_MODULUS
        raise StaleAliveError(frame, f"alive counter {alive}, expected {expected}")

    def resync(self, frame_id: int | None = None) -> None:
        """Forget the reference of ``frame_id`` (all ids if None): its next frame is a first frame."""
        if frame_id is None:
            self.last.clear()
        else:
            self.last.pop(frame_id, None)

"""The 4-bit alive counter of every frame: the sender's counter and the receiver's check.

The receiver's rule (per frame id) is an AUTOSAR-E2E-style counter check: with ``ref`` the last
accepted value and ``delta = (alive - ref) mod 16``,

* no reference yet (the first frame, or after :meth:`AliveCheck.resync`): accepted, it becomes
  the reference;
* ``1 <= delta <= max_delta``: accepted (``delta - 1`` frames were lost; the loss costs only the
  lost frames), it becomes the reference;
* ``delta == 0``: ``repeated_alive`` (a frame sent twice, a replay of the last frame, a sender
  stuck); rejected, the reference is kept;
* any other delta (behind the reference, or more than ``max_delta`` ahead): ``stale_alive``;
  rejected, the reference is kept, and the value is remembered as a *candidate*.

A new reference is adopted only from a confirmed in-sequence pair: a rejected frame whose value
is the candidate's + 1 makes it the reference, and is itself still rejected (``stale_alive``);
the next frame in the window is the first accepted. So a frame with a right CRC but a foreign
counter never gets in, nor does the second of a foreign pair; a frame accepted against the old
reference (the real sender still talking) drops the candidate. After a real break longer than
``max_delta`` frames the receiver is back after two rejected frames.

A frame that also carries a wider sequence number (the Command's 8-bit ``tick``, the tick it
answers) is cross-checked: ``alive step <= tick step <= max_delta``. The controller sends one
Command per Sensors frame it got, so a lost Command moves both by the same step and a lost
Sensors frame moves the tick further; a foreign frame that copies the current tick but shifts the
counter ahead fails, and so does a replayed old frame whose counter happens to fit (its tick is
far behind): both are treated as out of the window (the reference kept).

``max_delta`` is tied to the rig's watchdog (:data:`MAX_DELTA_ALIVE` = the watchdog's 3 ticks,
afc_hil/rig/watchdog.py): up to ``max_delta - 1`` lost frames in a row, which the watchdog
tolerates, cost nothing more; a longer loss has tripped the watchdog anyway.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from afc_hil.can.errors import RepeatedAliveError, StaleAliveError

ALIVE_MODULUS = 16
#: The largest forward step accepted (1 = no frame lost); equals the rig's WATCHDOG_TICKS.
MAX_DELTA_ALIVE = 3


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
    """Receiver side: the counter check of the module docstring, per frame id.

    Attributes
    ----------
    max_delta : int
        The largest accepted step ``(alive - reference) mod 16``, 1..14.
    last : dict of int to int
        The reference (last accepted value) per frame id.
    candidate : dict of int to int
        The last rejected out-of-window value per frame id (a new reference once confirmed).
    """

    max_delta: int = MAX_DELTA_ALIVE
    last: dict[int, int] = field(default_factory=dict)
    candidate: dict[int, int] = field(default_factory=dict)
    #: The accepted frame's sequence number (``tick``) per frame id, for frames that carry one.
    last_sequence: dict[int, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not 1 <= self.max_delta <= ALIVE_MODULUS - 2:
            raise ValueError(f"alive max_delta must be 1..{ALIVE_MODULUS - 2}, got {self.max_delta}")

    def check(self, frame_id: int, alive: int, frame: str, sequence: tuple[int, int] | None = None) -> None:
        """Accept ``alive`` for ``frame_id`` or raise; see the module docstring for the rule.

        ``sequence`` is the frame's wider sequence number and its modulus (the Command's
        ``(tick, 256)``), or None for a frame without one.

        Raises
        ------
        RepeatedAliveError
            ``alive`` equals the reference.
        StaleAliveError
            ``alive`` is behind the reference or more than ``max_delta`` ahead of it.
        """
        ref = self.last.get(frame_id)
        if ref is None:
            self._adopt(frame_id, alive, sequence)
            return
        delta = (alive - ref) % ALIVE_MODULUS
        if 1 <= delta <= self.max_delta and self._sequence_fits(frame_id, delta, sequence):
            self._adopt(frame_id, alive, sequence)
            return
        if delta == 0:
            raise RepeatedAliveError(frame, f"alive counter {alive} repeats the previous frame's")
        self._out_of_window(frame_id, alive, frame, ref, sequence)

    def _sequence_fits(self, frame_id: int, delta: int, sequence: tuple[int, int] | None) -> bool:
        """Without a sequence number, True; with one, ``delta <= its step <= max_delta``."""
        if sequence is None or frame_id not in self.last_sequence:
            return True
        return delta <= self._sequence_step(frame_id, sequence) <= self.max_delta

    def _sequence_step(self, frame_id: int, sequence: tuple[int, int] | None) -> int:
        """How far the frame's sequence number moved on since the reference (no bound without one)."""
        before = self.last_sequence.get(frame_id)
        if sequence is None or before is None:
            return ALIVE_MODULUS
        value, modulus = sequence
        return (value - before) % modulus

    def _adopt(self, frame_id: int, alive: int, sequence: tuple[int, int] | None = None) -> None:
        self.last[frame_id] = alive
        self.candidate.pop(frame_id, None)
        if sequence is not None:
            self.last_sequence[frame_id] = sequence[0]

    def _out_of_window(self, frame_id: int, alive: int, frame: str, ref: int,
                       sequence: tuple[int, int] | None) -> None:
        window = f"{(ref + 1) % ALIVE_MODULUS}..{(ref + self.max_delta) % ALIVE_MODULUS}"
        if 1 <= (alive - ref) % ALIVE_MODULUS <= self.max_delta:
            window += f" and no more than the tick's step ({self._sequence_step(frame_id, sequence)}, at most {self.max_delta})"
        candidate = self.candidate.get(frame_id)
        if candidate is not None and alive == (candidate + 1) % ALIVE_MODULUS:
            self._adopt(frame_id, alive, sequence)
            raise StaleAliveError(frame, f"alive counter {alive}, expected {window}; "
                                         "in sequence with the previous one: the new reference")
        self.candidate[frame_id] = alive
        raise StaleAliveError(frame, f"alive counter {alive}, expected {window}")

    def resync(self, frame_id: int | None = None) -> None:
        """Forget the reference of ``frame_id`` (all ids if None): its next frame is a first frame."""
        for state in (self.last, self.candidate, self.last_sequence):
            if frame_id is None:
                state.clear()
            else:
                state.pop(frame_id, None)

"""The 4-bit alive counter of every frame: the sender's counter and the receiver's check.

The receiver's rule (per frame id) is an AUTOSAR-E2E-style counter check on a frame's *counter*
``c`` of modulus ``m``: the alive value itself (``m = 16``) for a frame without a wider sequence
number, the Command's 8-bit ``tick`` (``m = 256``) for a frame with one (below). With ``ref`` the
last accepted counter and ``step = (c - ref) mod m``,

* no reference yet (the first frame, or after :meth:`AliveCheck.resync`): accepted, it becomes
  the reference;
* ``1 <= step <= max_delta``: accepted (``step - 1`` frames were lost; the loss costs only the
  lost frames), it becomes the reference;
* ``step == 0`` (or the counter is the adopted one, below): ``repeated_alive`` (a frame sent
  twice, a replay of the last frame, a sender stuck); rejected, nothing changes;
* any other step (behind the reference, or more than ``max_delta`` ahead): ``stale_alive``;
  rejected, the reference is kept, and the value is remembered as a *candidate*.

A new sender's counter is adopted only from a confirmed in-sequence pair: a rejected frame whose
counter is the candidate's + 1 becomes the *adopted* reference, and is itself still rejected
(``stale_alive``); the next frame in the adopted reference's window is the first accepted. The
adopted reference does not replace the accepted one: until a frame is accepted, a frame in the
window of either is accepted (and the one it fits becomes the only reference). So a frame with a
right CRC but a foreign counter never gets in, nor does the second of a foreign pair, and neither
moves the real sender off its place: a rejected frame never makes a later frame of the real
sender be rejected. After a real break longer than ``max_delta`` frames the receiver is back
after two rejected frames.

A frame that also carries a wider sequence number (the Command's 8-bit ``tick``, the tick it
answers) has its alive counter *bound* to it: the sender sets ``alive = tick mod 16``
(:func:`bound_alive`, in the codec, not the caller), and the receiver first rejects a frame whose
``alive != tick mod 16`` as ``alive_not_tick``, changing nothing; the rule above then applies to
the tick (``m = 256``). The controller sends one Command per Sensors frame it got, so a lost
Command and a lost Sensors frame both move the tick on by one more; a replayed old frame is far
behind, and a frame with the current tick and another counter fails the binding.

``max_delta`` is tied to the rig's watchdog (:data:`MAX_DELTA_ALIVE` = the watchdog's 3 ticks,
afc_hil/rig/watchdog.py): up to ``max_delta - 1`` lost frames in a row, which the watchdog
tolerates, cost nothing more; a longer loss has tripped the watchdog anyway.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from afc_hil.can.errors import AliveNotTickError, RepeatedAliveError, StaleAliveError

ALIVE_MODULUS = 16
#: The largest forward step accepted (1 = no frame lost); equals the rig's WATCHDOG_TICKS.
MAX_DELTA_ALIVE = 3


def bound_alive(sequence: int) -> int:
    """The alive value of a frame with the wider sequence number ``sequence``: ``sequence mod 16``."""
    return sequence % ALIVE_MODULUS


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
class CounterTrack:
    """The receiver's state for one frame id (counters of the id's modulus).

    Attributes
    ----------
    last : int or None
        The last accepted counter (None: no reference yet).
    adopted : int or None
        The second of a rejected in-sequence pair: a reference too until a frame is accepted.
    candidate : int or None
        The last rejected out-of-window counter (the first of a pair).
    """

    last: int | None = None
    adopted: int | None = None
    candidate: int | None = None

    def accept(self, counter: int) -> None:
        self.last, self.adopted, self.candidate = counter, None, None


@dataclass
class AliveCheck:
    """Receiver side: the counter check of the module docstring, per frame id.

    Attributes
    ----------
    max_delta : int
        The largest accepted step, 1..14.
    tracks : dict of int to CounterTrack
        The state per frame id.
    """

    max_delta: int = MAX_DELTA_ALIVE
    tracks: dict[int, CounterTrack] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not 1 <= self.max_delta <= ALIVE_MODULUS - 2:
            raise ValueError(f"alive max_delta must be 1..{ALIVE_MODULUS - 2}, got {self.max_delta}")

    def check(self, frame_id: int, alive: int, frame: str, sequence: tuple[int, int] | None = None) -> None:
        """Accept ``alive`` for ``frame_id`` or raise; see the module docstring for the rule.

        ``sequence`` is the frame's wider sequence number and its modulus (the Command's
        ``(tick, 256)``, a multiple of 16), or None for a frame without one.

        Raises
        ------
        AliveNotTickError
            ``alive`` is not ``bound_alive`` of the sequence number (nothing changes).
        RepeatedAliveError
            The counter equals a reference (nothing changes).
        StaleAliveError
            The counter is behind the reference or more than ``max_delta`` ahead of it.
        """
        if sequence is None:
            counter, modulus, name = alive, ALIVE_MODULUS, f"alive counter {alive}"
        else:
            counter, modulus = sequence
            if alive != bound_alive(counter):
                raise AliveNotTickError(frame, f"alive counter {alive} is not tick {counter} mod 16 "
                                               f"({bound_alive(counter)})")
            name = f"tick {counter}"
        track = self.tracks.setdefault(frame_id, CounterTrack())
        if track.last is None or self._fits(track.last, counter, modulus):
            track.accept(counter)
            return
        if counter in (track.last, track.adopted):
            raise RepeatedAliveError(frame, f"{name} repeats the previous frame's")
        if self._fits(track.adopted, counter, modulus):
            track.accept(counter)
            return
        self._out_of_window(track, counter, modulus, frame, name)

    def _fits(self, reference: int | None, counter: int, modulus: int) -> bool:
        """``1 <= (counter - reference) mod modulus <= max_delta`` (False without a reference)."""
        return reference is not None and 1 <= (counter - reference) % modulus <= self.max_delta

    def _out_of_window(self, track: CounterTrack, counter: int, modulus: int, frame: str, name: str) -> None:
        window = " or ".join(f"{(ref + 1) % modulus}..{(ref + self.max_delta) % modulus}"
                             for ref in (track.last, track.adopted) if ref is not None)
        if track.candidate is not None and counter == (track.candidate + 1) % modulus:
            track.adopted, track.candidate = counter, None
            raise StaleAliveError(frame, f"{name}, expected {window}; in sequence with the previous one: "
                                         "a new reference, beside the accepted one until a frame fits either")
        track.candidate = counter
        raise StaleAliveError(frame, f"{name}, expected {window}")

    def resync(self, frame_id: int | None = None) -> None:
        """Forget the reference of ``frame_id`` (all ids if None): its next frame is a first frame."""
        if frame_id is None:
            self.tracks.clear()
        else:
            self.tracks.pop(frame_id, None)

"""The codec both nodes use: CAN messages to checked signal values and back, from one DBC.

Encoding fills the ``alive`` counter and the CRC: the alive value is the next of the frame's
:class:`AliveCounter`, or, for a frame with a ``tick`` signal (the Command), ``tick mod 16``
(:func:`~afc_hil.can.alive.bound_alive`: the caller cannot make the two drift apart). Every
signal is range-checked against the DBC, never clipped or wrapped. Decoding checks, in this
order, the id (and that this node receives it), the length, the CRC, the unused bits and every
signal's range, then the alive counter (with a ``tick``: bound to it, and the window on the
tick; :mod:`afc_hil.can.alive`); a frame failing any check raises a :class:`FrameError` and is
counted under its ``reason`` in :attr:`PlantCodec.rejected`. Layouts are compiled once from the
cantools database (:mod:`afc_hil.can.layout`); tests show the bytes equal cantools'
``encode_message``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from operator import index
from os import PathLike

import can
import cantools.database

from afc_hil.can.alive import ALIVE_MODULUS, AliveCheck, AliveCounter, bound_alive
from afc_hil.can.errors import BadLengthError, FrameError, UnknownIdError
from afc_hil.can.layout import ALIVE, FrameLayout, LayoutError, compile_layout

#: The wider sequence number a frame's alive counter is bound to (the Command's answered tick).
TICK = "tick"


class SignalSetError(FrameError):
    """``encode`` was given missing or unknown signal names."""

    reason = "bad_signals"


class PlantCodec:
    """Encode and decode the frames of one plant's DBC for one node.

    Parameters
    ----------
    dbc_path : path-like
        The plant's DBC file (see :func:`afc_hil.can.dbc.dbc_path`).
    node : str or None
        ``"RIG"`` or ``"CONTROLLER"``: encode only frames this node sends and decode
        only frames it receives (others are ``unknown_id``); None allows every frame.

    Attributes
    ----------
    database : cantools.database.can.Database
        The loaded DBC.
    layouts : dict of str to FrameLayout
        The compiled frames by name.
    alive_check : AliveCheck
        The receiver's alive-counter state (``alive_check.resync()`` to resynchronize).
    rejected : collections.Counter
        Rejected received frames by reason (``bad_crc``, ``bad_length``, ...).
    refused : collections.Counter
        Refused ``encode`` calls by reason (``out_of_range``, ``bad_signals``, ...).
    """

    def __init__(self, dbc_path: str | PathLike[str], node: str | None = None) -> None:
        self.database = cantools.database.load_file(str(dbc_path), strict=True)
        self.layouts: dict[str, FrameLayout] = {
            m.name: compile_layout(m) for m in self.database.messages
        }
        nodes = {n.name for n in self.database.nodes}
        if node is not None and node not in nodes:
            raise ValueError(f"node {node!r} is not in {dbc_path} (nodes: {', '.join(sorted(nodes))})")
        self.node = node
        self._rx = {
            lay.frame_id: lay for lay in self.layouts.values() if node is None or node in lay.receivers
        }
        self._tx_counters = {name: AliveCounter() for name in self.layouts}
        #: The modulus of each frame's ``tick`` (2^bits), for the frames that have one.
        self._tick_modulus = {name: _tick_modulus(lay) for name, lay in self.layouts.items() if TICK in lay.signal_names}
        self.alive_check = AliveCheck()
        self.rejected: Counter[str] = Counter()
        self.refused: Counter[str] = Counter()

    @property
    def rejected_total(self) -> int:
        """All rejected received frames (the Status frame's ``rejected_frames``)."""
        return sum(self.rejected.values())

    def encode(self, name: str, signals: Mapping[str, int], timestamp: float = 0.0) -> can.Message:
        """The CAN message of frame ``name`` carrying ``signals``.

        Parameters
        ----------
        name : str
            Frame name in the DBC (``"Command"``, ``"Sensors"``, ...).
        signals : mapping of str to int
            Every signal of the frame except ``alive`` and ``crc``, which the codec sets.
        timestamp : float
            Stored in the message (s); the caller's clock.

        Raises
        ------
        FrameError
            Unknown frame or one this node does not send (``unknown_id``), missing or
            unknown signals (``bad_signals``), a value out of range (``out_of_range``).
        """
        try:
            layout, values = self._encode_values(name, signals)
            data = layout.pack(values)
        except FrameError as err:
            self.refused[err.reason] += 1
            raise
        self._tx_counters[name].next()
        return can.Message(
            arbitration_id=layout.frame_id, is_extended_id=False, data=data, timestamp=timestamp
        )

    def _encode_values(self, name: str, signals: Mapping[str, int]) -> tuple[FrameLayout, dict]:
        layout = self.layouts.get(name)
        if layout is None or (self.node is not None and self.node not in layout.senders):
            who = "in the DBC" if layout is None else f"sent by {self.node}"
            raise UnknownIdError(name, f"no such frame {who}")
        expected = set(layout.signal_names) - {ALIVE}
        if signals.keys() != expected:
            missing = ", ".join(sorted(expected - signals.keys())) or "none"
            extra = ", ".join(sorted(set(signals) - expected)) or "none"
            raise SignalSetError(name, f"missing signals: {missing}; unknown signals: {extra}")
        values = dict(signals)
        values[ALIVE] = self._alive_to_send(name, signals)
        return layout, values

    def _alive_to_send(self, name: str, signals: Mapping[str, int]) -> int:
        """``tick mod 16`` for a frame with a tick, else the frame's counter (a tick that is no
        integer gets the counter's value here and is refused by the range check)."""
        if name in self._tick_modulus:
            try:
                return bound_alive(index(signals[TICK]))
            except TypeError:
                pass
        return self._tx_counters[name].value

    def decode(self, msg: can.Message) -> tuple[str, dict[str, int]]:
        """Frame name and checked signal values (``alive`` included, ``crc`` not) of ``msg``.

        Raises
        ------
        FrameError
            The first failing check (see the module docstring); counted in :attr:`rejected`.
        """
        try:
            layout = self._rx_layout(msg)
            values = layout.unpack(msg.data)
            self.alive_check.check(layout.frame_id, values[ALIVE], layout.name, self._sequence(layout, values))
        except FrameError as err:
            self.rejected[err.reason] += 1
            raise
        return layout.name, values

    def _sequence(self, layout: FrameLayout, values: dict[str, int]) -> tuple[int, int] | None:
        """The frame's ``tick`` and its modulus (the Command's), which its alive is bound to."""
        modulus = self._tick_modulus.get(layout.name)
        return None if modulus is None else (values[TICK], modulus)

    def _rx_layout(self, msg: can.Message) -> FrameLayout:
        if msg.is_extended_id or msg.is_error_frame or msg.is_fd:
            raise UnknownIdError(f"0x{msg.arbitration_id:X}", "not a classical 11-bit data frame")
        layout = self._rx.get(msg.arbitration_id)
        if layout is None:
            raise UnknownIdError(f"0x{msg.arbitration_id:03X}", f"no frame with this id for {self.node or 'any node'}")
        if msg.is_remote_frame:
            raise BadLengthError(layout.name, "remote frame carries no data")
        return layout

    def resync(self) -> None:
        """Forget every received alive counter: the next frame of each id is accepted as a first."""
        self.alive_check.resync()


def _tick_modulus(layout: FrameLayout) -> int:
    """2^bits of the frame's unsigned ``tick`` from 0; a multiple of 16, or the binding would jump at its wrap."""
    f = next(f for f in layout.fields if f.name == TICK)
    modulus = f.mask + 1
    if f.signed or f.minimum != 0 or f.maximum != f.mask or modulus % ALIVE_MODULUS:
        raise LayoutError(f"frame {layout.name}: its tick must be an unsigned signal of 4 or more bits over its "
                          f"whole range (the alive counter is tick mod {ALIVE_MODULUS})")
    return modulus

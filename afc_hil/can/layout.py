"""Per-frame bit layouts compiled once from a cantools message: the codec's fast path.

The DBC stays the only source of the layout: :func:`compile_layout` reads start bit,
length, signedness and min/max of every signal from the cantools database and refuses
anything it would not encode exactly like cantools (big-endian, scaled or float
signals, multiplexing). A frame's payload (all bytes but the last) is handled as one
little-endian integer ``w``; a signal of length ``n`` at start bit ``s`` is

.. math:: r = \\lfloor w / 2^s \\rfloor \\bmod 2^n,
          \\qquad v = r - 2^n [\\text{signed and } r \\ge 2^{n-1}]

and the last byte is the CRC-8/AUTOSAR (:func:`afc_hil.can.crc.frame_crc`) of the payload.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from operator import index

import cantools.database

from afc_hil.can.crc import frame_crc
from afc_hil.can.errors import BadCrcError, BadLengthError, OutOfRangeError

ALIVE = "alive"
CRC = "crc"


class LayoutError(ValueError):
    """A DBC frame that the bench's codec cannot carry (named in the message)."""


@dataclass(frozen=True)
class SignalField:
    """One integer signal of a payload: bits ``start .. start+length-1`` of ``w``."""

    name: str
    start: int
    length: int
    signed: bool
    minimum: int
    maximum: int

    @property
    def mask(self) -> int:
        """``2^length - 1``."""
        return (1 << self.length) - 1


@dataclass(frozen=True)
class FrameLayout:
    """A frame's payload signals (``alive`` included, ``crc`` excluded) and sizes.

    Parameters
    ----------
    name, frame_id, length : str, int, int
        As in the DBC (``length`` in bytes, the CRC byte included).
    fields : tuple of SignalField
        The payload's signals in DBC order.
    senders, receivers : frozenset of str
        The DBC nodes that send and receive the frame.
    unused_mask : int
        Payload bits no signal covers; they must be zero in a valid frame.
    """

    name: str
    frame_id: int
    length: int
    fields: tuple[SignalField, ...]
    senders: frozenset[str]
    receivers: frozenset[str]
    unused_mask: int

    @property
    def signal_names(self) -> tuple[str, ...]:
        """Names of the payload signals, ``alive`` included."""
        return tuple(f.name for f in self.fields)

    def pack(self, values: Mapping[str, int]) -> bytes:
        """Payload and CRC byte for ``values`` (one int per field, ``alive`` included).

        Raises
        ------
        OutOfRangeError
            A value outside its DBC [min, max] or not an integer; nothing is clipped.
        """
        word = 0
        for f in self.fields:
            value = _as_int(self.name, f.name, values[f.name])
            if not f.minimum <= value <= f.maximum:
                raise OutOfRangeError(
                    self.name, f"{f.name} = {value} outside [{f.minimum}, {f.maximum}]"
                )
            word |= (value & f.mask) << f.start
        payload = word.to_bytes(self.length - 1, "little")
        return payload + bytes((frame_crc(payload),))

    def unpack(self, data: bytes | bytearray) -> dict[str, int]:
        """Checked signal values of ``data`` (``alive`` included, ``crc`` not).

        Raises
        ------
        BadLengthError, BadCrcError, OutOfRangeError
            Wrong length, CRC mismatch, a signal outside [min, max] or a set unused bit.
        """
        if len(data) != self.length:
            raise BadLengthError(self.name, f"{len(data)} data bytes, the DBC says {self.length}")
        payload = data[:-1]
        crc = frame_crc(payload)
        if crc != data[-1]:
            raise BadCrcError(self.name, f"CRC byte 0x{data[-1]:02X}, payload gives 0x{crc:02X}")
        word = int.from_bytes(payload, "little")
        if word & self.unused_mask:
            raise OutOfRangeError(self.name, f"unused payload bits set: 0x{word & self.unused_mask:X}")
        values = {}
        for f in self.fields:
            raw = (word >> f.start) & f.mask
            if f.signed and raw >> (f.length - 1):
                raw -= 1 << f.length
            if not f.minimum <= raw <= f.maximum:
                raise OutOfRangeError(self.name, f"{f.name} = {raw} outside [{f.minimum}, {f.maximum}]")
            values[f.name] = raw
        return values


def _as_int(frame: str, signal: str, value: object) -> int:
    """``value`` as an int (Python or NumPy integer, bool); a float or other type is refused."""
    try:
        return index(value)
    except TypeError:
        raise OutOfRangeError(frame, f"{signal} = {value!r} is not an integer") from None


def compile_layout(message: cantools.database.Message) -> FrameLayout:
    """Compile a cantools message into a :class:`FrameLayout` (checks what the fast path needs).

    Raises
    ------
    LayoutError
        The frame has no 8-bit ``crc`` in its last byte, no 4-bit ``alive`` in the low
        nibble of the byte before it, or a signal that is not a little-endian unscaled integer.
    """
    if message.is_extended_frame or message.is_fd or message.is_multiplexed():
        raise LayoutError(f"frame {message.name}: only classical 11-bit frames without multiplexing")
    by_name = {s.name: s for s in message.signals}
    _require(message, by_name.get(CRC), 8 * (message.length - 1), 8)
    _require(message, by_name.get(ALIVE), 8 * (message.length - 2), 4)
    fields = tuple(_field(message, s) for s in message.signals if s.name != CRC)
    return FrameLayout(
        name=message.name,
        frame_id=message.frame_id,
        length=message.length,
        fields=fields,
        senders=frozenset(message.senders),
        receivers=frozenset(r for s in message.signals for r in s.receivers),
        unused_mask=_unused_mask(fields, message.length),
    )


def _unused_mask(fields: tuple[SignalField, ...], length: int) -> int:
    used = 0
    for f in fields:
        used |= f.mask << f.start
    return ((1 << (8 * (length - 1))) - 1) & ~used


def _require(message: cantools.database.Message, signal, start: int, length: int) -> None:
    if signal is None or signal.start != start or signal.length != length:
        name = CRC if length == 8 else ALIVE
        raise LayoutError(
            f"frame {message.name}: needs a {length}-bit signal {name!r} at start bit {start}"
        )


def _field(message: cantools.database.Message, s) -> SignalField:
    if s.byte_order != "little_endian" or s.is_float or s.scale != 1 or s.offset != 0:
        raise LayoutError(
            f"frame {message.name}: signal {s.name} must be a little-endian integer with scale 1, offset 0"
        )
    lo = -(1 << (s.length - 1)) if s.is_signed else 0
    hi = (1 << (s.length - 1)) - 1 if s.is_signed else (1 << s.length) - 1
    minimum = lo if s.minimum is None else s.minimum
    maximum = hi if s.maximum is None else s.maximum
    if minimum != int(minimum) or maximum != int(maximum) or minimum < lo or maximum > hi:
        raise LayoutError(f"frame {message.name}: signal {s.name} has min/max outside its {s.length} bits")
    return SignalField(s.name, s.start, s.length, s.is_signed, int(minimum), int(maximum))

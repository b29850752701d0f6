"""CRC-8/AUTOSAR (AUTOSAR's CRC-8H2F), the checksum in the last byte of every frame of the bench's DBCs.

Parameters as AUTOSAR's ``Crc_CalculateCRC8H2F``: polynomial 0x2F
(x^8 + x^5 + x^3 + x^2 + x + 1), initial value 0xFF, no reflection, final XOR 0xFF; check
value 0xDF for ASCII ``"123456789"``.

Why not CRC-8 SAE J1850 (polynomial 0x1D, the bench's CRC before): over the frame lengths the
DBCs use (3, 4, 5 and 8 bytes, CRC byte included), J1850 lets some 3-bit errors through (its
Hamming distance there is 3), while 0x2F catches every 1-, 2- and 3-bit error at all four
lengths (Hamming distance 4); docs/rig.md, "CRC", has the counts measured by flipping every
pattern. :func:`crc8_j1850` stays for that comparison (tests/can/test_can_crc.py).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Crc8:
    """A non-reflected CRC-8: ``poly`` (without its x^8 term), ``init``, ``xor_out``."""

    poly: int
    init: int = 0xFF
    xor_out: int = 0xFF

    def table(self) -> tuple[int, ...]:
        """Remainder of ``b · x^8`` modulo the polynomial for every byte ``b`` (MSB first)."""
        return tuple(_table_entry(b, self.poly) for b in range(256))


def _table_entry(byte: int, poly: int) -> int:
    reg = byte
    for _ in range(8):
        reg = ((reg << 1) ^ poly) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg


#: The frames' CRC: CRC-8/AUTOSAR (CRC-8H2F).
CRC8_AUTOSAR = Crc8(poly=0x2F)
#: CRC-8 SAE J1850, kept for comparison only.
CRC8_SAE_J1850 = Crc8(poly=0x1D)

_AUTOSAR_TABLE = CRC8_AUTOSAR.table()
_J1850_TABLE = CRC8_SAE_J1850.table()


def _crc(data: bytes | bytearray | memoryview, params: Crc8, table: tuple[int, ...]) -> int:
    """Table-driven ``reg <- T[reg XOR b]`` over the bytes from ``init``, XORed with ``xor_out``."""
    reg = params.init
    for b in data:
        reg = table[reg ^ b]
    return reg ^ params.xor_out


def crc8_autosar(data: bytes | bytearray | memoryview) -> int:
    """CRC-8/AUTOSAR of ``data`` (the payload bytes before the CRC byte), 0..255.

    Examples
    --------
    >>> hex(crc8_autosar(b"123456789"))
    '0xdf'
    """
    return _crc(data, CRC8_AUTOSAR, _AUTOSAR_TABLE)


def crc8_j1850(data: bytes | bytearray | memoryview) -> int:
    """CRC-8 SAE J1850 of ``data`` (comparison only: the frames use :func:`frame_crc`).

    Examples
    --------
    >>> hex(crc8_j1850(bytes([0xF2, 0x01, 0x83])))
    '0x37'
    """
    return _crc(data, CRC8_SAE_J1850, _J1850_TABLE)


#: The CRC every frame carries in its last byte.
frame_crc = crc8_autosar

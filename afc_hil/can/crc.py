"""CRC-8 SAE J1850, the checksum in the last byte of every frame of the bench's DBCs.

Parameters as AUTOSAR's ``Crc_CalculateCRC8``: polynomial 0x1D
(x^8 + x^4 + x^3 + x^2 + 1), initial value 0xFF, no reflection, final XOR 0xFF.
"""

from __future__ import annotations

CRC8_POLY = 0x1D
CRC8_INIT = 0xFF
CRC8_XOR_OUT = 0xFF


def _table_entry(byte: int) -> int:
    """Remainder of ``byte * x^8`` modulo the polynomial (MSB first)."""
    reg = byte
    for _ in range(8):
        reg = ((reg << 1) ^ CRC8_POLY) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg


CRC8_TABLE: tuple[int, ...] = tuple(_table_entry(b) for b in range(256))


def crc8_j1850(data: bytes | bytearray | memoryview) -> int:
    """CRC-8 SAE J1850 of ``data``.

    Table-driven form of ``reg <- T[reg XOR b]`` over the bytes, with ``reg`` starting
    at 0xFF and the result XORed with 0xFF.

    Parameters
    ----------
    data : bytes-like
        The payload bytes before the CRC byte.

    Returns
    -------
    int
        The CRC, 0..255.

    Examples
    --------
    >>> hex(crc8_j1850(bytes([0xF2, 0x01, 0x83])))
    '0x37'
    """
    reg = CRC8_INIT
    table = CRC8_TABLE
    for b in data:
        reg = table[reg ^ b]
    return reg ^ CRC8_XOR_OUT

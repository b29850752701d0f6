"""CRC-8 SAE J1850: the AUTOSAR check values and a table-free reference."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from afc_hil.can.crc import crc8_j1850


def crc8_by_division(data: bytes) -> int:
    """Reference: polynomial long division of the message bits (MSB first), no table.

    The register starts at 0xFF (the init value folded into the first byte) and the
    remainder is XORed with 0xFF.
    """
    poly = 0x11D  # x^8 + x^4 + x^3 + x^2 + 1, with its x^8 term
    bits = "".join(f"{b:08b}" for b in data)
    remainder = 0xFF
    for bit in bits:
        remainder = (remainder << 1) | 0  # shift in the augmented zero ...
        remainder ^= int(bit) << 8  # ... after adding the message bit at x^8
        if remainder & 0x100:
            remainder ^= poly
    return remainder ^ 0xFF


# AUTOSAR "Specification of CRC Routines", CRC8 (SAE J1850) check values, plus the
# CRC catalogue's check value of "123456789". (0F AA 00 55 gives 0x79 there; 0x11,
# once quoted for it, is the CRC8H2F table's value of 33 22 55 AA BB CC DD EE FF.)
AUTOSAR_CRC8 = [
    ("00000000", 0x59),
    ("F20183", 0x37),
    ("0FAA0055", 0x79),
    ("00FF5511", 0xB8),
    ("3322 55AA BBCC DDEE FF", 0xCB),
    ("926B55", 0x8C),
    ("FFFFFFFF", 0x74),
    (b"123456789".hex(), 0x4B),
]


@pytest.mark.parametrize(("hex_data", "expected"), AUTOSAR_CRC8)
def test_autosar_check_values(hex_data, expected):
    data = bytes.fromhex(hex_data)
    assert crc8_by_division(data) == expected
    assert crc8_j1850(data) == expected


@given(st.binary(max_size=16))
def test_table_matches_division(data):
    assert crc8_j1850(data) == crc8_by_division(data)


@given(st.binary(min_size=1, max_size=7), st.data())
def test_any_single_byte_error_is_detected(data, draw):
    i = draw.draw(st.integers(0, len(data) - 1))
    flip = draw.draw(st.integers(1, 255))
    corrupted = bytearray(data)
    corrupted[i] ^= flip
    assert crc8_j1850(bytes(corrupted)) != crc8_j1850(data)

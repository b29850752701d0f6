"""CRC-8/AUTOSAR (CRC-8H2F): the AUTOSAR check values, a table-free reference, and the reason
for it: every 1-, 2- and 3-bit error in every frame length the DBCs use is caught, which CRC-8
SAE J1850 (the bench's CRC before) does not do."""

import itertools

import cantools.database
import pytest
from hypothesis import given
from hypothesis import strategies as st

from afc_hil.can.crc import crc8_autosar, crc8_j1850, frame_crc
from afc_hil.can.dbc import PLANT_DBCS, dbc_path


def crc8_by_division(data: bytes, poly: int) -> int:
    """Reference: polynomial long division of the message bits (MSB first), no table.

    ``poly`` without its x^8 term; the register starts at 0xFF (the init value folded into the
    first byte) and the remainder is XORed with 0xFF.
    """
    bits = "".join(f"{b:08b}" for b in data)
    remainder = 0xFF
    for bit in bits:
        remainder = (remainder << 1) ^ (int(bit) << 8)
        if remainder & 0x100:
            remainder ^= 0x100 | poly
    return remainder ^ 0xFF


# AUTOSAR "Specification of CRC Routines", CRC8H2F check values, plus the CRC catalogue's
# check value of "123456789" for CRC-8/AUTOSAR.
AUTOSAR_CRC8H2F = [
    ("00000000", 0x12),
    ("F20183", 0xC2),
    ("0FAA0055", 0xC6),
    ("00FF5511", 0x77),
    ("3322 55AA BBCC DDEE FF", 0x11),
    ("926B55", 0x33),
    ("FFFFFFFF", 0x6C),
    (b"123456789".hex(), 0xDF),
]
#: CRC-8 SAE J1850's check values, for the comparison function.
J1850 = [("00000000", 0x59), ("F20183", 0x37), ("3322 55AA BBCC DDEE FF", 0xCB), (b"123456789".hex(), 0x4B)]


@pytest.mark.parametrize(("hex_data", "expected"), AUTOSAR_CRC8H2F)
def test_autosar_check_values(hex_data, expected):
    data = bytes.fromhex(hex_data)
    assert crc8_by_division(data, 0x2F) == expected
    assert crc8_autosar(data) == frame_crc(data) == expected


@pytest.mark.parametrize(("hex_data", "expected"), J1850)
def test_j1850_check_values(hex_data, expected):
    data = bytes.fromhex(hex_data)
    assert crc8_by_division(data, 0x1D) == crc8_j1850(data) == expected


@given(st.binary(max_size=16))
def test_table_matches_division(data):
    assert frame_crc(data) == crc8_by_division(data, 0x2F)


def undetected_errors(crc, n_bytes: int, n_flipped: int) -> int:
    """Patterns of ``n_flipped`` bits over a whole ``n_bytes`` frame (CRC byte included) that
    leave its CRC right, by flipping every pattern."""
    payload = bytes(range(0x31, 0x30 + n_bytes))
    frame = payload + bytes((crc(payload),))
    missed = 0
    for bits in itertools.combinations(range(8 * n_bytes), n_flipped):
        data = bytearray(frame)
        for b in bits:
            data[b // 8] ^= 1 << (b % 8)
        missed += crc(bytes(data[:-1])) == data[-1]
    return missed


def dbc_frame_lengths() -> list[int]:
    return sorted({m.length for p in PLANT_DBCS for m in cantools.database.load_file(str(dbc_path(p))).messages})


def test_the_frame_crc_catches_every_error_of_up_to_three_bits_at_every_dbc_length():
    lengths = dbc_frame_lengths()
    assert lengths == [3, 4, 5, 8]
    for n in lengths:
        assert [undetected_errors(frame_crc, n, w) for w in (1, 2, 3)] == [0, 0, 0], n


def test_j1850_misses_three_bit_errors_the_reason_for_the_switch():
    # as docs/rig.md says: 3 of 2024 (3 bytes), 18 of 4960, 46 of 9880 (the Command), 198 of 41664
    assert [undetected_errors(crc8_j1850, n, 3) for n in dbc_frame_lengths()] == [3, 18, 46, 198]
    assert [undetected_errors(crc8_j1850, 5, w) for w in (1, 2)] == [0, 0]


@given(st.binary(min_size=1, max_size=7), st.data())
def test_any_single_byte_error_is_detected(data, draw):
    i = draw.draw(st.integers(0, len(data) - 1))
    flip = draw.draw(st.integers(1, 255))
    corrupted = bytearray(data)
    corrupted[i] ^= flip
    assert frame_crc(bytes(corrupted)) != frame_crc(data)

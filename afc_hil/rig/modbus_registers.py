"""The tank's Modbus register map as data, and the pure conversions both ends use.

The map itself (the table) is in :mod:`afc_hil.rig.modbus_link`'s docstring; this module
computes the addresses from the number of sensors, checks a command write, packs the
calibration floats into registers and back, and unwraps the 16-bit tick.

Nothing here does I/O or keeps state between calls.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

from pymodbus.constants import ExcCodes

#: A Modbus register holds 16 bits.
REGISTER_MAX = 0xFFFF
#: The tick registers count k modulo 2**16.
TICK_MODULUS = 1 << 16
#: Registers per float64 (big-endian words: the most significant word first).
WORDS_PER_FLOAT = 4
#: Calibration floats one sensor may carry (the encoder needs one, y0; the ADC none).
MAX_FLOATS_PER_SENSOR = 4
#: Most registers one Modbus read may return (function 4: 125).
MAX_READ_REGISTERS = 125
#: Function codes that write (coil 5/15, register 6/16, mask 22, read-write 23).
WRITE_FUNCTIONS = frozenset({5, 6, 15, 16, 22, 23})
#: Function codes of coils and discrete inputs: the tank has none.
BIT_FUNCTIONS = frozenset({1, 2, 5, 15})
#: The command is written as one transfer: function 16 of holding registers 0..2.
WRITE_MULTIPLE_REGISTERS = 16
#: Holding registers: 0 = DAC code, 1 = tick (k mod 2**16), 2 = re-arm flag.
HR_CODE, HR_TICK, HR_REARM = 0, 1, 2
HOLDING_COUNT = 3


@dataclass(frozen=True)
class InputMap:
    """Addresses of the input registers for ``n_sensors`` sensors (the tank: 1).

    Parameters
    ----------
    n_sensors : int
        Raw readings per measurement, at registers ``0 .. n_sensors - 1``; everything after
        them shifts with it, so that the tank (one sensor) has exactly the documented table.
    """

    n_sensors: int

    def __post_init__(self) -> None:
        if not 1 <= self.n_sensors <= self.max_sensors():
            raise ValueError(f"modbus link: n_sensors must be 1..{self.max_sensors()}, got {self.n_sensors}")

    @staticmethod
    def max_sensors() -> int:
        """The most sensors whose calibration block fits one read (1 + 17 n <= 125)."""
        return (MAX_READ_REGISTERS - 1) // (1 + MAX_FLOATS_PER_SENSOR * WORDS_PER_FLOAT)

    @property
    def tick(self) -> int:
        return self.n_sensors

    @property
    def mode(self) -> int:
        return self.n_sensors + 1

    @property
    def watchdog(self) -> int:
        return self.n_sensors + 2

    @property
    def fault(self) -> int:
        return self.n_sensors + 3

    @property
    def overruns(self) -> int:
        return self.n_sensors + 4

    @property
    def rejected(self) -> int:
        return self.n_sensors + 5

    @property
    def measurement_valid(self) -> int:
        return self.n_sensors + 6

    @property
    def measurement_count(self) -> int:
        """Registers one measurement read covers: readings, tick, status, valid flag."""
        return self.n_sensors + 7

    @property
    def calibration_valid(self) -> int:
        return self.n_sensors + 7

    @property
    def calibration_counts(self) -> int:
        """First of ``n_sensors`` registers: how many floats each sensor's calibration has."""
        return self.n_sensors + 8

    @property
    def calibration_floats(self) -> int:
        """First register of the float block (``MAX_FLOATS_PER_SENSOR`` per sensor, 4 words each)."""
        return 2 * self.n_sensors + 8

    @property
    def calibration_count(self) -> int:
        """Registers one calibration read covers: the valid flag, the counts and the floats."""
        return self.size - self.calibration_valid

    @property
    def size(self) -> int:
        return self.calibration_floats + self.n_sensors * MAX_FLOATS_PER_SENSOR * WORDS_PER_FLOAT


def dac_max(dac_bits: int) -> int:
    """The largest code of a ``dac_bits``-bit DAC, 2**bits - 1 (1 <= bits <= 16)."""
    if not 1 <= dac_bits <= 16:
        raise ValueError(f"modbus link: dac_bits must be 1..16 (one register), got {dac_bits}")
    return (1 << dac_bits) - 1


def check_command_write(function_code: int, address: int, values: Sequence[int], code_max: int) -> ExcCodes | None:
    """Why a write to the holding registers is refused, or None when it is one valid command.

    The command is one transfer of function 16 over holding registers 0..2 exactly; any other
    write (function 6, 22, 23, or a part of the block) is ``ILLEGAL_ADDRESS``; a DAC code above
    ``code_max`` or a re-arm flag other than 0/1 is ``ILLEGAL_VALUE``.
    """
    if function_code != WRITE_MULTIPLE_REGISTERS or address != HR_CODE or len(values) != HOLDING_COUNT:
        return ExcCodes.ILLEGAL_ADDRESS
    if values[HR_CODE] > code_max or values[HR_REARM] not in (0, 1):
        return ExcCodes.ILLEGAL_VALUE
    return None


def saturate_u16(count: int) -> int:
    """A non-negative counter as a register: min(count, 65535)."""
    return min(max(int(count), 0), REGISTER_MAX)


def check_u16(name: str, value: int) -> int:
    """``value`` if it is an int that fits a register, else a one-line ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= REGISTER_MAX:
        raise ValueError(f"modbus link: {name} must be an int in 0..65535, got {value!r}")
    return value


def float_words(x: float) -> tuple[int, ...]:
    """A float64 as four registers: its IEEE 754 bytes, big-endian, most significant word first."""
    return struct.unpack(">4H", struct.pack(">d", x))


def words_float(words: Sequence[int]) -> float:
    """The float64 of four big-endian registers (inverse of :func:`float_words`, bit-exact)."""
    return struct.unpack(">d", struct.pack(">4H", *words))[0]


def calibration_words(calibration: Sequence[Sequence[float]], n_sensors: int) -> list[int]:
    """The calibration block after its valid flag: the per-sensor float counts, then the floats
    (each sensor's slot padded with zeros to ``MAX_FLOATS_PER_SENSOR``)."""
    if len(calibration) != n_sensors:
        raise ValueError(f"modbus link: calibration has {len(calibration)} sensors, the link carries {n_sensors}")
    counts, floats = [], []
    for i, values in enumerate(calibration):
        if len(values) > MAX_FLOATS_PER_SENSOR:
            raise ValueError(
                f"modbus link: sensor {i}'s calibration has {len(values)} floats, at most {MAX_FLOATS_PER_SENSOR} fit"
            )
        counts.append(len(values))
        slot = [float(v) for v in values] + [0.0] * (MAX_FLOATS_PER_SENSOR - len(values))
        floats.extend(w for v in slot for w in float_words(v))
    return counts + floats


def calibration_from_words(words: Sequence[int], n_sensors: int) -> tuple[tuple[float, ...], ...]:
    """Inverse of :func:`calibration_words`: per sensor, its floats (bit-exact)."""
    counts, floats = words[:n_sensors], words[n_sensors:]
    slot = MAX_FLOATS_PER_SENSOR * WORDS_PER_FLOAT
    out = []
    for i, count in enumerate(counts):
        if count > MAX_FLOATS_PER_SENSOR:
            raise ValueError(f"modbus link: sensor {i}'s calibration count register says {count} floats")
        starts = range(i * slot, i * slot + count * WORDS_PER_FLOAT, WORDS_PER_FLOAT)
        out.append(tuple(words_float(floats[a : a + WORDS_PER_FLOAT]) for a in starts))
    return tuple(out)


def unwrap_tick(last_k: int | None, tick: int) -> int:
    """The tick index k from its low 16 bits, given the last k seen.

    ``k = last_k + ((tick - last_k) mod 2**16)``: the smallest k > ``last_k`` (or equal when
    the register has not moved) with ``k mod 2**16 == tick``. With no k seen yet, k = tick (a
    run's first measurement is within its first 65536 ticks: 4.5 h at the tank's 4 Hz).
    """
    if last_k is None:
        return tick
    return last_k + ((tick - last_k) % TICK_MODULUS)

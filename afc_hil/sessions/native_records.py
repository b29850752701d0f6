"""The native record assembler: a batch of row ticks as MCAP message records in one C call.

Why it exists: the writer process's Python path (:meth:`.ChannelCodec.encode_rows`, then
:meth:`.McapFile.add_ticks`) costs ~17 ms of CPU per 1000 ticks of the pendulum's IAFC (five
channels, 30 numbers a tick), and with logging on the run waits for it: the writer is the
bound of a logged run's wall time (docs/performance.md, round 6). ``c/session_records.c`` walks
``orjson.dumps`` of a batch once and writes every message's record (head and JSON) into one
buffer, the same bytes as the Python path; what it refuses (a NaN, an inf, a None, a bool, a
string with an escape or a non-ASCII character, a value of the other kind than the channel's
first row had) the Python path writes, so the file is the same either way
(tests/bench/test_native_records.py compares the two on every experiment's ticks and on any
floats).

The library is built into the FMU folder like the fused step (:mod:`plant_emulators.fmu.native_library`)
and loaded once per process; where it cannot be had, or with ``AFC_HIL_NATIVE_RECORDS=0``, the
writer takes the Python path, and :func:`unavailable_reason` says why.
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import orjson

from plant_emulators.fmu.native_library import build_and_load, native_path
from plant_emulators.fmu.stamped import FmuBuildError

__all__ = ["BatchRecords", "library", "library_path", "unavailable_reason"]

SOURCE = Path(__file__).resolve().parent / "c" / "session_records.c"
#: Set to "0" to have the writer take the Python path (an A/B, or to rule the assembler out).
SWITCH = "AFC_HIL_NATIVE_RECORDS"
_REFUSED, _NO_ROOM = -1, -2
#: Record head bytes (opcode, record length, channel id, sequence, log and publish time), and
#: the most bytes a number's text takes (a repr of a double is at most 24 characters).
_HEAD_BYTES, _NUMBER_BYTES = 31, 32


@lru_cache(maxsize=None)
def _load(target: Path) -> tuple[ctypes.CDLL | None, str]:
    """(the library at ``target``, "") or (None, why not), built if missing or stale, loaded once."""
    try:
        lib = build_and_load(target, (SOURCE,), (), (Path(__file__),), "session records")
    except (OSError, FmuBuildError) as exc:
        return None, f"{target}: {exc}"
    fn = lib.afc_session_records
    size_p, u8_p, u16_p, u64_p = (ctypes.POINTER(t) for t in (ctypes.c_size_t, ctypes.c_ubyte, ctypes.c_uint16,
                                                                ctypes.c_uint64))
    fn.argtypes = (ctypes.c_char_p, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_size_t, size_p, u8_p, ctypes.c_char_p,
                   size_p, u16_p, u64_p, ctypes.c_uint32, ctypes.c_void_p, ctypes.c_size_t, u64_p)
    fn.restype = ctypes.c_long
    return lib, ""


def library_path(fmu_dir: Path | None = None) -> Path:
    """``<fmu_dir>/native/session_records.so`` (default folder: the FMUs')."""
    return native_path(fmu_dir, "session_records")


def library(fmu_dir: Path | None = None) -> ctypes.CDLL | None:
    """The assembler's library (built first if needed), or None where it cannot be had or is
    switched off."""
    return None if os.environ.get(SWITCH) == "0" else _load(library_path(fmu_dir))[0]


def unavailable_reason(fmu_dir: Path | None = None) -> str:
    """Why :func:`library` is None ("" when it is available)."""
    if os.environ.get(SWITCH) == "0":
        return f"{SWITCH}=0"
    return _load(library_path(fmu_dir))[1]


@dataclass
class BatchRecords:
    """A session's channels laid out once for the C call: per channel its field count, each
    field's kind (number or string, from the channel's first row) and the JSON key texts.

    Use :meth:`of`, then :meth:`records` per batch.
    """

    fn: object
    n_channels: int
    n_fields: object       # ctypes size_t array
    kinds: object          # ctypes ubyte array
    keys: bytes
    key_lengths: object    # ctypes size_t array
    channel_ids: object    # ctypes uint16 array
    bytes_per_tick: int    # an upper bound of a tick's records' bytes
    #: The call's buffers, allocated for the largest batch so far (zero-filling a fresh one per
    #: batch cost as much as the call).
    _out: object = field(default_factory=lambda: ctypes.create_string_buffer(0), repr=False)
    _ends: object = field(default_factory=lambda: (ctypes.c_uint64 * 0)(), repr=False)
    _log_times: object = field(default_factory=lambda: (ctypes.c_uint64 * 0)(), repr=False)

    @classmethod
    def of(cls, lib: ctypes.CDLL, fields: list[tuple[str, ...]], kinds: list[tuple[bool, ...]],
           keys: list[tuple[bytes, ...]], channel_ids: list[int]) -> "BatchRecords":
        """``fields``, ``kinds`` (True: a string field), ``keys`` (per channel ``b'{"t":'`` and
        each field's ``b',"<field>":'``) and ``channel_ids`` per channel, in a tick's order."""
        pieces = [piece for channel in keys for piece in channel]
        n_fields = [len(f) for f in fields]
        flat_kinds = [int(k) for channel in kinds for k in channel]
        per_tick = sum(_HEAD_BYTES + sum(map(len, k)) + 1 + _NUMBER_BYTES * (n + 1) for k, n in zip(keys, n_fields))
        return cls(lib.afc_session_records, len(fields), (ctypes.c_size_t * len(fields))(*n_fields),
                   (ctypes.c_ubyte * max(1, len(flat_kinds)))(*flat_kinds), b"".join(pieces),
                   (ctypes.c_size_t * len(pieces))(*map(len, pieces)),
                   (ctypes.c_uint16 * len(fields))(*channel_ids), per_tick)

    def records(self, batch: list[tuple[float, tuple]], log_times: list[int],
                first_sequence: int) -> tuple[bytes, list[int]] | None:
        """The batch's message records (tick by tick, channels in order) and each one's end in
        them; None if the Python path must write this batch."""
        try:
            text = orjson.dumps(batch)
        except (TypeError, orjson.JSONEncodeError):  # a numpy scalar, an int beyond 64 bits, ...
            return None
        n_ticks = len(batch)
        n = n_ticks * self.n_channels
        capacity = 2 * len(text) + n_ticks * self.bytes_per_tick
        if capacity > len(self._out) or n > len(self._ends) or n_ticks > len(self._log_times):
            self._grow(capacity, n_ticks)
        out, ends, stamps = self._out, self._ends, self._log_times
        stamps[:n_ticks] = log_times
        written = self.fn(text, len(text), n_ticks, self.n_channels, self.n_fields, self.kinds, self.keys,
                          self.key_lengths, self.channel_ids, stamps, first_sequence, out, capacity, ends)
        if written < 0:  # _REFUSED (capacity is an upper bound: _NO_ROOM would be a bug)
            if written == _NO_ROOM:
                raise RuntimeError(f"session records: {capacity} bytes of room were not enough for {n_ticks} ticks")
            return None
        return ctypes.string_at(out, written), ends[:n]

    def _grow(self, capacity: int, n_ticks: int) -> None:
        """Buffers for batches of up to ``n_ticks`` ticks and ``capacity`` bytes of records."""
        self._out = ctypes.create_string_buffer(max(capacity, len(self._out)))
        ticks = max(n_ticks, len(self._log_times))
        self._ends = (ctypes.c_uint64 * (ticks * self.n_channels))()
        self._log_times = (ctypes.c_uint64 * ticks)()

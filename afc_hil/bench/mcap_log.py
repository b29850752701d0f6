"""MCAP sessions: write a run as JSON-schema channels (readable by Foxglove), read one back.

Writing never happens on the tick path, nor in the run's process. The observer keeps each
tick as the master's value tuples and every few ticks sends a batch down a pipe to a writer
process forked at ``start()``; that process encodes the messages as JSON (a template per
channel) and hands them to the ``mcap`` writer, whose chunk flushes (compression, a write of
up to a megabyte) would stall the loop by milliseconds, on the machine's other core. Chunks
are sized to about ``chunk_seconds`` of experiment time, and the file is flushed to the
operating system after every batch, so a session whose process is killed mid-run stays
readable up to its last complete chunk.

Layout of a session file (design.md, "MCAP session"):

* one metadata record ``afc_hil.session`` with every metadata string of the run (plant,
  controller, conditions, disturbance, seed, actuator limits, the experiment file's text
  under ``experiment_toml``, the versions of the project and its FMUs);
* one JSON-schema channel per recorded channel (``/plant/state``, ``/sensors``,
  ``/reference``, ``/control``, ``/controller/diagnostics``, ...), the schema built from the
  field names and the types of the first tick's values;
* one message per tick per channel, ``{"t": <s>, <field>: <value>, ...}``, with
  ``log_time = publish_time = round(t * 1e9)`` ns of experiment time. Non-finite numbers are
  written as JSON ``null`` (JSON has no NaN) and read back as NaN.
"""

from __future__ import annotations

import gc
import json
import math
import operator
import os
import pickle
import signal
import struct
import threading
import zlib
from collections import defaultdict
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from math import fsum, isfinite
from pathlib import Path

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (
    Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Message, Metadata, MetadataIndex, Schema,
    Statistics, SummaryOffset,
)
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC, CompressionType

from afc_hil import __version__

from .session_data import Message as TickMessage
from .session_data import SessionData

#: Name of the metadata record that holds the run's metadata strings.
METADATA_RECORD = "afc_hil.session"
#: Key the reader adds to the metadata: how much of the file it recovered.
READ_STATUS_KEY = "read_status"

_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
#: Estimated JSON bytes per field (quoted name, colon, a 17-digit float) when sizing chunks.
_BYTES_PER_FIELD = 28
#: Bytes of an MCAP message record around its data (opcode, length, channel, sequence, times).
_MESSAGE_OVERHEAD = 31
_MIN_CHUNK_BYTES = 4 * 1024
_MAX_CHUNK_BYTES = 4 * 1024 * 1024


class SessionFileError(RuntimeError):
    """A session file cannot be read or written; the message names the file."""


# ----------------------------------------------------------------------------- encoding


def _json_value(value: float | int | str | None) -> str:
    """One field value as JSON text: numbers as shortest round-trip repr, NaN/inf as null."""
    if isinstance(value, str):
        return json.dumps(value)
    number = float(value)
    return float.__repr__(number) if math.isfinite(number) else "null"


def _json_string(value: str) -> str:
    """A string field as JSON text; TypeError for anything else (the row takes the general path)."""
    if type(value) is not str:
        raise TypeError(value)
    return json.dumps(value)


@dataclass(frozen=True)
class _RowTemplate:
    """A channel's precompiled JSON text, ``'{"t":%s,"u":%s,"mode":%s}'``, typed from its first row.

    Numbers are written with ``float.__repr__`` and strings with ``json.dumps``, exactly as
    the general encoder writes them; a row it cannot write the same way (a NaN or inf, an int,
    a bool, a field whose type changed) is left to the general encoder.
    """

    template: str
    numbers: Callable[[tuple], tuple] | None  # None: every field is a number
    convert: tuple[Callable[[object], str], ...]

    @classmethod
    def of(cls, fields: tuple[str, ...], first: tuple) -> "_RowTemplate":
        keys = (json.dumps(f).replace("%", "%%") for f in fields)  # a '%' in a name is text
        template = '{"t":%s' + "".join(f",{key}:%s" for key in keys) + "}"
        text = tuple(isinstance(v, str) for v in first)
        numeric = tuple(i for i, is_text in enumerate(text) if not is_text)
        numbers = None if len(numeric) == len(fields) else _values_at(numeric)
        return cls(template, numbers, tuple(_json_string if is_text else float.__repr__ for is_text in text))

    def encode(self, t: float, row: tuple) -> bytes | None:
        """The row as JSON bytes, or None if it needs the general encoder."""
        try:  # fsum: exact, and no numpy overflow warnings for numpy scalars
            if not isfinite(fsum(row if self.numbers is None else self.numbers(row)) + t):
                return None  # a NaN or an inf (or a sum that overflows): nulls to write
            if self.numbers is None:
                return (self.template % (float.__repr__(t), *map(float.__repr__, row))).encode()
            return (self.template % (float.__repr__(t), *map(_call, self.convert, row))).encode()
        except (TypeError, ValueError, OverflowError):  # a non-number, or inf - inf / overflow in fsum
            return None


def _call(convert: Callable[[object], str], value: object) -> str:
    return convert(value)


def _values_at(positions: tuple[int, ...]) -> Callable[[tuple], tuple]:
    """row -> the values at ``positions``, always a tuple."""
    if len(positions) == 1:
        i = positions[0]
        return lambda row: (row[i],)
    return operator.itemgetter(*positions) if positions else (lambda row: ())


@dataclass
class _ChannelCodec:
    """How one channel's messages are encoded: its field names, the JSON key prefixes, and the
    row template (made from the channel's first row)."""

    fields: tuple[str, ...]
    prefixes: tuple[str, ...]
    rows: _RowTemplate | None = None

    @classmethod
    def of(cls, fields: tuple[str, ...]) -> "_ChannelCodec":
        return cls(fields, tuple(f",{json.dumps(f)}:" for f in fields))

    def encode(self, t: float, message: TickMessage) -> bytes:
        """``{"t": t, field: value, ...}`` as compact JSON (NaN and inf as null)."""
        row = {"t": t}
        for f in self.fields:
            row[f] = message[f]
        try:  # the C encoder; it refuses NaN/inf (not JSON), which the slow path writes as null
            return _DUMPS(row).encode()
        except (ValueError, TypeError):
            body = "".join(p + _json_value(message[f]) for p, f in zip(self.prefixes, self.fields))
            return ('{"t":' + _json_value(t) + body + "}").encode()

    def encode_row(self, t: float, row: tuple) -> bytes:
        """The same bytes as :meth:`encode` of ``dict(zip(fields, row))``, through the template."""
        if self.rows is None:
            self.rows = _RowTemplate.of(self.fields, row)
        data = self.rows.encode(t, row)
        return data if data is not None else self.encode(t, dict(zip(self.fields, row)))


_DUMPS = json.JSONEncoder(separators=(",", ":"), allow_nan=False).encode


def json_schema(channel: str, fields: tuple[str, ...], first: TickMessage) -> dict:
    """The JSON schema of a channel: ``t`` (s) and each field, typed from the first tick.

    A field whose first value is a string is ``"type": "string"``; every other field is
    ``"type": ["number", "null"]`` (null stands for NaN or inf).
    """
    props: dict[str, dict] = {"t": {"type": "number", "description": "experiment time (s)"}}
    for f in fields:
        props[f] = {"type": "string"} if isinstance(first[f], str) else {"type": ["number", "null"]}
    return {"title": channel, "type": "object", "properties": props, "required": ["t", *fields]}


# ----------------------------------------------------------------------------- writing


class McapSessionWriter:
    """Observer that writes a run to an MCAP file from a writer process of its own.

    Parameters
    ----------
    path : str or Path
        The ``.mcap`` file to create (its folder must exist).
    chunk_seconds : float
        Experiment time covered by one chunk (a flush to disk); 1 s by default, so a killed
        run loses at most about the last second it recorded.
    compression : {"zstd", "lz4", "none"}
        Chunk compression (Foxglove reads all three).

    Notes
    -----
    ``start`` writes the header and the metadata, then forks the writer process
    (:class:`_WriterProcess`), which encodes the messages as JSON and adds them to the MCAP
    writer on the other core. ``record_rows`` (the master's path) appends the tick's value
    tuples to a batch, ``record`` a copy of its dicts; every ``batch_ticks`` ticks (at most
    half a chunk of experiment time) the batch goes down a pipe. So the tick path never
    encodes, never writes a file and never waits on the writer's lock.
    """

    def __init__(self, path: str | Path, chunk_seconds: float = 1.0, compression: str = "zstd") -> None:
        if not chunk_seconds > 0:
            raise ValueError(f"chunk_seconds must be > 0 s, got {chunk_seconds!r}")
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(_COMPRESSION)}, got {compression!r}")
        self.path = Path(path)
        self.chunk_seconds = float(chunk_seconds)
        self.compression = compression
        self._process: _WriterProcess | None = None
        self._batch: list[tuple[float, object]] = []
        self.batch_ticks = 1
        self.ticks_written = 0

    # Observer protocol ---------------------------------------------------------------

    def start(self, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]]) -> None:
        """Open the file, write the header and the metadata, start the writer process."""
        if self._process is not None:
            raise SessionFileError(f"{self.path}: McapSessionWriter.start called twice")
        bad = {k: type(v).__name__ for k, v in metadata.items() if not isinstance(v, str)}
        if bad:
            raise SessionFileError(f"{self.path}: metadata values must be strings, got {bad}")
        codecs = {name: _ChannelCodec.of(tuple(f)) for name, f in fields.items()}
        try:
            file = open(self.path, "wb")
        except OSError as exc:
            raise SessionFileError(f"cannot create session file {self.path}: {exc.strerror}") from None
        writer = _McapFile(file, _chunk_bytes(codecs, metadata, self.chunk_seconds), _COMPRESSION[self.compression])
        writer.start(profile="", library=f"afc-hil {__version__}")
        writer.add_metadata(METADATA_RECORD, dict(metadata))
        file.flush()
        self.batch_ticks = _batch_ticks(metadata, self.chunk_seconds)
        self._batch = []
        self._process = _WriterProcess.fork(_SessionSink(file, writer, codecs))

    def record(self, t: float, messages: Mapping[str, TickMessage]) -> None:
        """Queue a copy of one tick (the caller may reuse its message dicts)."""
        self._batch.append((t, {name: dict(m) for name, m in messages.items()}))
        if len(self._batch) >= self.batch_ticks:
            self._send()

    def record_rows(self, t: float, rows: tuple[tuple[float | int | str, ...], ...]) -> None:
        """Queue one tick given as value tuples in the order of ``start``'s fields."""
        self._batch.append((t, rows))
        if len(self._batch) >= self.batch_ticks:
            self._send()

    def finish(self) -> None:
        """Send what is queued; the writer process writes it, the summary and the footer.

        Raises
        ------
        SessionFileError
            If the writer process failed (the message names the file and the cause).
        """
        if self._process is None:
            return
        process, self._process = self._process, None
        if self._batch:
            self._send(process)
        problem = process.finish()
        if problem:
            raise SessionFileError(f"{self.path}: writing the session failed: {problem}")

    def _send(self, process: "_WriterProcess | None" = None) -> None:
        process = process or self._process
        if process is None:
            raise SessionFileError(f"{self.path}: a tick was recorded before start() or after finish()")
        process.send(self._batch)
        self.ticks_written += len(self._batch)
        self._batch = []


def _batch_ticks(metadata: Mapping[str, str], chunk_seconds: float) -> int:
    """Ticks per batch: half a chunk of experiment time, at most 32 ticks (the writer's work
    left when the run ends), at least 1."""
    return max(1, min(32, int(0.5 * chunk_seconds / _period_s(metadata))))


def _period_s(metadata: Mapping[str, str]) -> float:
    """The run's controller period from its metadata (0.01 s if absent or not a number)."""
    try:
        period_s = float(metadata.get("period_s", "0.01"))
    except ValueError:
        return 0.01
    return period_s if math.isfinite(period_s) and period_s > 0 else 0.01


class _SessionSink:
    """The writer process's side: ticks in, MCAP messages out (one per tick per channel)."""

    def __init__(self, file, writer: _McapFile, codecs: dict[str, _ChannelCodec]) -> None:
        self.file, self.writer, self.codecs = file, writer, codecs
        self.order = tuple(codecs)  # the channels of a row tick, in start()'s order
        self.channel_ids: dict[str, int] = {}
        self.ticks = 0

    def write(self, batch: list[tuple[float, object]]) -> None:
        """Add every tick of ``batch`` to the MCAP writer, then flush complete chunks to the OS.

        A channel's schema and channel records go in just before its first message.
        """
        add, ids, codecs = self.writer.add_message, self.channel_ids, self.codecs
        for t, payload in batch:
            stamp = round(t * 1e9)
            if isinstance(payload, tuple):
                for name, row in zip(self.order, payload):
                    cid = ids.get(name) or self._register(name, dict(zip(codecs[name].fields, row)))
                    add(cid, stamp, codecs[name].encode_row(t, row), stamp, self.ticks)
            else:
                for name, message in payload.items():
                    cid = ids.get(name) or self._register(name, message)
                    add(cid, stamp, codecs[name].encode(t, message), stamp, self.ticks)
            self.ticks += 1
        self.file.flush()  # complete chunks reach the OS: a killed run keeps them

    def finish(self) -> None:
        """The last chunk, the summary and the footer; close the file."""
        self.writer.finish()
        self.file.close()

    def abandon(self) -> None:
        """The run died without finish(): write out the open chunk, leave the footer off."""
        self.writer.flush()
        self.file.close()

    def _register(self, name: str, first: TickMessage) -> int:
        if name not in self.codecs:
            self.codecs[name] = _ChannelCodec.of(tuple(first))
        schema = json.dumps(json_schema(name, self.codecs[name].fields, first)).encode()
        schema_id = self.writer.register_schema(name, "jsonschema", schema)
        cid = self.channel_ids[name] = self.writer.register_channel(name, "json", schema_id)
        return cid


_FRAME = struct.Struct("<I")  # length of the serialized batch that follows; 0 = finish


def _frame(batch: list) -> bytes:
    """A batch as a frame: its length, then the pickled batch. (Not marshal: it would write a
    numpy scalar, which has the buffer interface, as bytes without a word.)"""
    data = pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL)
    return _FRAME.pack(len(data)) + data


class _WriterProcess:
    """A forked child that owns the session file; the run's process only sends it batches.

    Protocol on the pipe: frames of a 4-byte little-endian length and a serialized list of
    ``(t, rows or messages)`` (:func:`_frame`); a zero length asks for the summary and footer. The child
    answers on a second pipe with ``b"ok"`` or the error that stopped it. If the pipe closes
    without the zero frame (the run's process was killed), the child writes out the chunk in
    progress and exits, leaving a file without footer that :func:`read_session` recovers.
    """

    def __init__(self, pid: int, to_child: int, from_child: int) -> None:
        self.pid, self._to_child, self._from_child = pid, to_child, from_child
        self._broken = False
        self.exit_status: int | None = None
        # Reaps the child whenever it exits (it blocks in waitpid, holding no lock), so the
        # run never waits for the kernel to tear down the child's memory.
        self._reaper = threading.Thread(target=self._reap, name="mcap-writer-reaper", daemon=True)
        self._reaper.start()

    @classmethod
    def fork(cls, sink: _SessionSink) -> "_WriterProcess":
        data_r, data_w = os.pipe()
        status_r, status_w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: never returns into the caller's code
            code = 1
            try:
                os.close(data_w)
                os.close(status_r)
                code = _serve(sink, data_r, status_w)
            finally:
                os._exit(code)
        os.close(data_r)
        os.close(status_w)
        sink.file.close()  # the child owns the file now (the parent flushed it before the fork)
        return cls(pid, data_w, status_r)

    def send(self, batch: list) -> None:
        """Send one batch; if the child has died, keep going (finish() reports why)."""
        if self._broken:
            return
        self._write(_frame(batch))

    def finish(self) -> str:
        """Ask for the footer and wait for the child's answer (given once the file is closed);
        ``""`` or what went wrong."""
        self._write(_FRAME.pack(0))
        os.close(self._to_child)
        with open(self._from_child, "rb") as answer:
            text = answer.read().decode("utf-8", "replace")
        if text == "ok":
            return ""
        self._reaper.join()
        return text or f"the writer process exited with status {self.exit_status}"

    def _reap(self) -> None:
        self.exit_status = os.waitpid(self.pid, 0)[1]

    def _write(self, frame: bytes) -> None:
        view = memoryview(frame)
        try:
            while view and not self._broken:
                view = view[os.write(self._to_child, view):]
        except BrokenPipeError:
            self._broken = True


def _serve(sink: _SessionSink, data_r: int, status_w: int) -> int:
    """The child's loop: batches in until the zero frame (or the end of the pipe), then exit."""
    gc.disable()  # a collection here could run finalizers of the parent's objects
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the run; the run then calls finish()
    answer, code = b"ok", 0
    try:
        with open(data_r, "rb") as pipe:
            while True:
                head = pipe.read(_FRAME.size)
                if len(head) < _FRAME.size:
                    sink.abandon()
                    break
                (size,) = _FRAME.unpack(head)
                if size == 0:
                    sink.finish()
                    break
                sink.write(pickle.loads(pipe.read(size)))
    except BaseException as exc:  # reported to the parent by finish()
        answer, code = repr(exc).encode("utf-8", "replace"), 1
    try:
        os.write(status_w, answer)
    finally:
        os.close(status_w)
    return code


def _chunk_bytes(codecs: Mapping[str, _ChannelCodec], metadata: Mapping[str, str], seconds: float) -> int:
    """Chunk size for ~``seconds`` of experiment: estimated bytes per tick × ticks."""
    period_s = _period_s(metadata)
    per_tick = sum(_MESSAGE_OVERHEAD + 2 + _BYTES_PER_FIELD * (1 + len(c.fields)) for c in codecs.values())
    ticks = max(1, round(seconds / period_s))
    return int(min(_MAX_CHUNK_BYTES, max(_MIN_CHUNK_BYTES, per_tick * ticks)))


# ----------------------------------------------------------------------------- the MCAP file


_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel id, sequence, log and publish time


class _McapFile:
    """The MCAP writer of the session files: the records and layout of ``mcap.writer.Writer``
    (mcap 1.6, its defaults: chunked, every index, summary with statistics and offsets, CRCs
    on chunks and summary), byte for byte, but ``add_message`` packs a message record with one
    ``struct`` call instead of building record objects (about 0.5 µs instead of 4 µs).

    Parameters
    ----------
    stream : binary file
    chunk_size : int
        A chunk is closed when its uncompressed records exceed this many bytes.
    compression : CompressionType
    """

    def __init__(self, stream, chunk_size: int, compression: CompressionType) -> None:
        self._stream, self._chunk_size, self._compression = stream, chunk_size, compression
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._stats = Statistics(attachment_count=0, channel_count=0, channel_message_counts=defaultdict(int),
                                 chunk_count=0, message_count=0, message_start_time=0, message_end_time=0,
                                 metadata_count=0, schema_count=0)
        self._new_chunk()

    def start(self, profile: str = "", library: str = "") -> None:
        """The magic and the header record."""
        self._stream.write(MCAP0_MAGIC)
        self._write(Header(profile, library))

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record in the data section, indexed in the summary."""
        offset = self._stream.tell()
        size = self._write(Metadata(name=name, metadata=data))
        self._stats.metadata_count += 1
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=size, name=name))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A schema record in the open chunk (and the summary); its id."""
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._stats.schema_count += 1
        self._add_to_chunk(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        """A channel record in the open chunk (and the summary); its id."""
        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata={})
        self._channels.append(channel)
        self._stats.channel_count += 1
        self._add_to_chunk(channel)
        return channel.id

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int) -> None:
        """One message record appended to the open chunk; the chunk is closed when full."""
        stats = self._stats
        if stats.message_count == 0 or log_time < stats.message_start_time:
            stats.message_start_time = log_time
        if log_time > stats.message_end_time:
            stats.message_end_time = log_time
        stats.message_count += 1
        stats.channel_message_counts[channel_id] += 1
        if self._n_messages == 0 or log_time < self._start_time:
            self._start_time = log_time
        if log_time > self._end_time:
            self._end_time = log_time
        self._n_messages += 1
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = []
        index += (log_time, self._size)
        self._parts.append(_MESSAGE_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence, log_time,
                                              publish_time))
        self._parts.append(data)
        self._size += _MESSAGE_HEAD.size + len(data)
        if self._size > self._chunk_size:
            self._close_chunk()

    def flush(self) -> None:
        """Close the open chunk (if it has messages) and flush the stream (no footer)."""
        self._close_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """The last chunk, the data end, the summary (schemas, channels, statistics, indexes,
        offsets), the footer with the summary's CRC, and the closing magic."""
        self._close_chunk()
        self._write(DataEnd(0))
        summary_start = self._stream.tell()
        builder, offsets = RecordBuilder(), []
        groups = ((Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                  (Opcode.STATISTICS, [self._stats]), (Opcode.CHUNK_INDEX, self._chunk_indexes),
                  (Opcode.ATTACHMENT_INDEX, []), (Opcode.METADATA_INDEX, self._metadata_indexes))
        for opcode, records in groups:
            start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=builder.count - start))
        offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start), zlib.crc32(summary))
        self._stream.write(summary)
        self._write(Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc))
        self._stream.write(MCAP0_MAGIC)

    def _new_chunk(self) -> None:
        self._parts: list[bytes] = []
        self._size = 0
        self._index: dict[int, list[int]] = {}  # channel -> log_time, offset, log_time, offset, ...
        self._n_messages = self._start_time = self._end_time = 0

    def _add_to_chunk(self, record) -> None:
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._parts.append(data)
        self._size += len(data)
        if self._size > self._chunk_size:
            self._close_chunk()

    def _close_chunk(self) -> None:
        if self._n_messages == 0:
            return
        self._stats.chunk_count += 1
        data = b"".join(self._parts)
        packed, name = _compress(data, self._compression)
        chunk = Chunk(compression=name, data=packed, message_start_time=self._start_time,
                      message_end_time=self._end_time, uncompressed_crc=zlib.crc32(data), uncompressed_size=len(data))
        chunk_start = self._stream.tell()
        chunk_length = self._write(chunk)
        index_start = self._stream.tell()
        records = [_message_index(channel_id, index) for channel_id, index in self._index.items()]
        index_offsets, offset = {}, index_start
        for channel_id, record in zip(self._index, records):
            index_offsets[channel_id] = offset
            offset += len(record)
        self._stream.write(b"".join(records))
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=chunk.message_start_time, message_end_time=chunk.message_end_time,
            chunk_start_offset=chunk_start, chunk_length=chunk_length, message_index_offsets=index_offsets,
            message_index_length=self._stream.tell() - index_start, compression=name,
            compressed_size=len(packed), uncompressed_size=len(data)))
        self._new_chunk()

    def _write(self, record) -> int:
        """Write one record to the stream; its length in bytes."""
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._stream.write(data)
        return len(data)


def _message_index(channel_id: int, entries: list[int]) -> bytes:
    """A message index record (``mcap.records.MessageIndex.write``'s bytes) from the flat
    list ``[log_time, offset, log_time, offset, ...]``, packed in one call."""
    body = struct.pack(f"<HI{len(entries)}Q", channel_id, 8 * len(entries), *entries)
    return struct.pack("<BQ", Opcode.MESSAGE_INDEX, len(body)) + body


def _compress(data: bytes, compression: CompressionType) -> tuple[bytes, str]:
    """A chunk's records compressed as ``mcap.writer.Writer`` does, and the compression's name."""
    if compression == CompressionType.ZSTD:
        return zstandard.compress(data), "zstd"
    if compression == CompressionType.LZ4:
        return lz4.frame.compress(data), "lz4"
    return data, ""


# ----------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class ReadStatus:
    """How much of a session file was recovered.

    Attributes
    ----------
    complete : bool
        The file ended with its footer (the run finished normally).
    ticks : int
        Complete ticks recovered (every channel present).
    duration_s : float
        Experiment time of the last recovered tick.
    bytes_read, file_bytes : int
        Where reading stopped, and the file's size.
    problem : str
        Why reading stopped early ("" for a complete file).
    """

    complete: bool
    ticks: int
    duration_s: float
    bytes_read: int
    file_bytes: int
    problem: str = ""

    def describe(self) -> str:
        """One line for the user: complete, or truncated with what was recovered."""
        head = f"{self.ticks} ticks, {self.duration_s:.3f} s of experiment"
        if self.complete:
            return f"complete ({head})"
        return (f"truncated: recovered {head} from the first {self.bytes_read} of {self.file_bytes} bytes"
                f" (the rest was never flushed: {self.problem})")


#: What a cut-off file raises inside the mcap reader (a short read, a bad length, a partial
#: compressed frame, a chunk whose CRC does not match).
_TRUNCATION_ERRORS = (McapError, struct.error, ValueError, EOFError, RuntimeError, MemoryError, UnicodeDecodeError)


class _Collector:
    """Gathers schemas, channels, messages and metadata from a record stream."""

    def __init__(self) -> None:
        self.schemas: dict[int, dict] = {}
        self.topics: dict[int, str] = {}
        self.rows: dict[str, list[dict]] = {}
        self.metadata: dict[str, str] = {}

    def add(self, record: object) -> None:
        if isinstance(record, Schema):
            self.schemas[record.id] = json.loads(record.data) if record.data else {}
        elif isinstance(record, Channel):
            self.topics[record.id] = record.topic
            self.rows.setdefault(record.topic, [])
        elif isinstance(record, Message):
            self.rows[self.topics[record.channel_id]].append(json.loads(record.data))
        elif isinstance(record, Metadata) and record.name == METADATA_RECORD:
            self.metadata.update(record.metadata)

    def field_types(self, topic: str) -> dict[str, str]:
        cid = next(c for c, name in self.topics.items() if name == topic)
        props = self.schemas.get(cid, {}).get("properties", {})
        return {f: ("string" if p.get("type") == "string" else "number") for f, p in props.items()}


def read_session_status(path: str | Path) -> tuple[SessionData, ReadStatus]:
    """Read a session file, complete or truncated, into :class:`SessionData`.

    A file cut short (a killed process: no footer, no summary, maybe half a chunk) is read
    with the stream reader up to the last record that is whole; the ticks recovered are those
    every channel has (channels are trimmed to the shortest).

    Raises
    ------
    SessionFileError
        If the file does not exist or is not an MCAP file written by the bench.
    """
    path = Path(path)
    try:
        f = open(path, "rb")
    except OSError as exc:
        raise SessionFileError(f"cannot open session {path}: {exc.strerror}") from None
    collector, complete, problem = _Collector(), False, ""
    with f:
        file_bytes = path.stat().st_size
        reader = StreamReader(f, validate_crcs=True)
        bytes_read = 0
        try:
            for record in reader.records:
                collector.add(record)
                bytes_read = f.tell()  # the end of the last whole record
                complete = complete or isinstance(record, Footer)
        except _TRUNCATION_ERRORS as exc:
            if not collector.metadata and not collector.rows:
                raise SessionFileError(f"{path} is not a readable MCAP session: {exc}") from None
            problem = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        bytes_read = file_bytes if complete else bytes_read
    data = _to_session(collector)
    status = _status(data, complete, bytes_read, file_bytes, problem)
    data.metadata[READ_STATUS_KEY] = status.describe()
    return data, status


def read_session(path: str | Path) -> SessionData:
    """Read any session the bench wrote (truncated ones included) into :class:`SessionData`.

    The metadata gets one extra key, ``read_status``, saying whether the file was complete
    or how much of a truncated one was recovered (:meth:`ReadStatus.describe`).
    """
    return read_session_status(path)[0]


def write_session(data: SessionData, path: str | Path, chunk_seconds: float = 1.0) -> None:
    """Write a :class:`SessionData` (e.g. one recorded in memory) to ``path`` as a session.

    Replays its ticks through :class:`McapSessionWriter`, so the file is the same as one
    written live. Every channel must have the same ticks (``t``).
    """
    names = list(data.channels)
    fields = {n: tuple(f for f in data.channels[n] if f != "t") for n in names}
    n_ticks = {len(data.channels[n]["t"]) for n in names}
    if len(n_ticks) > 1:
        raise ValueError(f"channels have different numbers of ticks: {sorted(n_ticks)}")
    meta = {k: v for k, v in data.metadata.items() if k != READ_STATUS_KEY}
    writer = McapSessionWriter(path, chunk_seconds=chunk_seconds)
    writer.start(meta, fields)
    try:
        t = data.channels[names[0]]["t"] if names else ()
        for k, t_k in enumerate(t):
            writer.record(float(t_k), {n: {f: _scalar(data.channels[n][f][k]) for f in fields[n]} for n in names})
    finally:
        writer.finish()


def _scalar(value: object) -> float | str:
    return value if isinstance(value, str) else float(value)


def _to_session(collector: _Collector) -> SessionData:
    lengths = [len(rows) for rows in collector.rows.values()]
    n = min(lengths) if lengths else 0
    channels = {}
    for topic, rows in collector.rows.items():
        types = collector.field_types(topic)
        cols: dict[str, np.ndarray] = {}
        for f, kind in types.items():
            values = [row[f] for row in rows[:n]]
            cols[f] = (np.asarray(values, dtype=object) if kind == "string"
                       else np.asarray([np.nan if v is None else v for v in values], dtype=float))
        channels[topic] = cols
    return SessionData(channels, dict(collector.metadata))


def _status(data: SessionData, complete: bool, bytes_read: int, file_bytes: int, problem: str) -> ReadStatus:
    ticks, duration = 0, 0.0
    for cols in data.channels.values():
        t = cols.get("t")
        if t is not None and len(t):
            ticks, duration = len(t), float(t[-1])
            break
    return ReadStatus(complete, ticks, duration, bytes_read, file_bytes, "" if complete else problem or "no footer")

"""The MCAP record writer of the session files: ``mcap.writer.Writer``'s bytes, for less time.

Why it exists: the writer process adds one message per channel per tick (seven a tick in a rig
run). ``mcap.writer.Writer.add_message`` builds a ``Message`` record object, a
``RecordBuilder`` and a message-index entry object for each, about 3.1 µs per message;
:meth:`McapFile.add_message` packs the record with one ``struct`` call and keeps the index as a
flat list, about 0.8 µs. (``benchmarks/mcap_writer.py`` measures both on the same messages,
chunk compression included: 3.3 µs against 1.0 µs on this project's 2-core machine.) At
3.1 µs a message the writer process was the bottleneck of the bench's ≥ 200× real-time
target with logging on.
:meth:`McapFile.add_ticks` adds a batch of ticks' messages a run at a time (one ``struct``
pack of all their record heads, the index and the statistics by list slices), the same bytes
as :meth:`~McapFile.add_message` called for each.

Everything but the message records is mcap's own: the record classes of ``mcap.records``
written through its ``RecordBuilder``, and the layout of ``Writer`` (mcap 1.6 with its
defaults: chunked, every index, a summary with statistics and offsets, CRCs on chunks and
summary). tests/bench/test_mcap_log.py checks the files byte for byte against ``Writer``'s.
"""

from __future__ import annotations

import struct
import zlib
from bisect import bisect_right
from collections import defaultdict
from collections.abc import Callable
from functools import lru_cache
from itertools import accumulate, chain, repeat
from operator import add, sub

import lz4.frame
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata, MetadataIndex, Schema, Statistics, SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC, CompressionType

__all__ = ["COMPRESSION", "McapFile"]

#: Chunk compressions by name (Foxglove reads all three).
COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}

_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel id, sequence, log and publish time


class McapFile:
    """Writes an MCAP file record by record, as ``mcap.writer.Writer`` would, byte for byte.

    Parameters
    ----------
    stream : binary file
    chunk_size : int
        A chunk is closed when its uncompressed records exceed this many bytes.
    compression : CompressionType
    zstd_level : int
        The zstd level of the chunks; 3 (zstandard's default) is ``mcap.writer.Writer``'s.
    """

    def __init__(self, stream, chunk_size: int, compression: CompressionType, zstd_level: int = 3) -> None:
        self._stream, self._chunk_size, self._compression = stream, chunk_size, compression
        self._zstd_level = zstd_level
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

    def add_ticks(self, channel_ids: tuple[int, ...], log_times: list[int], columns: list[list[bytes]],
                  first_sequence: int) -> None:
        """For each tick ``i`` and each channel ``c`` in order, :meth:`add_message`
        ``(channel_ids[c], log_times[i], columns[c][i], log_times[i], first_sequence + i)``: the
        same bytes, added a run of messages at a time (the writer process's path for a batch
        of row ticks; a message at a time cost ~0.9 µs, most of it bookkeeping).

        ``columns[c]`` holds channel ``c``'s messages, one per tick.
        """
        width = len(channel_ids)
        datas = list(chain.from_iterable(zip(*columns)))  # message order: tick by tick, channels in order
        if len(datas) != width * len(log_times):
            raise ValueError(f"add_ticks: {len(datas)} messages for {len(log_times)} ticks of {width} channels")
        ids, times = _per_message(channel_ids, log_times)
        sequences = list(chain.from_iterable(repeat(first_sequence + i, width) for i in range(len(log_times))))
        lengths = list(map(len, datas))
        step = _MESSAGE_HEAD.size

        def put(start: int, end: int) -> None:  # each message's head packed, then its data
            heads = _message_heads(end - start).pack(*_head_fields(lengths[start:end], ids[start:end],
                                                                   sequences[start:end], times[start:end]))
            self._parts.extend(chain.from_iterable(zip(
                [heads[i:i + step] for i in range(0, len(heads), step)], datas[start:end])))

        self._add_in_runs(ids, times, list(map(add, lengths, repeat(step))), put, width)

    def add_records(self, channel_ids: tuple[int, ...], log_times: list[int], records: bytes, ends: list[int]) -> None:
        """Message records made elsewhere (:mod:`.native_records`), tick by tick and channels in
        order as :meth:`add_ticks` adds them, ``ends[k]`` the end of the ``k``-th in ``records``:
        the same chunks, index and statistics as :meth:`add_ticks` of their messages."""
        width = len(channel_ids)
        if len(ends) != width * len(log_times):
            raise ValueError(f"add_records: {len(ends)} records for {len(log_times)} ticks of {width} channels")
        ids, times = _per_message(channel_ids, log_times)
        starts = [0, *ends[:-1]]

        def put(start: int, end: int) -> None:  # the records as they are, in one slice
            self._parts.append(records[starts[start]:ends[end - 1]])

        self._add_in_runs(ids, times, list(map(sub, ends, starts)), put, width)

    def _add_in_runs(self, ids: list[int], times: list[int], sizes: list[int], put: Callable[[int, int], None],
                     width: int) -> None:
        """Messages of ``sizes[k]`` bytes of record each (channel ``ids[k]``, log time ``times[k]``)
        into the open chunk a run at a time: each run up to and with the message that fills the
        chunk, which is then closed, as :meth:`add_message` closes it. ``put(start, end)`` appends
        messages ``start..end-1``'s records to the chunk's parts."""
        start = 0
        while start < len(sizes):
            offsets = list(accumulate(sizes[start:], initial=self._size))  # the chunk's size before each
            n = bisect_right(offsets, self._chunk_size, lo=1)  # the first message that overfills, plus one
            full = n < len(offsets)
            end = start + n if full else len(sizes)
            put(start, end)
            self._index_run(ids, times, offsets, start, end, width)
            self._count(times[start:end], end - start)
            self._size = offsets[end - start]
            if full:
                self._close_chunk()
            start = end

    def _index_run(self, ids: list[int], times: list[int], offsets: list[int], start: int, end: int,
                   width: int) -> None:
        """Each channel's (log time, offset) pairs of messages ``start..end-1``, channels
        entered in the index in the order of their first message (as add_message does)."""
        counts = self._stats.channel_message_counts
        for first in range(start, min(start + width, end)):
            channel_id = ids[first]
            stamps = times[first:end:width]
            pairs = [0] * (2 * len(stamps))
            pairs[0::2] = stamps
            pairs[1::2] = offsets[first - start:end - start:width]
            index = self._index.get(channel_id)
            if index is None:
                index = self._index[channel_id] = []
            index += pairs
            counts[channel_id] += len(stamps)

    def _count(self, run_times: list[int], n: int) -> None:
        """The statistics' and the open chunk's message counts and time range, for ``n`` messages."""
        stats, first, last = self._stats, min(run_times), max(run_times)
        if stats.message_count == 0 or first < stats.message_start_time:
            stats.message_start_time = first
        stats.message_end_time = max(stats.message_end_time, last)
        stats.message_count += n
        if self._n_messages == 0 or first < self._start_time:
            self._start_time = first
        self._end_time = max(self._end_time, last)
        self._n_messages += n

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
        packed, name = _compress(data, self._compression, self._zstd_level)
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


def _per_message(channel_ids: tuple[int, ...], log_times: list[int]) -> tuple[list[int], list[int]]:
    """Each message's channel id and log time, tick by tick and channels in order."""
    width = len(channel_ids)
    return list(channel_ids) * len(log_times), list(chain.from_iterable(repeat(t, width) for t in log_times))


@lru_cache(maxsize=512)
def _message_heads(n: int) -> struct.Struct:
    """The layout of ``n`` message record heads in a row."""
    return struct.Struct("<" + "BQHIQQ" * n)


def _head_fields(lengths: list[int], ids: list[int], sequences: list[int], times: list[int]) -> list[int]:
    """The fields of each message's record head, head after head: opcode, record length,
    channel, sequence, log time and publish time (the same: the writer's messages are stamped
    once)."""
    fields = [Opcode.MESSAGE] * (6 * len(lengths))
    fields[1::6] = list(map(add, lengths, repeat(22)))
    fields[2::6] = ids
    fields[3::6] = sequences
    fields[4::6] = times
    fields[5::6] = times
    return fields


def _message_index(channel_id: int, entries: list[int]) -> bytes:
    """A message index record (``mcap.records.MessageIndex.write``'s bytes) from the flat
    list ``[log_time, offset, log_time, offset, ...]``, packed in one call."""
    body = struct.pack(f"<HI{len(entries)}Q", channel_id, 8 * len(entries), *entries)
    return struct.pack("<BQ", Opcode.MESSAGE_INDEX, len(body)) + body


def _compress(data: bytes, compression: CompressionType, zstd_level: int) -> tuple[bytes, str]:
    """A chunk's records compressed as ``mcap.writer.Writer`` does (at its zstd level 3, or
    another), and the compression's name."""
    if compression == CompressionType.ZSTD:
        return zstandard.compress(data, zstd_level), "zstd"
    if compression == CompressionType.LZ4:
        return lz4.frame.compress(data), "lz4"
    return data, ""

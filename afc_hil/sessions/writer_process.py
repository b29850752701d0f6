"""The session's writer process: a child that owns the file, fed batches down a pipe.

The run's process never encodes a message nor writes the file: it sends batches of ticks
(value tuples from ``RowObserver.record_rows``, or message dicts) to a writer process handed
the session by the writer server when the session starts (:mod:`.writer_server`, started by
:mod:`.processes`: never a fork of the run's process, which has threads). The writer
(:func:`serve`) writes the header and the metadata, encodes the ticks as JSON
(:mod:`.encoding`) and adds them to the file (:class:`.mcap_file.McapFile`) on the machine's
other core, so neither the encoding nor a chunk flush (compression, a write of up to a
megabyte) stalls the loop. A writer whose session ended on its finish() waits, warm, for the
server's next session (:mod:`.writer_server` says why).

The file is written under a temporary name (:func:`.atomic.partial_path`) and renamed to the
session's name when the writer is done with it, so the session's name only ever holds a file
that ends on a whole record.

Pipe protocol (``multiprocessing`` connections: a length, then the bytes): the first message
is the pickled :class:`SessionPlan`, each next one a pickled list of ``(t, rows or
messages)``; an empty message asks for the summary and the footer. The writer
answers on a second pipe with ``b"ok"`` or the error that stopped it. If the data pipe
closes without the empty message (the run's process was killed: only that process holds the
pipe's writing end), the writer writes out the chunk in progress, renames the file and exits,
leaving a session without footer that ``read_session`` recovers. Ctrl-C is ignored by the
writer: the run's process decides (it calls ``finish``).
"""

from __future__ import annotations

import atexit
import json
import os
import pickle
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Mapping

from afc_hil.sessions import native_records
from afc_hil.sessions.encoding import ChannelCodec, json_schema
from afc_hil.sessions.mcap_file import COMPRESSION, McapFile
from afc_hil.sessions.native_records import BatchRecords
from afc_hil.sessions.rows import Message as TickMessage

__all__ = ["ABANDONED", "FAILED", "FINISHED", "SessionPlan", "SessionSink", "WriterProcess", "serve"]

#: The zstd level of a session's chunks: 1, not zstandard's default 3 (``mcap.writer.Writer``'s).
#: On the bench's JSON it is both faster and smaller: the writer's CPU 17.0 -> 16.0 ms per 1000
#: ticks, the pendulum IAFC's session 292 -> 278 kB, the cart-pole's 683 -> 636 kB. Any level
#: reads alike (the level is not in the file).
SESSION_ZSTD_LEVEL = 1


@dataclass(frozen=True)
class SessionPlan:
    """What the writer process needs to write a session.

    Attributes
    ----------
    path : Path
        The session's name (where the file is renamed to).
    temporary : Path
        Where it is written meanwhile (same folder).
    chunk_bytes : int
        Uncompressed bytes of a chunk.
    compression : str
        A key of :data:`.mcap_file.COMPRESSION`.
    library : str
        The header's library string.
    metadata_name : str
        The metadata record's name.
    metadata : mapping of str to str
    fields : mapping of str to tuple of str
        Each channel's field names, in the order of a row tick's value tuples.
    """

    path: Path
    temporary: Path
    chunk_bytes: int
    compression: str
    library: str
    metadata_name: str
    metadata: Mapping[str, str]
    fields: Mapping[str, tuple[str, ...]]

    def open_sink(self) -> "SessionSink":
        """Create the temporary file; write the header and the metadata."""
        file = open(self.temporary, "wb")
        writer = McapFile(file, self.chunk_bytes, COMPRESSION[self.compression], zstd_level=SESSION_ZSTD_LEVEL)
        writer.start(profile="", library=self.library)
        writer.add_metadata(self.metadata_name, dict(self.metadata))
        file.flush()
        return SessionSink(file, writer, {name: ChannelCodec.of(tuple(f)) for name, f in self.fields.items()})


class SessionSink:
    """The writer process's side: ticks in, MCAP messages out (one per tick per channel).

    Parameters
    ----------
    file : binary file
        The session file (header and metadata already written and flushed).
    writer : McapFile
        The record writer on ``file``.
    codecs : dict of str to ChannelCodec
        One codec per channel, in the order of a row tick's value tuples.
    """

    def __init__(self, file, writer: McapFile, codecs: dict[str, ChannelCodec]) -> None:
        self.file, self.writer, self.codecs = file, writer, codecs
        self.order = tuple(codecs)  # the channels of a row tick, in start()'s order
        self.channel_ids: dict[str, int] = {}
        self.ticks = 0
        self._native: BatchRecords | bool | None = None  # None: not looked for yet; False: none

    def write(self, batch: list[tuple[float, object]]) -> None:
        """Add every tick of ``batch`` to the MCAP writer, then flush complete chunks to the OS.

        A channel's schema and channel records go in just before its first message. A batch of
        row ticks (the master's) is encoded a channel at a time (:meth:`.ChannelCodec.encode_rows`),
        then added a run of messages at a time (:meth:`.McapFile.add_ticks`): the same records in
        the same order as message by message. The session's first tick registers the channels
        and types their rows on that path; the native assembler (:meth:`_native_rows`) then
        takes the rest of the first batch and the next ones (until round 8 the Python path wrote
        the whole first batch).
        """
        n = len(self.order)
        if len(self.channel_ids) < n and self._all_rows(batch):  # the first tick registers the channels
            self._write_rows(batch[:1])
            batch = batch[1:]
        if not batch or (len(self.channel_ids) == n and type(batch[0][1]) is tuple and self._native_rows(batch)):
            pass  # the native assembler checked that every payload is a tick's rows
        elif self._all_rows(batch):
            self._write_rows(batch)
        else:
            self._write_ticks(batch)
        self.file.flush()  # complete chunks reach the OS: a killed run keeps them

    def _all_rows(self, batch: list[tuple[float, object]]) -> bool:
        """Whether every tick of a non-empty ``batch`` is a value tuple per channel."""
        n = len(self.order)
        return bool(batch) and all(type(payload) is tuple and len(payload) == n for _, payload in batch)

    def _write_rows(self, batch: list[tuple[float, tuple]]) -> None:
        codecs, order = self.codecs, self.order
        ts = [t for t, _ in batch]
        channels = tuple(zip(*(payload for _, payload in batch)))  # per channel, its rows
        columns = [codecs[name].encode_rows(ts, list(rows)) for name, rows in zip(order, channels)]
        if len(self.channel_ids) < len(order):
            self._write_first_tick(batch[0], tuple(column[0] for column in columns))
            ts, columns = ts[1:], [column[1:] for column in columns]
        ids = tuple(self.channel_ids[name] for name in order)
        self.writer.add_ticks(ids, [round(t * 1e9) for t in ts], columns, self.ticks)
        self.ticks += len(ts)

    def _native_rows(self, batch: list[tuple[float, tuple]]) -> bool:
        """The batch's records by the native assembler (:mod:`.native_records`); False if it is
        not available or refused the batch (the Python path writes it, the same bytes)."""
        if self._native is None:
            self._native = self._batch_records() or False
        if self._native is False:
            return False
        stamps = [round(t * 1e9) for t, _ in batch]
        made = self._native.records(batch, stamps, self.ticks)
        if made is None:
            return False
        self.writer.add_records(tuple(self.channel_ids[name] for name in self.order), stamps, *made)
        self.ticks += len(batch)
        return True

    def _batch_records(self) -> "BatchRecords | None":
        """The native assembler laid out for this session's channels (their first rows typed
        them), or None where it cannot be had."""
        lib = native_records.library()
        codecs = [self.codecs[name] for name in self.order]
        if lib is None or any(codec.rows is None for codec in codecs):
            return None
        return BatchRecords.of(lib, [c.fields for c in codecs], [c.rows.string_fields() for c in codecs],
                               [(b'{"t":', *(p.encode() for p in c.prefixes)) for c in codecs],
                               [self.channel_ids[name] for name in self.order])

    def _write_first_tick(self, tick: tuple[float, tuple], datas: tuple[bytes, ...]) -> None:
        """The first row tick: each channel's schema and channel records, then its message."""
        payload, stamp = tick[1], round(tick[0] * 1e9)
        for name, row, data in zip(self.order, payload, datas):
            cid = self.channel_ids.get(name) or self._register(name, dict(zip(self.codecs[name].fields, row)))
            self.writer.add_message(cid, stamp, data, stamp, self.ticks)
        self.ticks += 1

    def _write_ticks(self, batch: list[tuple[float, object]]) -> None:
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

    def finish(self) -> None:
        """The last chunk, the summary and the footer; close the file."""
        self.writer.finish()
        self.file.close()

    def abandon(self) -> None:
        """The run died without finish(): write out the open chunk, leave the footer off."""
        try:
            self.writer.flush()
        finally:
            self.file.close()

    def _register(self, name: str, first: TickMessage) -> int:
        if name not in self.codecs:
            self.codecs[name] = ChannelCodec.of(tuple(first))
        schema = json.dumps(json_schema(name, self.codecs[name].fields, first)).encode()
        schema_id = self.writer.register_schema(name, "jsonschema", schema)
        cid = self.channel_ids[name] = self.writer.register_channel(name, "json", schema_id)
        return cid


class WriterProcess:
    """The child that owns a session file; the run's process only sends it batches.

    Use :meth:`start`; then :meth:`send` each batch, and :meth:`finish` once (after
    :meth:`request_finish`, which asks for the footer without waiting, if the caller has other
    work to do meanwhile).
    """

    def __init__(self, pid: int, data: Connection, status: Connection) -> None:
        self._pid, self._data, self._status = pid, data, status
        self._broken = False
        self.finishing = False  # the footer asked for: no batch may follow
        # At the interpreter's exit the pipe is closed, so a writer whose run never called
        # finish() ends its file and exits.
        atexit.register(self._close_data)

    @classmethod
    def start(cls, plan: SessionPlan) -> "WriterProcess":
        """Have a writer process write ``plan``'s session (an idle writer of the writer server's,
        or one it forks)."""
        from afc_hil.sessions.processes import writer_server

        data_r, data_w = os.pipe()
        status_r, status_w = os.pipe()
        try:
            pid = writer_server().fork_writer(data_r, status_w)
        except BaseException:
            os.close(data_w)
            os.close(status_r)
            raise
        finally:  # only the child may hold the reading end: then a dead run is an EOF
            os.close(data_r)
            os.close(status_w)
        process = cls(pid, Connection(data_w, readable=False), Connection(status_r, writable=False))
        process.send(plan)
        return process

    @property
    def pid(self) -> int:
        """The child's process id."""
        return self._pid

    def send(self, batch: list | SessionPlan) -> None:
        """Send one batch; if the child has died, keep going (finish() reports why)."""
        if self._broken:
            return
        try:
            self._data.send_bytes(pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL))
        except OSError:  # BrokenPipeError: the child is gone
            self._broken = True

    def request_finish(self) -> None:
        """Ask for the summary and the footer (the empty message), and close the data pipe;
        :meth:`finish` waits for the answer."""
        if self.finishing:
            return
        self.finishing = True
        if not self._broken:
            try:
                self._data.send_bytes(b"")
            except OSError:
                self._broken = True
        self._close_data()
        atexit.unregister(self._close_data)

    def finish(self) -> str:
        """Ask for the footer (if :meth:`request_finish` has not) and wait for the child's
        answer (given once the file is renamed); ``""`` or what went wrong."""
        self.request_finish()
        try:
            text = self._status.recv_bytes().decode("utf-8", "replace")
        except (EOFError, OSError):
            text = ""
        finally:
            self._status.close()
        if text == "ok":
            return ""
        return text or f"the writer process (pid {self._pid}) stopped without an answer"

    def _close_data(self) -> None:
        if not self._data.closed:
            self._data.close()


#: How a writer's session ended (:func:`serve`): on the run's finish() (the writer may take the
#: next session), with the run's process gone (the file kept without footer), or on an error.
FINISHED, ABANDONED, FAILED = "finished", "abandoned", "failed"


def serve(data: Connection, status: Connection, idle: Callable[[], None] | None = None) -> str:
    """One session: the plan, the header, then batches until the empty message (or the end of
    the pipe), then the rename and the answer; both connections are closed after.

    ``idle`` is called when the session ended on its finish() and the file is renamed, just
    before the answer: the writer server may then hand this writer the next session. Returns
    :data:`FINISHED`, :data:`ABANDONED` (the run's process went away, before or after its plan)
    or :data:`FAILED` (the error that stopped it was the answer).
    """
    try:
        try:
            plan = pickle.loads(data.recv_bytes())
        except EOFError:  # the run died before it said what to write
            return ABANDONED
        ended, answer = _write_session(plan, data)
        if ended == FINISHED and idle is not None:
            idle()
        try:
            status.send_bytes(answer)
        except OSError:
            pass  # nobody is waiting for the answer
        return ended
    finally:
        data.close()
        status.close()


def _write_session(plan: SessionPlan, data: Connection) -> tuple[str, bytes]:
    """The session's file from ``data``'s batches, renamed into place; (how it ended, the answer)."""
    ended, answer, sink = FINISHED, b"ok", None
    try:
        sink = plan.open_sink()
        while True:
            try:
                message = data.recv_bytes()
            except EOFError:  # the run's process is gone: keep what it sent
                sink.abandon()
                ended = ABANDONED
                break
            if not message:
                sink.finish()
                break
            sink.write(pickle.loads(message))
    except BaseException as exc:  # reported to the parent by finish()
        ended, answer = FAILED, repr(exc).encode("utf-8", "replace")
        if sink is not None and not sink.file.closed:
            try:
                sink.abandon()
            except Exception:
                pass
    finally:
        if os.path.exists(plan.temporary):
            os.replace(plan.temporary, plan.path)
    return ended, answer



"""The session's writer process: a forked child that owns the file, fed batches down a pipe.

The run's process never encodes a message nor writes the file: it sends batches of ticks
(value tuples from ``RowObserver.record_rows``, or message dicts) to a child forked when the
session starts. The child (:func:`_serve`) encodes them as JSON (:mod:`.mcap_encoding`) and
adds them to the file (:class:`.mcap_file.McapFile`) on the machine's other core, so
neither the encoding nor a chunk flush (compression, a write of up to a megabyte) stalls the
loop.

Pipe protocol: frames of a 4-byte little-endian length and a pickled list of
``(t, rows or messages)`` (:func:`frame`); a zero length asks for the summary and the
footer. The child answers on a second pipe with ``b"ok"`` or the error that stopped it. If the
data pipe closes without the zero frame (the run's process was killed), the child writes out
the chunk in progress and exits, leaving a file without footer that ``read_session`` recovers.
"""

from __future__ import annotations

import gc
import json
import os
import pickle
import signal
import struct
import threading

from afc_hil.sessions.encoding import ChannelCodec, json_schema
from afc_hil.sessions.mcap_file import McapFile
from afc_hil.sessions.data import Message as TickMessage

__all__ = ["SessionSink", "WriterProcess", "frame"]

_FRAME = struct.Struct("<I")  # length of the serialized batch that follows; 0 = finish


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
            self.codecs[name] = ChannelCodec.of(tuple(first))
        schema = json.dumps(json_schema(name, self.codecs[name].fields, first)).encode()
        schema_id = self.writer.register_schema(name, "jsonschema", schema)
        cid = self.channel_ids[name] = self.writer.register_channel(name, "json", schema_id)
        return cid


def frame(batch: list) -> bytes:
    """A batch as a frame: its length, then the pickled batch. (Not marshal: it would write a
    numpy scalar, which has the buffer interface, as bytes without a word.)"""
    data = pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL)
    return _FRAME.pack(len(data)) + data


class WriterProcess:
    """A forked child that owns the session file; the run's process only sends it batches.

    Use :meth:`fork`; then :meth:`send` each batch and :meth:`finish` once.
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
    def fork(cls, sink: SessionSink) -> "WriterProcess":
        """Fork the child that serves ``sink``; the parent closes its copy of the file."""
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
        self._write(frame(batch))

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

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        try:
            while view and not self._broken:
                view = view[os.write(self._to_child, view):]
        except BrokenPipeError:
            self._broken = True


def _serve(sink: SessionSink, data_r: int, status_w: int) -> int:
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

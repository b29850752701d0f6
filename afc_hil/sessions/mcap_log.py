"""MCAP sessions: write a run as JSON-schema channels (readable by Foxglove), read one back.

Writing never happens on the tick path, nor in the run's process. :class:`McapSessionWriter`
keeps each tick as the master's value tuples and every few ticks sends a batch down a pipe to
a writer process handed the session at ``start()`` by the bench's writer server
(:mod:`.writer_process`, :mod:`.writer_server`, :mod:`.processes`: the run's process, which has
threads, is never forked); that process encodes the messages as JSON (:mod:`.encoding`, a
template per channel) and adds them to the file with a lean record writer (:mod:`.mcap_file`,
the bytes of the ``mcap`` library's writer), on the machine's other core. Chunks are sized to about ``chunk_seconds`` of
experiment time, and the file is flushed to the operating system after every batch. The
file is written under a temporary name in the session's folder (:mod:`.atomic`) and renamed
to its name when the writer is done, also when the run's process was killed (the writer
sees its pipe close, writes out the open chunk and renames): so a killed run's session stays
readable up to its last complete chunk, and no writer process outlives the run's process (a
writer whose session ended on its finish() waits for the process's next one, :mod:`.writer_server`).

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

import json
import math
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from afc_hil import __version__

from afc_hil.sessions.encoding import ChannelCodec, json_schema
from afc_hil.sessions.atomic import partial_path
from afc_hil.sessions.mcap_file import COMPRESSION
from afc_hil.sessions.processes import start_server
from afc_hil.sessions.writer_process import SessionPlan, WriterProcess
from afc_hil.sessions.data import Message as TickMessage
from afc_hil.sessions.data import EVENT_CHANNELS, SessionData

__all__ = [
    "METADATA_RECORD", "READ_STATUS_KEY", "McapSessionWriter", "ReadStatus", "SessionFileError", "json_schema",
    "read_session", "read_session_status", "write_session",
]

#: Name of the metadata record that holds the run's metadata strings.
METADATA_RECORD = "afc_hil.session"
#: Key the reader adds to the metadata: how much of the file it recovered.
READ_STATUS_KEY = "read_status"

#: Estimated JSON bytes per field (quoted name, colon, a 17-digit float) when sizing chunks.
_BYTES_PER_FIELD = 28
#: Bytes of an MCAP message record around its data (opcode, length, channel, sequence, times).
_MESSAGE_OVERHEAD = 31
_MIN_CHUNK_BYTES = 4 * 1024
_MAX_CHUNK_BYTES = 4 * 1024 * 1024


class SessionFileError(RuntimeError):
    """A session file cannot be read or written; the message names the file."""


# ----------------------------------------------------------------------------- writing


class McapSessionWriter:
    """Observer that writes a run to an MCAP file from a writer process of its own.

    Parameters
    ----------
    path : str or Path
        The ``.mcap`` file to create (its folder must exist). An existing file of that name is
        replaced when the writer is done (until then it is left as it was).
    chunk_seconds : float
        Experiment time covered by one chunk (a flush to disk); 1 s by default, so a killed
        run loses at most about the last second it recorded.
    compression : {"zstd", "lz4", "none"}
        Chunk compression (Foxglove reads all three).

    Notes
    -----
    The constructor starts the fork server if it is not running (it then loads while the
    run is being set up); ``start`` checks that the temporary file can be created and starts
    the writer process (:class:`WriterProcess`), which writes the header and the metadata,
    encodes the messages as JSON and adds them to the MCAP writer on the other core. ``record_rows`` (the master's path) appends the tick's value
    tuples to a batch, ``record`` a copy of its dicts; every ``batch_ticks`` ticks (at most
    half a chunk of experiment time) the batch goes down a pipe. So the tick path never
    encodes, never writes a file and never waits for the writer process.
    """

    def __init__(self, path: str | Path, chunk_seconds: float = 1.0, compression: str = "zstd") -> None:
        if not chunk_seconds > 0:
            raise ValueError(f"chunk_seconds must be > 0 s, got {chunk_seconds!r}")
        if compression not in COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(COMPRESSION)}, got {compression!r}")
        self.path = Path(path)
        self.chunk_seconds = float(chunk_seconds)
        self.compression = compression
        self._process: WriterProcess | None = None
        self._batch: list[tuple[float, object]] = []
        self.batch_ticks = 1
        start_server()

    # Observer protocol ---------------------------------------------------------------

    def start(self, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]]) -> None:
        """Start the writer process, which creates the file and writes the header and the metadata."""
        if self._process is not None:
            raise SessionFileError(f"{self.path}: McapSessionWriter.start called twice")
        bad = {k: type(v).__name__ for k, v in metadata.items() if not isinstance(v, str)}
        if bad:
            raise SessionFileError(f"{self.path}: metadata values must be strings, got {bad}")
        codecs = {name: ChannelCodec.of(tuple(f)) for name, f in fields.items()}
        if self.path.is_dir():
            raise SessionFileError(f"cannot create session file {self.path}: it is a folder")
        temporary = partial_path(self.path)
        try:
            temporary.touch(exist_ok=False)  # the folder is writable: say so now, not at finish()
        except OSError as exc:
            raise SessionFileError(f"cannot create session file {self.path}: {exc.strerror}") from None
        # absolute paths: the writer runs in the writer server's working folder, not the caller's
        plan = SessionPlan(self.path.absolute(), temporary.absolute(), _chunk_bytes(codecs, metadata, self.chunk_seconds),
                           self.compression,
                           f"afc-hil {__version__}", METADATA_RECORD, dict(metadata),
                           {name: tuple(f) for name, f in fields.items()})
        self.batch_ticks = _batch_ticks(metadata, self.chunk_seconds)
        self._batch = []
        try:
            self._process = WriterProcess.start(plan)
        except BaseException:
            temporary.unlink(missing_ok=True)
            raise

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

    def begin_finish(self) -> None:
        """Send what is queued and ask for the summary and the footer, without waiting: the
        writer process writes them while the run's other observers finish (the master calls
        this before any observer's finish())."""
        if self._process is None or self._process.finishing:
            return
        if self._batch:
            self._send()
        self._process.request_finish()

    def finish(self) -> None:
        """Send what is queued; the writer process writes it, the summary and the footer, and
        renames the file; return once it has (:meth:`begin_finish` first, if not called yet).

        Raises
        ------
        SessionFileError
            If the writer process failed (the message names the file and the cause).
        """
        if self._process is None:
            return
        self.begin_finish()
        process, self._process = self._process, None
        problem = process.finish()
        if problem:
            raise SessionFileError(f"{self.path}: writing the session failed: {problem}")

    def _send(self) -> None:
        process = self._process
        if process is None or process.finishing:
            raise SessionFileError(f"{self.path}: a tick was recorded before start() or after finish()")
        process.send(self._batch)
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


def _chunk_bytes(codecs: Mapping[str, ChannelCodec], metadata: Mapping[str, str], seconds: float) -> int:
    """Chunk size for ~``seconds`` of experiment: estimated bytes per tick × ticks."""
    period_s = _period_s(metadata)
    per_tick = sum(_MESSAGE_OVERHEAD + 2 + _BYTES_PER_FIELD * (1 + len(c.fields)) for c in codecs.values())
    ticks = max(1, round(seconds / period_s))
    return int(min(_MAX_CHUNK_BYTES, max(_MIN_CHUNK_BYTES, per_tick * ticks)))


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
    every tick channel has (they are trimmed to the shortest; event channels such as
    ``/can/rx`` are kept whole).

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
    data = _to_session(collector, complete)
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


def _to_session(collector: _Collector, complete: bool) -> SessionData:
    """The collected rows as arrays. A truncated file's tick channels are trimmed to the
    shortest (the ticks every channel has); event channels (:data:`EVENT_CHANNELS`, any number
    of messages a tick) and every channel of a complete file are kept whole."""
    lengths = [len(rows) for topic, rows in collector.rows.items() if topic not in EVENT_CHANNELS]
    n = min(lengths) if lengths else 0
    channels = {}
    for topic, rows in collector.rows.items():
        types = collector.field_types(topic)
        cols: dict[str, np.ndarray] = {}
        keep = len(rows) if complete or topic in EVENT_CHANNELS else n
        for f, kind in types.items():
            values = [row[f] for row in rows[:keep]]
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

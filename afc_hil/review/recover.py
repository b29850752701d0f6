"""A complete, indexed MCAP file from a truncated session (a killed run): ``review --recover``.

A session cut short has no footer, no summary and maybe half a chunk, so ``mcap``'s
``make_reader`` (which seeks to the summary) refuses it, and tools that need the index
(Foxglove's file loader, ``mcap`` CLI's ``info``) cannot use it. :func:`recover_session`
reads it record by record the way the bench's reader does (:func:`.mcap_log.read_session_status`:
up to the last whole record, CRCs checked), keeps what that reader recovers (every event
channel's messages; of the tick channels, the ticks every one of them has) and writes the
records again with the ``mcap`` library's own :class:`mcap.writer.Writer`: schemas, channels,
the messages in time order (their payloads byte for byte), the metadata, then the summary
with its statistics and chunk indexes, and the footer. The result reads with
``mcap.reader.make_reader(f).iter_messages()`` and ``get_summary()``, and with the bench's
reader as the same session. It is written under a temporary name and renamed when whole.

One metadata record is added, ``afc_hil.recovery``: the file it was recovered from and what
was recovered (:meth:`.mcap_log.ReadStatus.describe`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from afc_hil.sessions.atomic import atomic_path
from afc_hil.sessions.data import EVENT_CHANNELS
from afc_hil.sessions.mcap_log import _TRUNCATION_ERRORS, ReadStatus, SessionFileError, read_session_status

__all__ = ["RECOVERY_RECORD", "Recovered", "recover_session"]

#: Name of the metadata record that says where a recovered file comes from.
RECOVERY_RECORD = "afc_hil.recovery"


@dataclass
class _Records:
    """The whole records of a (possibly truncated) MCAP file, in file order."""

    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)

    def add(self, record: object) -> None:
        if isinstance(record, Message):
            self.messages.append(record)
        elif isinstance(record, Channel):
            self.channels.setdefault(record.id, record)
        elif isinstance(record, Schema):
            self.schemas.setdefault(record.id, record)
        elif isinstance(record, Metadata):
            self.metadata.append(record)
        elif isinstance(record, Header):
            self.header = record


@dataclass(frozen=True)
class Recovered:
    """What :func:`recover_session` wrote.

    Attributes
    ----------
    path : Path
        The complete file.
    status : ReadStatus
        What the bench's reader recovered from the source.
    messages : dict of str to int
        Messages written per channel (topic).
    """

    path: Path
    status: ReadStatus
    messages: dict[str, int]

    def describe(self) -> str:
        """One line: how many messages on how many channels, and from what."""
        total = sum(self.messages.values())
        return f"{total} messages on {len(self.messages)} channels ({self.status.describe()})"


def _read_records(path: Path) -> _Records:
    """Every whole record up to where the file stops being readable."""
    records = _Records()
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                records.add(record)
        except _TRUNCATION_ERRORS:
            pass  # the truncated tail: read_session_status says how much was kept
    return records


def _kept(records: _Records, complete: bool) -> list[Message]:
    """The messages the bench's reader keeps: all of a complete file; of a truncated one every
    event channel's and, of the tick channels, the first n of each (n: the shortest)."""
    if complete:
        return list(records.messages)
    topic = {cid: c.topic for cid, c in records.channels.items()}
    counts: dict[str, int] = {c.topic: 0 for c in records.channels.values()}
    for m in records.messages:
        counts[topic[m.channel_id]] += 1
    ticks = [n for t, n in counts.items() if t not in EVENT_CHANNELS]
    limit = min(ticks) if ticks else 0
    seen: dict[str, int] = dict.fromkeys(counts, 0)
    kept = []
    for m in records.messages:
        name = topic[m.channel_id]
        seen[name] += 1
        if name in EVENT_CHANNELS or seen[name] <= limit:
            kept.append(m)
    return kept


def recover_session(session: str | Path, out: str | Path) -> Recovered:
    """Write ``out``: a complete, indexed MCAP file holding what can be read of ``session``.

    Raises
    ------
    SessionFileError
        If ``session`` cannot be read as a bench session (not even its metadata).
    OSError
        If ``out`` cannot be written.
    """
    session, out = Path(session), Path(out)
    _, status = read_session_status(session)  # the bench's reader: refuses what is no session
    records = _read_records(session)  # (a file cut before its first chunk keeps its metadata only)
    messages = sorted(_kept(records, status.complete), key=lambda m: m.log_time)  # stable: a tick's order kept
    library = records.header.library if records.header is not None else "afc-hil"
    with atomic_path(out) as temporary, open(temporary, "wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile=records.header.profile if records.header else "", library=library)
        channel_ids = _register(writer, records)
        counts = dict.fromkeys((c.topic for c in records.channels.values()), 0)
        for m in messages:
            writer.add_message(channel_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
            counts[records.channels[m.channel_id].topic] += 1
        for meta in records.metadata:
            writer.add_metadata(meta.name, dict(meta.metadata))
        writer.add_metadata(RECOVERY_RECORD, {"recovered_from": str(session), "read_status": status.describe()})
        writer.finish()
    return Recovered(out, status, counts)


def _register(writer: Writer, records: _Records) -> dict[int, int]:
    """Register every schema and channel with ``writer``; old channel id -> new one."""
    schema_ids = {0: 0}
    for sid, schema in records.schemas.items():
        schema_ids[sid] = writer.register_schema(schema.name, schema.encoding, schema.data)
    return {cid: writer.register_channel(c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0),
                                         dict(c.metadata))
            for cid, c in records.channels.items()}

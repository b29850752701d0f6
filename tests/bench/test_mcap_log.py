"""MCAP sessions: round trip, Foxglove-readable layout, and recovery of truncated files."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from mcap.reader import make_reader

from afc_hil.sessions.mcap_log import (
    READ_STATUS_KEY, McapSessionWriter, SessionFileError, read_session, read_session_status, write_session,
)
from afc_hil.sessions.data import Recorder
from float_edges import binade_edges  # tests/bench
from synthetic_session import first_order_step


def _assert_same(a, b, n=None):
    assert set(a.channels) == set(b.channels)
    for name, cols in a.channels.items():
        assert set(cols) == set(b.channels[name]), name
        for f, values in cols.items():
            got = b.channels[name][f]
            want = values[:n] if n is not None else values
            if want.dtype == object:
                assert list(got) == list(want), (name, f)
            else:
                np.testing.assert_array_equal(got, want, err_msg=f"{name}.{f}")


def test_round_trip_gives_identical_arrays_and_metadata(tmp_path):
    data = first_order_step(duration_s=3.0, dt_s=0.01)
    data.channels["/controller/diagnostics"]["theta_norm"][5] = np.nan  # NaN survives as null
    path = tmp_path / "s.mcap"
    write_session(data, path)
    back, status = read_session_status(path)
    assert status.complete and status.ticks == 301
    _assert_same(data, back)
    assert {k: v for k, v in back.metadata.items() if k != READ_STATUS_KEY} == data.metadata
    assert back.metadata[READ_STATUS_KEY].startswith("complete")


def test_file_is_json_schema_channels_with_experiment_time(tmp_path):
    data = first_order_step(duration_s=0.5, dt_s=0.01)
    path = tmp_path / "s.mcap"
    write_session(data, path)
    with open(path, "rb") as f:
        reader = make_reader(f)  # the indexed reader: the summary and footer are valid
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        messages = list(reader.iter_messages(topics=["/control"]))
    assert {c.topic for c in summary.channels.values()} == set(data.channels)
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json")
        props = json.loads(schema.data)["properties"]
        assert set(props) == set(data.channels[channel.topic])
    control = json.loads(summary.schemas[next(c.schema_id for c in summary.channels.values()
                                              if c.topic == "/control")].data)
    assert control["properties"]["mode"]["type"] == "string"
    assert metadata["afc_hil.session"]["experiment_toml"] == data.metadata["experiment_toml"]
    assert len(messages) == 51
    _, _, msg = messages[7]
    body = json.loads(msg.data)
    assert msg.log_time == round(body["t"] * 1e9) == 70_000_000
    assert body["mode"] == "run"


def test_a_file_cut_past_its_first_chunks_reads_back_to_its_last_whole_chunk(tmp_path):
    data = first_order_step(duration_s=5.0, dt_s=0.01)
    path = tmp_path / "full.mcap"
    write_session(data, path, chunk_seconds=0.5)
    blob = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(blob[: int(len(blob) * 0.6)])
    back, status = read_session_status(cut)
    assert not status.complete
    # chunks of ~0.5 s: 60 % of the file keeps a few seconds, never the end
    assert 100 < status.ticks < 501
    _assert_same(data, back, n=status.ticks)
    assert back.metadata["plant"] == "TankProcess"
    assert "truncated" in back.metadata[READ_STATUS_KEY]


_KILLED_WRITER = textwrap.dedent("""
    import sys, time
    from afc_hil.sessions.mcap_log import McapSessionWriter
    w = McapSessionWriter(sys.argv[1], chunk_seconds=0.1)
    w.start({"plant": "CartPole", "period_s": "0.01"}, {"/a": ("x", "mode")})
    k = 0
    while True:
        w.record(k * 0.01, {"/a": {"x": k * 0.5, "mode": "run"}})
        k += 1
        time.sleep(0.0005)
""")


def _written(folder) -> int:
    return sum(p.stat().st_size for p in folder.iterdir())


def test_a_session_killed_mid_run_stays_readable(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(path)])
    try:
        deadline = time.monotonic() + 20
        while _written(tmp_path) < 6000 and time.monotonic() < deadline:  # under its temporary name
            time.sleep(0.02)
        assert not path.exists()
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 20
    while not path.exists() and time.monotonic() < deadline:  # the writer sees its pipe close, renames
        time.sleep(0.01)
    assert [p.name for p in tmp_path.iterdir()] == ["killed.mcap"]
    back, status = read_session_status(path)
    assert not status.complete and status.ticks >= 10
    x = back.channel("/a")["x"]
    np.testing.assert_array_equal(x, 0.5 * np.arange(status.ticks))
    np.testing.assert_array_equal(back.channel("/a")["t"], 0.01 * np.arange(status.ticks))
    assert back.metadata["plant"] == "CartPole"


def test_writer_matches_the_in_memory_recorder(tmp_path):
    path = tmp_path / "w.mcap"
    writer, recorder = McapSessionWriter(path), Recorder()
    fields = {"/control": ("u", "mode"), "/sensors": ("pend_angle",)}
    for obs in (writer, recorder):
        obs.start({"period_s": "0.01"}, fields)
    tick = {"/control": {}, "/sensors": {}}  # reused every tick, as the master may
    for k in range(250):
        tick["/control"].update(u=np.sin(k / 7.0), mode="balance" if k > 99 else "swing_up")
        tick["/sensors"]["pend_angle"] = np.float64(np.pi - k * 1e-3)
        for obs in (writer, recorder):
            obs.record(k * 0.01, tick)
    writer.finish()
    _assert_same(recorder.data(), read_session(path))


def test_bad_input_is_named(tmp_path):
    with pytest.raises(ValueError, match="chunk_seconds"):
        McapSessionWriter(tmp_path / "x.mcap", chunk_seconds=0)
    with pytest.raises(SessionFileError, match="metadata values must be strings.*seed"):
        McapSessionWriter(tmp_path / "x.mcap").start({"seed": 3}, {})
    with pytest.raises(SessionFileError, match="recorded before start"):
        McapSessionWriter(tmp_path / "x.mcap", chunk_seconds=0.01).record_rows(0.0, ((1.0,),))
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(SessionFileError, match="junk.mcap is not a readable MCAP session"):
        read_session(tmp_path / "junk.mcap")
    with pytest.raises(SessionFileError, match="cannot open session"):
        read_session(tmp_path / "missing.mcap")


# ----------------------------------------------------------------------------- the writer's internals

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from mcap.exceptions import McapError  # noqa: E402
from mcap.records import Chunk  # noqa: E402
from mcap.stream_reader import StreamReader  # noqa: E402
from mcap.writer import CompressionType, Writer  # noqa: E402

from afc_hil.sessions.encoding import ChannelCodec, number_texts  # noqa: E402
from afc_hil.sessions.mcap_file import McapFile  # noqa: E402


def _same_calls(writer, finish: bool) -> bytes:
    """One sequence of writer calls (metadata, schemas, channels, messages over many chunks)."""
    writer.start(profile="", library="afc-hil test")
    writer.add_metadata("afc_hil.session", {"plant": "CartPole", "period_s": "0.01"})
    ids = [writer.register_channel(f"/c{i}", "json", writer.register_schema(f"/c{i}", "jsonschema", b'{"a":%d}' % i))
           for i in range(3)]
    for k in range(700):
        cid = ids[k % 3] if k % 7 else ids[0]  # uneven channel use; a late first message on /c2
        data = b'{"t":%d,"x":"%s"}' % (k, b"y" * (k % 37))
        writer.add_message(cid, 10_000_000 * (k // 3) + (k % 5), data, 10_000_000 * (k // 3), k // 3)
    (writer.finish if finish else writer.flush)()
    return writer._test_stream.getvalue()


@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.LZ4, CompressionType.NONE])
@pytest.mark.parametrize("finish", [True, False])
def test_session_file_writer_writes_the_bytes_of_the_mcap_library_writer(compression, finish):
    import io

    ours, theirs = io.BytesIO(), io.BytesIO()
    a, b = McapFile(ours, 4096, compression), Writer(theirs, chunk_size=4096, compression=compression)
    a._test_stream, b._test_stream = ours, theirs
    written = _same_calls(a, finish)
    assert written == _same_calls(b, finish)
    chunks = []
    try:
        for record in StreamReader(io.BytesIO(written), emit_chunks=True).records:
            chunks += [record] if isinstance(record, Chunk) else []
    except McapError:  # flush() leaves no footer: the stream ends after the last chunk
        assert not finish
    assert len(chunks) >= 4  # several chunks closed by size, and the last one


@pytest.mark.parametrize("chunk_bytes", [1000, 4096, 1 << 20])
def test_ticks_added_in_runs_write_the_bytes_of_their_messages_one_by_one(chunk_bytes):
    """add_ticks (the writer process's path for row ticks) against add_message, message by
    message, with chunks closing mid-tick and mid-batch, and batches of uneven sizes."""
    import io

    files = []
    for in_runs in (False, True):
        stream = io.BytesIO()
        writer = McapFile(stream, chunk_bytes, CompressionType.ZSTD)
        writer.start(library="afc-hil test")
        ids = tuple(writer.register_channel(f"/c{i}", "json", writer.register_schema(f"/c{i}", "jsonschema", b"{}"))
                    for i in range(3))
        tick = 0
        for batch in (1, 32, 5, 32, 32, 17, 32, 2, 32, 32):
            stamps = [10_000_000 * (tick + i) + (i % 3) for i in range(batch)]  # not evenly spaced
            columns = [[b'{"t":%d,"x":"%s"}' % (tick + i, b"y" * (((tick + i) * (c + 3)) % 41)) for i in range(batch)]
                       for c in range(3)]
            if in_runs:
                writer.add_ticks(ids, stamps, columns, tick)
            else:
                for i, stamp in enumerate(stamps):
                    for cid, column in zip(ids, columns):
                        writer.add_message(cid, stamp, column[i], stamp, tick + i)
            tick += batch
        writer.finish()
        files.append(stream.getvalue())
    assert files[0] == files[1]
    assert chunk_bytes > 1 << 19 or files[0].count(b"zstd") > 10  # chunks closed inside the batches
    with pytest.raises(ValueError, match="2 messages for 1 ticks of 3 channels"):
        McapFile(io.BytesIO(), 1000, CompressionType.NONE).add_ticks((1, 2, 3), [0], [[b"a"], [b"b"]], 0)


def test_a_session_compressed_at_another_zstd_level_holds_the_same_records():
    import io

    from mcap.reader import make_reader

    def messages(level: int) -> list[tuple]:
        stream = io.BytesIO()
        writer = McapFile(stream, 4096, CompressionType.ZSTD, zstd_level=level)
        writer._test_stream = stream
        _same_calls(writer, finish=True)
        stream.seek(0)
        return [(c.topic, m.log_time, m.sequence, m.data) for _, c, m in make_reader(stream).iter_messages()]

    assert messages(1) == messages(3) and len(messages(1)) == 700


_FIELD_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**40, 2**40), st.booleans(),
    st.text(max_size=6), st.floats(allow_nan=False, allow_infinity=False).map(np.float64),
)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 1e4), st.lists(_FIELD_VALUES, min_size=3, max_size=3)), min_size=1, max_size=4))
def test_row_template_writes_the_bytes_of_the_general_encoder(ticks):
    codec = ChannelCodec.of(("u", "mode", "e"))
    for t, row in ticks:  # the template is typed from the first row; later rows may differ
        assert codec.encode_row(t, tuple(row)) == codec.encode(t, dict(zip(codec.fields, row)))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 1e4), st.lists(_FIELD_VALUES, min_size=3, max_size=3)), min_size=1, max_size=6),
       st.booleans())
def test_a_batch_of_rows_is_written_as_each_row_alone(ticks, all_floats):
    """The writer process encodes a batch of a channel's rows at once: the same bytes as row by row."""
    if all_floats:  # the usual batch (every value a finite float), then the one-format path is taken
        ticks = [(t, [float(v) if isinstance(v, float) and abs(v) < 1e300 else 0.5 for v in row]) for t, row in ticks]
    one, batch = ChannelCodec.of(("u", "mode", "e")), ChannelCodec.of(("u", "mode", "e"))
    ts, rows = [t for t, _ in ticks], [tuple(row) for _, row in ticks]
    assert batch.encode_rows(ts, rows) == [one.encode_row(t, row) for t, row in zip(ts, rows)]
    if all_floats:
        assert batch.rows.encode_many(ts, rows) is not None


def test_a_batch_with_strings_a_nan_or_a_short_row_is_written_as_each_row_alone():
    codec, one = ChannelCodec.of(("u", "mode")), ChannelCodec.of(("u", "mode"))
    batches = [([0.0, 0.01], [(1e-7, 'sw"ing\n'), (2.5, "run")]), ([0.02, 0.03], [(np.nan, "run"), (1.0, "run")]),
               ([0.05, 0.06], [(3, "run"), (True, "run")]), ([], [])]
    for ts, rows in batches:
        assert codec.encode_rows(ts, rows) == [one.encode_row(t, row) for t, row in zip(ts, rows)]
    for encode in (lambda: one.encode_row(0.04, (1.0,)), lambda: codec.encode_rows([0.04], [(1.0,)])):
        with pytest.raises(KeyError, match="mode"):  # a short row: the general encoder's error, both ways
            encode()
    assert codec.rows.encode_many([0.0, 0.01], [(1e-7, "a"), (2.5, "b")]) is not None  # the string channel in one go


def test_number_texts_are_float_repr_across_every_binade():
    values = binade_edges()
    assert number_texts(values) == [float.__repr__(v).encode() for v in values]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=40))
def test_number_texts_are_float_repr_of_any_floats(values):
    assert number_texts(values) == [float.__repr__(v).encode() for v in values]


def test_number_texts_refuse_what_the_general_encoder_writes():
    assert number_texts([1.5, 3, True]) == [b"1.5", b"3", b"true"]  # json.dumps's texts
    for odd in ([1.0, np.nan], [np.inf], [None], ["3"], [np.float64(1.5)], [[1.0]], [{}], [2 ** 70]):
        assert number_texts(odd) is None, odd


def test_a_batch_row_with_an_int_and_a_nan_is_written_as_alone():
    """The general encoder writes a row with a null in it field by field (an int as "3.0")."""
    codec, one = ChannelCodec.of(("u", "mode", "e")), ChannelCodec.of(("u", "mode", "e"))
    ts, rows = [0.0, 0.01], [(1.0, 2.0, 3.0), (3, np.nan, True)]
    assert codec.encode_rows(ts, rows) == [one.encode_row(t, row) for t, row in zip(ts, rows)]
    assert codec.encode_rows(ts, rows)[1] == b'{"t":0.01,"u":3.0,"mode":null,"e":1.0}'


def test_row_template_takes_finite_floats_and_strings_itself():
    odd = ChannelCodec.of(("duty_%", 'say "%s"'))  # '%' and quotes in field names are text
    assert odd.encode_row(0.5, (0.25, 1.5)) == b'{"t":0.5,"duty_%":0.25,"say \\"%s\\"":1.5}'
    assert odd.rows.encode(0.5, (0.25, 1.5)) is not None
    codec = ChannelCodec.of(("u", "mode"))
    assert codec.encode_row(0.25, (1e-7, 'sw"ing')) == b'{"t":0.25,"u":1e-07,"mode":"sw\\"ing"}'
    assert codec.rows.encode(0.25, (-0.0, "run")) == b'{"t":0.25,"u":-0.0,"mode":"run"}'
    assert codec.rows.encode(0.25, (np.nan, "run")) is None  # left to the general path: null
    assert codec.encode_row(0.25, (np.nan, "run")) == b'{"t":0.25,"u":null,"mode":"run"}'


def test_rows_through_the_writer_process_match_the_recorder(tmp_path):
    path = tmp_path / "rows.mcap"
    writer, recorder = McapSessionWriter(path, chunk_seconds=0.2), Recorder()
    fields = {"/plant/state": ("y", "v"), "/control": ("u", "mode"), "/empty": ()}
    for obs in (writer, recorder):
        obs.start({"period_s": "0.01"}, fields)
    for k in range(333):
        y = np.nan if k == 17 else np.cos(k / 9.0)
        rows = ((y, -np.inf if k == 40 else k / 3.0), (np.sin(k / 7.0), "balance" if k > 99 else "swing_up"), ())
        writer.record_rows(k * 0.01, rows)
        recorder.record_rows(k * 0.01, rows)
    writer.finish()
    back, status = read_session_status(path)
    assert status.complete and status.ticks == 333
    expected = recorder.data()
    assert expected.channel("/plant/state")["v"][40] == -np.inf
    expected.channel("/plant/state")["v"][40] = np.nan  # JSON has no inf: written as null, read as NaN
    _assert_same(expected, back)
    assert np.isnan(back.channel("/plant/state")["y"][17])


def test_a_writer_process_failure_names_the_file(tmp_path):
    path = tmp_path / "bad.mcap"
    writer = McapSessionWriter(path)
    writer.start({"period_s": "0.01"}, {"/a": ("x",)})
    writer.record(0.0, {"/a": {"x": 1.0}})
    writer.record(0.01, {"/a": {"x": object()}})  # neither JSON nor a number
    with pytest.raises(SessionFileError, match=r"bad\.mcap: writing the session failed: TypeError"):
        writer.finish()


def test_the_writer_process_was_not_forked_from_the_run_and_renames_into_place(tmp_path):
    writer = McapSessionWriter(tmp_path / "r.mcap")
    writer.start({"period_s": "0.01"}, {"/a": ("x",)})
    process = writer._process
    with open(f"/proc/{process.pid}/stat") as f:
        parent = int(f.read().rsplit(")", 1)[1].split()[1])
    assert parent != os.getpid()  # a child of the writer server, not a fork of this (threaded) process
    with open(f"/proc/{parent}/status") as f:
        assert "Threads:\t1\n" in f.read()  # the server that forks writers has one thread
    assert not (tmp_path / "r.mcap").exists()  # written under a temporary name until it is done
    writer.record_rows(0.0, ((1.0,),))
    writer.finish()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.mcap"]  # renamed into place, no temporary left
    assert read_session(tmp_path / "r.mcap").channel("/a")["x"].tolist() == [1.0]
    # (after its finish() the writer waits for the next session: tests/bench/test_writer_reuse.py)


def test_an_existing_session_is_replaced_only_when_the_new_one_is_done(tmp_path):
    path = tmp_path / "s.mcap"
    path.write_bytes(b"old")
    writer = McapSessionWriter(path)
    writer.start({"period_s": "0.01"}, {"/a": ("x",)})
    writer.record_rows(0.0, ((2.0,),))
    assert path.read_bytes() == b"old"
    writer.finish()
    assert read_session(path).channel("/a")["x"].tolist() == [2.0]


_DYING_WRITER = textwrap.dedent("""
    import os, sys
    from afc_hil.sessions.mcap_log import McapSessionWriter
    w = McapSessionWriter(sys.argv[1], chunk_seconds=10.0)  # one chunk would hold 10 s: none closes by size
    w.start({"plant": "CartPole", "period_s": "0.01"}, {"/a": ("x",)})
    for k in range(64):
        w.record_rows(k * 0.01, ((k * 0.25,),))  # two batches of 32 reach the writer process
    print(w._process.pid, flush=True)
    os._exit(0)  # the run's process dies without finish()
""")


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except (FileNotFoundError, ProcessLookupError):  # gone, or being reaped as it is read
        return True


def test_a_writer_whose_run_died_writes_out_its_open_chunk_without_a_footer(tmp_path):
    path = tmp_path / "orphan.mcap"
    out = subprocess.run([sys.executable, "-c", _DYING_WRITER, str(path)], capture_output=True, text=True, check=True)
    pid, deadline = int(out.stdout.split()[0]), time.monotonic() + 20
    while not _gone(pid) and time.monotonic() < deadline:
        time.sleep(0.01)
    back, status = read_session_status(path)
    assert not status.complete and status.ticks == 64
    np.testing.assert_array_equal(back.channel("/a")["x"], 0.25 * np.arange(64))

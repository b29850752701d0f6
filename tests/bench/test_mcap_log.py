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

from afc_hil.bench.mcap_log import (
    READ_STATUS_KEY, McapSessionWriter, SessionFileError, read_session, read_session_status, write_session,
)
from afc_hil.bench.session_data import Recorder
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
    from afc_hil.bench.mcap_log import McapSessionWriter
    w = McapSessionWriter(sys.argv[1], chunk_seconds=0.1)
    w.start({"plant": "CartPole", "period_s": "0.01"}, {"/a": ("x", "mode")})
    k = 0
    while True:
        w.record(k * 0.01, {"/a": {"x": k * 0.5, "mode": "run"}})
        k += 1
        time.sleep(0.0005)
""")


def test_a_session_killed_mid_run_stays_readable(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(path)])
    try:
        deadline = time.monotonic() + 20
        while (not path.exists() or path.stat().st_size < 6000) and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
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
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(SessionFileError, match="junk.mcap is not a readable MCAP session"):
        read_session(tmp_path / "junk.mcap")
    with pytest.raises(SessionFileError, match="cannot open session"):
        read_session(tmp_path / "missing.mcap")

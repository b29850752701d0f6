"""``afc-hil hil --live PORT``: a client watching a short real-time run over slcan receives every
channel of the merged session, and each message it receives is one the merged session holds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from afc_hil.sessions.mcap_log import read_session
from foxglove_client import file_schemas, free_port, in_file, raw_messages, watch_command

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "experiments" / "p97_rip_iafc_known.toml"


@pytest.fixture(scope="module")
def watched(tmp_path_factory):
    out = tmp_path_factory.mktemp("hil-live")
    port = free_port()
    got, output = watch_command(["hil", str(EXPERIMENT), "--duration", "2", "--live", str(port), "--out", str(out),
                                 "--max-overruns", "1000000"], port, ROOT)
    return got, out, output


def test_the_merged_sessions_channels_are_advertised_with_its_schemas(watched) -> None:
    got, out, _ = watched
    schemas = file_schemas(out / "session.mcap")
    assert set(got.channels) == set(schemas)
    for topic, (encoding, schema_encoding, schema) in schemas.items():
        channel = got.channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == (encoding, schema_encoding)
        assert json.loads(channel["schema"]) == schema, topic


def test_every_message_received_is_in_the_merged_session(watched) -> None:
    """Frames are looked up in the node sessions, which hold every frame of each tick."""
    got, out, _ = watched
    merged = raw_messages(out / "session.mcap")
    frames = raw_messages(out / "nodes" / "rig.mcap", out / "nodes" / "controller.mcap")
    n_ticks = len(read_session(out / "session.mcap").channel("/plant/state")["t"])
    for topic, at in merged.items():
        at = frames[topic] if topic.startswith("/can/") else at
        messages = got.messages.get(topic, [])
        if not topic.startswith("/can/"):
            assert len(messages) >= n_ticks // 2, f"{topic}: {len(messages)} of {n_ticks} ticks"
        missing = [m["t"] for _, m in messages if not in_file(m, at.get(m["t"], []))]
        assert missing == [], f"{topic}: {len(missing)} messages not in the file, first at t={missing[:3]}"


def test_drops_are_counted_in_the_node_summaries_and_at_the_end(watched) -> None:
    _, out, output = watched
    for side in ("rig", "controller"):
        summary = json.loads((out / "nodes" / f"{side}.summary.json").read_text())
        assert summary["live_sent"] + summary["live_dropped"] == summary["ticks"]
    text = " ".join(output.split())
    assert "datagrams lost between the nodes and the view" in text

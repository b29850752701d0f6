"""``afc-hil run --live PORT --pace P``: a Foxglove WebSocket client watches a short paced run; what it
receives is what the MCAP file holds (channels, schemas, values of the same ticks)."""

from __future__ import annotations

import json
import math
import socket
from pathlib import Path

import pytest
from afc_hil.cli import main
from afc_hil.sessions.mcap_log import read_session
from foxglove_client import file_schemas, free_port, same, watch_command

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "experiments" / "p97_rip_iafc_known.toml"
DURATION_S, PACE = 3.0, 2.0


@pytest.fixture(scope="module")
def watched(tmp_path_factory):
    out = tmp_path_factory.mktemp("live")
    port = free_port()
    got, output = watch_command(["run", str(EXPERIMENT), "--duration", str(DURATION_S), "--live", str(port),
                                 "--pace", str(PACE), "--out", str(out)], port, ROOT)
    return got, out / "session.mcap", output


def test_every_channel_is_advertised_with_the_files_schema(watched) -> None:
    got, session, _ = watched
    schemas = file_schemas(session)
    for topic, (encoding, schema_encoding, schema) in schemas.items():
        channel = got.channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == (encoding, schema_encoding) == ("json", "jsonschema")
        assert channel["schemaName"] == topic
        assert json.loads(channel["schema"]) == schema
    # beyond the file's channels only the paced run's /timing (its lateness), live only
    assert set(got.channels) - set(schemas) == {"/timing"}


def test_messages_decode_to_the_files_values_of_the_same_ticks(watched) -> None:
    got, session, _ = watched
    data = read_session(session)
    period = float(data.metadata.get("period_s") or 0.01)
    n_ticks = len(data.channel("/plant/state")["t"])
    for topic in data.channels:
        messages = got.messages.get(topic, [])
        assert len(messages) >= n_ticks // 2, f"{topic}: {len(messages)} of {n_ticks} ticks received"
        channel = data.channel(topic)
        at = {round(t / period): i for i, t in enumerate(channel["t"].tolist())}
        for stamp, message in messages:
            assert stamp == round(message["t"] * 1e9)
            i = at[round(message["t"] / period)]
            assert message["t"] == channel["t"][i]
            wrong = [f for f, v in message.items() if not same(v, channel[f][i].item()
                                                               if hasattr(channel[f][i], "item") else channel[f][i])]
            assert wrong == [], f"{topic} at t={message['t']}: {wrong}"


def test_the_pendulum_angle_and_adaptive_parameters_come_live(watched) -> None:
    got, _, output = watched
    assert all(math.isfinite(m["pend_angle"]) for _, m in got.messages["/plant/state"])
    assert {"V", "A_alpha_norm", "beta_hat"} <= set(got.messages["/controller/diagnostics"][0][1])
    # the live-only /timing is advertised at its first tick (test above); a client that subscribed
    # late may have none of its messages, but those it has carry a finite lateness
    assert all(math.isfinite(m["lateness_us"]) for _, m in got.messages.get("/timing", []))
    text = " ".join(output.split())  # rich wraps long lines
    assert "messages published" in text and "ticks released late" in text


def test_a_taken_port_is_one_line(tmp_path, capsys) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        code = main(["run", str(EXPERIMENT), "--duration", "0.05", "--live", str(s.getsockname()[1]),
                     "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "cannot serve on 127.0.0.1" in err[0]


@pytest.mark.parametrize("pace", ["0", "-1", "nan"])
def test_a_pace_that_is_not_positive_is_one_line(tmp_path, capsys, pace) -> None:
    code = main(["run", str(EXPERIMENT), "--duration", "0.05", "--pace", pace, "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--pace must be a number > 0" in err[0]

"""A minimal Foxglove WebSocket client for the tests (the protocol is public): connect, take the
``advertise`` messages, subscribe to every channel, collect the binary message-data frames.

Frames from the server: text JSON (``serverInfo``, ``advertise``, ...) and binary, the first byte
the opcode: 0x01 message data (u32 subscription id, u64 log time in ns, the message bytes),
0x02 time (u64 ns). foxglove-sdk 0.30 speaks the protocol as ``foxglove.sdk.v1`` (the successor
of ``foxglove.websocket.v1``): both are offered.
"""

from __future__ import annotations

import asyncio
import json
import struct
import time
from dataclasses import dataclass, field

import websockets

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
OP_MESSAGE_DATA, OP_TIME = 0x01, 0x02


@dataclass
class Received:
    """What the client saw: channels by topic (the advertise entries) and messages by topic."""

    channels: dict[str, dict] = field(default_factory=dict)
    messages: dict[str, list[tuple[int, dict]]] = field(default_factory=dict)
    times: list[int] = field(default_factory=list)
    subprotocol: str | None = None


async def _connect(port: int, deadline: float):
    while True:
        try:
            return await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS, max_size=None)
        except (OSError, websockets.InvalidHandshake):
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.05)


async def collect(port: int, connect_timeout_s: float = 120.0, idle_timeout_s: float = 60.0) -> Received:
    """Connect (retrying until the server is up), subscribe to each channel as it is advertised,
    collect until the server closes the connection."""
    got = Received()
    by_subscription: dict[int, str] = {}
    ws = await _connect(port, time.monotonic() + connect_timeout_s)
    got.subprotocol = ws.subprotocol
    try:
        while True:
            try:
                frame = await asyncio.wait_for(ws.recv(), idle_timeout_s)
            except websockets.ConnectionClosed:
                break
            if isinstance(frame, str):
                message = json.loads(frame)
                if message.get("op") == "advertise":
                    subscriptions = []
                    for channel in message["channels"]:
                        got.channels[channel["topic"]] = channel
                        sid = len(by_subscription) + 1
                        by_subscription[sid] = channel["topic"]
                        subscriptions.append({"id": sid, "channelId": channel["id"]})
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
            elif frame[0] == OP_MESSAGE_DATA:
                sid, stamp = struct.unpack_from("<IQ", frame, 1)
                got.messages.setdefault(by_subscription[sid], []).append((stamp, json.loads(frame[13:])))
            elif frame[0] == OP_TIME:
                got.times.append(struct.unpack_from("<Q", frame, 1)[0])
    finally:
        await ws.close()
    return got


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def file_schemas(path) -> dict[str, tuple[str, str, dict]]:
    """topic -> (message encoding, schema encoding, schema) as an MCAP file has them."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return {c.topic: (c.message_encoding, summary.schemas[c.schema_id].encoding,
                      json.loads(summary.schemas[c.schema_id].data)) for c in summary.channels.values()}


def same(a, b) -> bool:
    """Equal values; null (a NaN in the file) equals NaN."""
    import math

    if a is None or (isinstance(b, float) and math.isnan(b)):
        return a is None and isinstance(b, float) and math.isnan(b)
    return a == b


def raw_messages(*paths) -> dict[str, dict[float, list[dict]]]:
    """Every message of MCAP files as topic -> t -> the decoded JSON messages at t (read with the
    mcap library, not :func:`read_session`, so several messages at one t are all kept)."""
    from mcap.reader import make_reader

    out: dict[str, dict[float, list[dict]]] = {}
    for path in paths:
        with open(path, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages():
                decoded = json.loads(message.data)
                out.setdefault(channel.topic, {}).setdefault(decoded["t"], []).append(decoded)
    return out


def in_file(message: dict, at_t: list[dict]) -> bool:
    """True if one of the file's messages at the same t has the same fields and values."""
    return any(m == message for m in at_t)


def watch_command(argv: list[str], port: int, cwd) -> tuple[Received, str]:
    """Run ``python -m afc_hil.cli *argv`` (serving live on ``port``), collect what a client gets
    until the server closes, and return it with the command's output; the command must exit 0."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "afc_hil.cli", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, cwd=cwd)
    try:
        got = asyncio.run(collect(port))
        output, _ = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, output
    return got, output

"""Microseconds per message added: mcap's ``Writer.add_message`` against the session files'
``McapFile.add_message`` (afc_hil/sessions/mcap_file.py), same messages, same chunking. Prints JSON.

The messages are a pendulum run's: 7 channels, JSON payloads of ~120 bytes, zstd chunks of
64 kB written to memory (chunk compression included, as in the writer process).

    nice .venv/bin/python benchmarks/mcap_writer.py [--messages N] [--repeat R]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import time

from mcap.writer import CompressionType, Writer

from afc_hil.sessions.mcap_file import McapFile

CHANNELS = 7
CHUNK_BYTES = 64 * 1024


def _payloads(n: int) -> list[bytes]:
    return [b'{"t":%r,"pend_angle":%r,"base_angle":%r,"u":%r,"mode":"balance"}' % (
        0.01 * (k // CHANNELS), 1e-3 * k, -2e-3 * k, 0.5 + 1e-4 * k) for k in range(n)]


def time_writer(make, payloads: list[bytes]) -> float:
    """Seconds to add every payload (round-robin over the channels) and finish the file."""
    writer = make(io.BytesIO())
    writer.start(profile="", library="bench")
    ids = [writer.register_channel(f"/c{i}", "json", writer.register_schema(f"/c{i}", "jsonschema", b"{}"))
           for i in range(CHANNELS)]
    t0 = time.perf_counter()
    for k, data in enumerate(payloads):
        stamp = 10_000_000 * (k // CHANNELS)
        writer.add_message(ids[k % CHANNELS], stamp, data, stamp, k // CHANNELS)
    writer.finish()
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--messages", type=int, default=70_000)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    payloads = _payloads(args.messages)
    makers = {"mcap_Writer": lambda s: Writer(s, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD),
              "McapFile": lambda s: McapFile(s, CHUNK_BYTES, CompressionType.ZSTD)}
    best = {name: min(time_writer(make, payloads) for _ in range(args.repeat)) for name, make in makers.items()}
    us = {name: round(1e6 * s / args.messages, 3) for name, s in best.items()}
    print(json.dumps({"benchmark": "mcap_writer", "messages": args.messages, "us_per_message": us,
                      "speedup": round(us["mcap_Writer"] / us["McapFile"], 2), "cores": os.cpu_count(),
                      "load_average": [round(x, 2) for x in os.getloadavg()]}, indent=1))


if __name__ == "__main__":
    main()

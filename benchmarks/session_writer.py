"""The session writer process's work for one run, in this process: CPU time per 1000 ticks.
Prints JSON.

With logging on, the run's process sends its ticks in batches down a pipe to the writer
process (afc_hil/sessions/writer_process.py), which encodes them as JSON and writes the MCAP
file on the other core. When the writer needs more CPU per tick than the loop, the loop blocks
on the full pipe and then waits for the writer at ``finish``: the run's wall time is the
writer's. This benchmark records one run of ``p97_rip_iafc_known`` (implementation, FMU back
end), batches its ticks as :class:`~afc_hil.sessions.mcap_log.McapSessionWriter` does, and
times what the writer does with them (best of ``--repeat``, ``time.process_time``):

* ``unpickle_ms``: the batches as the pipe delivers them;
* ``write_ms``: :meth:`~afc_hil.sessions.writer_process.SessionSink.write` of every batch
  (JSON encoding, MCAP records, chunk compression and flushes) and ``finish``, by the native
  record assembler where it is available (``afc_hil/sessions/native_records.py``), and
  ``write_ms_python`` the same by the Python path (``AFC_HIL_NATIVE_RECORDS=0``);
* ``float_repr_ms``: ``float.__repr__`` of every float of the run alone, the floor of the JSON
  text (the shortest round-trip repr of a 17-digit double is about 1 us).

    .venv/bin/python benchmarks/session_writer.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import tempfile
import time
from pathlib import Path

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.sessions import native_records
from afc_hil.sessions.encoding import ChannelCodec
from afc_hil.sessions.mcap_log import METADATA_RECORD, _batch_ticks, _chunk_bytes
from afc_hil.sessions.writer_process import SessionPlan

EXPERIMENT = Path(__file__).resolve().parents[1] / "experiments" / "p97_rip_iafc_known.toml"


class Capture:
    """An observer that keeps the run's metadata, fields and row ticks."""

    def start(self, metadata, fields) -> None:
        self.metadata, self.fields, self.ticks = dict(metadata), {k: tuple(v) for k, v in fields.items()}, []

    def record_rows(self, t, rows) -> None:
        self.ticks.append((t, rows))

    def record(self, t, messages) -> None:
        raise RuntimeError("the master hands rows")

    def finish(self) -> None:
        pass


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def _best_python(fn, repeat: int) -> float:
    """:func:`_best` of ``fn`` with the native record assembler switched off."""
    before = os.environ.get(native_records.SWITCH)
    os.environ[native_records.SWITCH] = "0"
    try:
        return _best(fn, repeat)
    finally:
        if before is None:
            del os.environ[native_records.SWITCH]
        else:
            os.environ[native_records.SWITCH] = before


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    capture = Capture()
    run_experiment(load_experiment(EXPERIMENT), "implementation", "nominal", backend="fmu2", observers=(capture,))
    n = len(capture.ticks)
    size = _batch_ticks(capture.metadata, 1.0)
    blobs = [pickle.dumps(capture.ticks[i:i + size], protocol=pickle.HIGHEST_PROTOCOL) for i in range(0, n, size)]
    codecs = {name: ChannelCodec.of(f) for name, f in capture.fields.items()}
    chunk = _chunk_bytes(codecs, capture.metadata, 1.0)
    batches = [pickle.loads(b) for b in blobs]

    def write() -> None:
        with tempfile.TemporaryDirectory() as tmp:
            plan = SessionPlan(Path(tmp) / "s.mcap", Path(tmp) / "s.part", chunk, "zstd", "bench", METADATA_RECORD,
                               capture.metadata, capture.fields)
            sink = plan.open_sink()
            for batch in batches:
                sink.write(batch)
            sink.finish()

    floats = [v for _, rows in capture.ticks for row in rows for v in (*row,) if type(v) is float]
    floats += [t for t, _ in capture.ticks]
    per_k = 1000.0 / n
    print(json.dumps({
        "benchmark": "session_writer", "experiment": EXPERIMENT.stem, "ticks": n, "batch_ticks": size,
        "floats_per_tick": round(len(floats) / n, 1), "pickled_bytes": sum(map(len, blobs)),
        "cpu_ms_per_1000_ticks": {
            "unpickle_ms": round(1e3 * per_k * _best(lambda: [pickle.loads(b) for b in blobs], args.repeat), 2),
            "write_ms": round(1e3 * per_k * _best(write, args.repeat), 2),
            "write_ms_python": round(1e3 * per_k * _best_python(write, args.repeat), 2),
            "float_repr_ms": round(1e3 * per_k * _best(lambda: tuple(map(float.__repr__, floats)), args.repeat), 2),
        },
        "native_records": native_records.library() is not None or native_records.unavailable_reason(),
        "repeat_best_of": args.repeat, "load_average": [round(x, 2) for x in os.getloadavg()],
    }, indent=1))


if __name__ == "__main__":
    main()

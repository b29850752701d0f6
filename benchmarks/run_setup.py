"""What a run costs besides its ticks, and what its session's writer costs: ms, printed as JSON.

For ``p97_rip_iafc_known`` (implementation, FMU back end), in this process after a warm-up,
best and median of ``--repeat``:

* ``fresh_plant``: an ``FmuPlant`` made (loaded, instantiated, initialized; since round 6 the
  FMU is unpacked once per process, plant_emulators/fmu/unpacked.py) and closed, as every
  ``run_experiment`` without a plant of its own does;
* ``wiring``: the controller made and the loop wired (instruments from the file);
* ``data``: a recorded run's 1000 ticks kept by a ``Recorder`` and made arrays (``data()``),
  which every run returns;
* ``session``: a recorded run's 1000 ticks handed to a ``McapSessionWriter`` as the master
  hands them, from ``start`` to the end of ``finish`` (the writer has written the footer and
  renamed the file): ``first`` is this process's first session, ``later`` the next ones.
  Since round 5 a writer whose session ended on its finish() takes the next session, warm
  (afc_hil/sessions/writer_server.py); before, every session had a freshly forked writer.

Run it against another checkout with ``PYTHONPATH=<checkout>`` from a folder outside both
(``python -m`` puts the working folder first on the writer server's path). The host's noise is
large (2x between minutes): compare checkouts in alternation, several times.

    .venv/bin/python benchmarks/run_setup.py [--repeat 15]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _loop, _make_plant, make_controller, run_experiment
from afc_hil.sessions.data import Recorder
from afc_hil.sessions.mcap_log import McapSessionWriter

from session_writer import Capture

EXPERIMENT = Path(__file__).resolve().parents[1] / "experiments" / "p97_rip_iafc_known.toml"


def _times_ms(fn, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        out.append(1e3 * (time.perf_counter() - start))
    return out


def _summary(times: list[float]) -> dict[str, float]:
    return {"best": round(min(times), 3), "median": round(statistics.median(times), 3)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=15)
    args = p.parse_args()
    exp = load_experiment(EXPERIMENT)
    cond, dist = exp.condition("implementation"), exp.disturbance("nominal", "implementation")
    capture = Capture()
    run_experiment(exp, "implementation", "nominal", backend="fmu2", observers=(capture,))
    with tempfile.TemporaryDirectory() as folder:
        sessions = iter(range(10 ** 6))

        def session() -> None:
            writer = McapSessionWriter(Path(folder) / f"s{next(sessions)}.mcap")
            writer.start(capture.metadata, capture.fields)
            for t, rows in capture.ticks:
                writer.record_rows(t, rows)
            writer.finish()

        first = _times_ms(session, 1)
        later = _times_ms(session, args.repeat)

    def fresh_plant() -> None:
        plant, _ = _make_plant(exp, "fmu2")
        plant.close()

    plant, _ = _make_plant(exp, "fmu2")
    try:
        fresh_plant()
        wiring = _times_ms(lambda: _loop(exp, cond, dist, plant, make_controller(exp, "implementation"),
                                         exp.duration, exp.seed), args.repeat)
    finally:
        plant.close()
    print(json.dumps({
        "benchmark": "run_setup", "experiment": EXPERIMENT.stem, "ticks": len(capture.ticks),
        "ms": {
            "fresh_plant": _summary(_times_ms(fresh_plant, args.repeat)),
            "wiring": _summary(wiring),
            "data": _summary(_times_ms(lambda: _recorded_data(capture), args.repeat)),
            "session_first": round(first[0], 3),
            "session_later": _summary(later),
        },
        "repeat": args.repeat, "load_average": [round(x, 2) for x in os.getloadavg()],
    }, indent=1))


def _recorded_data(capture: Capture):
    """``Recorder.data()`` of the captured run's ticks (the rows as the master hands them)."""
    recorder = Recorder()
    recorder.start(capture.metadata, capture.fields)
    for t, rows in capture.ticks:
        recorder.record_rows(t, rows)
    return recorder.data()


if __name__ == "__main__":
    main()

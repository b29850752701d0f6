"""Time the co-simulation master: 10 s of the pendulum's implementation (1000 ticks), FMU back
end, recorded to memory. Prints JSON: the loop's time, the plant's share, the controller's
(``update`` and ``diagnostics``), and the master's own per-tick overhead (the rest, including
the instruments, the reference and the recorder; each timed call adds ~0.3 us of its own).

    .venv/bin/python benchmarks/master_overhead.py [--backend fmu2] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from afc_hil.experiment.loading import load_experiment
from afc_hil.loop.master import run_loop
from afc_hil.experiment.runner import _loop, _make_plant, make_controller  # the runner's own wiring
from afc_hil.sessions.data import Recorder

ROOT = Path(__file__).resolve().parents[1]


class Timed:
    """Wraps an object's method and adds up the time spent in it."""

    def __init__(self, obj, name: str) -> None:
        self.total = 0.0
        inner = getattr(obj, name)

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.total += time.perf_counter() - t0

        setattr(obj, name, timed)


def measure(backend: str, file: str, conditions: str) -> dict:
    exp = load_experiment(ROOT / "experiments" / file)
    cond, dist = exp.condition(conditions), exp.disturbance("nominal", conditions)
    plant, _ = _make_plant(exp, backend)
    controller = make_controller(exp, conditions)
    loop = _loop(exp, cond, dist, plant, controller, exp.duration, exp.seed)
    step, outputs, ctrl = Timed(plant, "step"), Timed(plant, "outputs"), Timed(controller, "update")
    diag = Timed(controller, "diagnostics")
    t0 = time.perf_counter()
    run_loop(loop, [Recorder()], {})
    total = time.perf_counter() - t0
    plant.close()
    master = total - step.total - outputs.total - ctrl.total - diag.total
    return {"loop_s": total, "plant_s": step.total + outputs.total, "controller_s": ctrl.total,
            "controller_diagnostics_s": diag.total, "master_s": master, "ticks": loop.n_ticks,
            "master_us_per_tick": 1e6 * master / loop.n_ticks}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--backend", default="fmu2")
    p.add_argument("--file", default="p97_rip_lqr.toml")
    p.add_argument("--conditions", default="implementation")
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    runs = [measure(args.backend, args.file, args.conditions) for _ in range(args.repeat)]
    best = min(runs, key=lambda r: r["loop_s"])
    print(json.dumps({"benchmark": "master_overhead", "backend": args.backend, "file": args.file,
                      "conditions": args.conditions, "best": best,
                      "loop_s_all": [r["loop_s"] for r in runs]}, indent=2))


if __name__ == "__main__":
    main()

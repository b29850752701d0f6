"""A/B of a whole run's wall time, logging on and off, between two checkouts, for a noisy host.
Prints JSON.

``cosim_speed.py`` gives absolute figures, and on a shared VM these move by up to 2× between
minutes. This benchmark compares two checkouts in the same minutes instead. Each sample is a
fresh process in one checkout (``PYTHONPATH`` set to it) that runs ``p97_rip_iafc_known``
(implementation, nominal, FMU back end, a fresh plant each run as ``run_experiment`` makes
it) ``--runs`` times without a session and ``--runs`` times with an MCAP session (the
writer process included), alternating, and keeps the fastest of each after the first. The
checkouts alternate A, B, B, A, ... over ``--samples`` rounds; the figure per checkout is the
median of its samples, in ms, with the range.

    git worktree add --detach /tmp/base <commit>
    .venv/bin/python benchmarks/cosim_ab.py --a /tmp/base --b . [--samples 12] [--runs 9] [--compiled]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from tick_sample import interleaved, sample_env  # benchmarks/ (the script's folder)

SAMPLE = r"""
import json, sys, tempfile, time
from pathlib import Path
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.sessions.mcap_log import McapSessionWriter

root, runs = Path(sys.argv[1]), int(sys.argv[2])
exp = load_experiment(root / "experiments" / "p97_rip_iafc_known.toml")
on, off = [], []
with tempfile.TemporaryDirectory() as tmp:
    for _ in range(runs):
        t0 = time.perf_counter()
        run_experiment(exp, "implementation", "nominal", backend="fmu2")
        off.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        run_experiment(exp, "implementation", "nominal", backend="fmu2",
                       observers=(McapSessionWriter(Path(tmp) / "s.mcap"),))
        on.append(time.perf_counter() - t0)
print(json.dumps({"on_ms": 1e3 * min(on[1:]), "off_ms": 1e3 * min(off[1:])}))
"""


def sample(checkout: Path, runs: int, compiled: bool) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-c", SAMPLE, str(checkout), str(runs)], env=sample_env(checkout, compiled),
                          capture_output=True, text=True, check=True, cwd=checkout)
    return json.loads(done.stdout)


def _summary(values: list[float]) -> dict[str, float]:
    return {"median": round(statistics.median(values), 2), "min": round(min(values), 2), "max": round(max(values), 2)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", type=Path, required=True, help="checkout A (the baseline)")
    p.add_argument("--b", type=Path, required=True, help="checkout B (the change)")
    p.add_argument("--samples", type=int, default=12)
    p.add_argument("--runs", type=int, default=9, help="runs each way per sample (the first is not counted)")
    p.add_argument("--compiled", action="store_true", help="both checkouts' controllers on the compiled path")
    args = p.parse_args()
    if args.runs < 2:
        p.error("--runs must be at least 2 (the first run of each kind is a warm-up)")
    load = os.getloadavg()
    got = interleaved(args.samples, ("a", "b"), lambda key: sample(getattr(args, key).resolve(), args.runs,
                                                                  args.compiled))
    figures = {key: {kind: _summary([s[kind] for s in samples]) for kind in ("on_ms", "off_ms")}
               for key, samples in got.items()}
    print(json.dumps({
        "benchmark": "cosim_ab", "experiment": "p97_rip_iafc_known", "a": str(args.a), "b": str(args.b),
        "controller_path": "compiled" if args.compiled else "python",
        "wall_ms_best_of_runs": figures,
        "b_over_a_median": {kind: round(figures["b"][kind]["median"] / figures["a"][kind]["median"], 3)
                            for kind in ("on_ms", "off_ms")},
        "samples": args.samples, "runs": args.runs,
        "load_average_at_start": [round(x, 2) for x in load],
        "load_average_at_end": [round(x, 2) for x in os.getloadavg()],
    }, indent=1))


if __name__ == "__main__":
    main()

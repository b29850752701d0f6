"""A/B of the tick loop's CPU time between two checkouts (e.g. a ``git worktree`` of the commit
before a change, and this one), for a shared and loaded machine. Prints JSON.

Each sample is a fresh process in one checkout (``PYTHONPATH`` set to it) that builds the loop
of each experiment once (implementation, FMU back end, recorded to memory) and times
``--loops`` runs of :func:`~afc_hil.loop.master.run_loop` in CPU time (``time.process_time``),
keeping the fastest; the checkouts alternate A, B, B, A, ... over ``--samples`` rounds, and the
figure per checkout is the median of its samples' fastest run, per tick in us. The load
average is printed with them.

    git worktree add --detach /tmp/base <commit>
    .venv/bin/python benchmarks/tick_ab.py --a /tmp/base --b . [--samples 6] [--loops 15] [--compiled-b]

``--compiled-a``/``--compiled-b`` run that checkout's controllers on the compiled path
(``AFC_HIL_COMPILED=1``); otherwise both run the Python laws.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from tick_sample import SAMPLE_PRELUDE, interleaved, sample_env  # benchmarks/ (the script's folder)

FILES = ("p97_rip_lqr.toml", "p97_rip_iafc_known.toml", "p97_rip_iafc.toml", "p97_rip_dafc_lqr.toml")

SAMPLE = SAMPLE_PRELUDE + r"""
out = {}
for name, plant, loop in experiment_loops(root, files):
    out[name] = best(loop, loops)
    plant.close()
print(json.dumps(out))
"""


def sample(checkout: Path, loops: int, files: list[str], compiled: bool = False) -> dict[str, float]:
    env = sample_env(checkout, compiled)
    done = subprocess.run([sys.executable, "-c", SAMPLE, str(checkout), str(loops), *files], env=env,
                          capture_output=True, text=True, check=True, cwd=checkout)
    return json.loads(done.stdout)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", type=Path, required=True, help="checkout A (the baseline)")
    p.add_argument("--b", type=Path, required=True, help="checkout B (the change)")
    p.add_argument("--samples", type=int, default=6)
    p.add_argument("--loops", type=int, default=15)
    p.add_argument("--files", nargs="*", default=list(FILES))
    p.add_argument("--compiled-a", action="store_true", help="A's controllers on the compiled path (AFC_HIL_COMPILED=1)")
    p.add_argument("--compiled-b", action="store_true", help="B's controllers on the compiled path")
    args = p.parse_args()
    load = os.getloadavg()
    got = interleaved(args.samples, ("a", "b"), lambda key: sample(getattr(args, key).resolve(), args.loops,
                                                                  args.files, getattr(args, f"compiled_{key}")))
    med = {key: {f: statistics.median(s[f] for s in samples) for f in args.files} for key, samples in got.items()}
    print(json.dumps({
        "benchmark": "tick_ab", "a": str(args.a), "b": str(args.b), "cpu_time": "process_time, run_loop, best of loops",
        "compiled": {"a": args.compiled_a, "b": args.compiled_b},
        "us_per_tick_median": med, "b_over_a": {f: round(med["b"][f] / med["a"][f], 3) for f in args.files},
        "samples": args.samples, "loops": args.loops,
        "load_average_at_start": [round(x, 2) for x in load],
        "load_average_at_end": [round(x, 2) for x in os.getloadavg()],
    }, indent=1))


if __name__ == "__main__":
    main()

"""cProfile of the co-simulation tick loop: one experiment's run (implementation, FMU back end,
recorded to memory), repeated; prints the top functions by own time as text (not JSON: a
profile is read by eye, the figures are master_overhead.py's and cosim_speed.py's).

    .venv/bin/python benchmarks/profile_tick.py [--file p97_rip_iafc_known.toml] [--runs 20] [--top 30]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
from pathlib import Path

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _loop, _make_plant, make_controller
from afc_hil.loop.master import run_loop
from afc_hil.sessions.data import Recorder

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--file", default="p97_rip_iafc_known.toml")
    p.add_argument("--conditions", default="implementation")
    p.add_argument("--backend", default="fmu2")
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--top", type=int, default=30)
    p.add_argument("--sort", default="tottime")
    args = p.parse_args()
    exp = load_experiment(ROOT / "experiments" / args.file)
    cond, dist = exp.condition(args.conditions), exp.disturbance("nominal", args.conditions)
    plant, _ = _make_plant(exp, args.backend)
    loop = _loop(exp, cond, dist, plant, make_controller(exp, args.conditions), exp.duration, exp.seed)
    profile = cProfile.Profile()
    profile.enable()
    for _ in range(args.runs):
        run_loop(loop, [Recorder()], {})
    profile.disable()
    plant.close()
    pstats.Stats(profile).sort_stats(args.sort).print_stats(args.top)


if __name__ == "__main__":
    main()

"""Where a tick's CPU time goes, by replacing one part at a time with a replay of what it did in
a real run; A/B between two checkouts, for a shared and loaded machine. Prints JSON.

Per experiment (implementation, FMU back end, recorded to memory), in one process per sample:
the tick loop (:func:`~afc_hil.loop.master.run_loop`) is timed in CPU time
(``time.process_time``, best of ``--loops``) as it is (``full``), with the plant replaced by a
replay of the real run's outputs (``plant_replayed``: ``outputs()`` hands back tick k's
recorded y, ``step`` does nothing), with the controller replaced by a replay of its recorded u
and diagnostics (``controller_replayed``), with only its ``diagnostics`` replayed
(``diagnostics_replayed``), and with both plant and controller replayed (``both_replayed``).
Every replay sees the same inputs the real part saw, so the other parts take the same paths.
Per tick in us::

    plant        = full - plant_replayed         (set input, doStep, get outputs: ctypes and C)
    controller   = full - controller_replayed    (update and diagnostics)
    diagnostics  = full - diagnostics_replayed   (the diagnostics call alone)
    master       = both_replayed                 (instruments, reference, the two sides, rows,
                                                  recorder; includes the replays' own ~0.3 us)

Samples alternate between the checkouts A, B, B, A, ...; each figure is the median over the
samples. The load average is printed with them.

    git worktree add --detach /tmp/base <commit>
    .venv/bin/python benchmarks/tick_breakdown.py --a /tmp/base --b . [--samples 4] [--loops 9] [--compiled-b]

``--compiled-a``/``--compiled-b``: that checkout's controllers on the compiled path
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

FILES = ("p97_rip_iafc_known.toml", "p97_rip_lqr.toml")

SAMPLE = SAMPLE_PRELUDE + r'''


class ReplayPlant:
    def __init__(self, plant, ys):
        self.spec, self._ys, self._k = plant.spec, ys, 0
    def reset(self, params=None, x0=None):
        self._k = 0
    def step(self, u, dt):
        self._k += 1
    def outputs(self):
        return self._ys[self._k]
    def set_parameters(self, params):
        pass


class ReplayController:
    def __init__(self, controller, us, diags):
        self.id, self.safe_output, self.mode = controller.id, controller.safe_output, "balance"
        self._us, self._diags, self._k = us, diags, 0
    def reset(self):
        self._k = 0
    def update(self, k, t, sensors, reference):
        self._k = k
        return self._us[k]
    def diagnostics(self):
        return self._diags[self._k]


out = {}
for name, plant, loop in experiment_loops(root, files):
    rec = Recorder()
    run_loop(loop, [rec], {})
    data = rec.data()
    state, control, diag = data.channel("/plant/state"), data.channel("/control"), data.channel("/controller/diagnostics")
    ys = [tuple(float(state[n][k]) for n in plant.spec.output_names) for k in range(loop.n_ticks)]
    names = [n for n in diag if n != "t"]
    diags = [{n: float(diag[n][k]) for n in names} for k in range(loop.n_ticks)]
    us = [float(u) for u in control["u"]]
    controller = loop.controller
    full = best(loop, loops)
    plant_replayed = best(dataclasses.replace(loop, plant=ReplayPlant(plant, ys)), loops)
    controller_replayed = best(dataclasses.replace(loop, controller=ReplayController(controller, us, diags)), loops)
    replay_diag = ReplayController(controller, us, diags)
    real_update = controller.update
    def update(k_, t, sensors, reference):
        replay_diag._k = k_
        return real_update(k_, t, sensors, reference)
    controller.update, controller.diagnostics = update, replay_diag.diagnostics
    diagnostics_replayed = best(loop, loops)
    del controller.update, controller.diagnostics
    both = best(dataclasses.replace(loop, plant=ReplayPlant(plant, ys), controller=ReplayController(controller, us, diags)), loops)
    plant.close()
    out[name] = {"full": full, "plant": full - plant_replayed, "controller": full - controller_replayed,
                 "diagnostics": full - diagnostics_replayed, "master": both}
print(json.dumps(out))
'''


def sample(checkout: Path, loops: int, files: list[str], compiled: bool = False) -> dict:
    env = sample_env(checkout, compiled)
    done = subprocess.run([sys.executable, "-c", SAMPLE, str(checkout), str(loops), *files], env=env,
                          capture_output=True, text=True, cwd=checkout)
    if done.returncode != 0:
        raise SystemExit(f"sample in {checkout} failed: {done.stderr.strip().splitlines()[-1]}")
    return json.loads(done.stdout)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", type=Path, required=True, help="checkout A (the baseline)")
    p.add_argument("--b", type=Path, help="checkout B (the change); none: A alone")
    p.add_argument("--samples", type=int, default=4)
    p.add_argument("--loops", type=int, default=9)
    p.add_argument("--files", nargs="*", default=list(FILES))
    p.add_argument("--compiled-a", action="store_true", help="A's controllers on the compiled path (AFC_HIL_COMPILED=1)")
    p.add_argument("--compiled-b", action="store_true", help="B's controllers on the compiled path")
    args = p.parse_args()
    load = os.getloadavg()
    sides = ("a", "b") if args.b is not None else ("a",)
    got = interleaved(args.samples, sides, lambda key: sample(getattr(args, key).resolve(), args.loops, args.files,
                                                             getattr(args, f"compiled_{key}")))
    med = {key: {f: {part: round(statistics.median(s[f][part] for s in samples), 2) for part in samples[0][f]}
                 for f in args.files} for key, samples in got.items()}
    print(json.dumps({"benchmark": "tick_breakdown", "checkouts": {k: str(getattr(args, k)) for k in sides},
                      "compiled": {k: getattr(args, f"compiled_{k}") for k in sides},
                      "cpu_time": "process_time, run_loop, best of loops, us per tick, median over samples",
                      "us_per_tick": med, "samples": args.samples, "loops": args.loops,
                      "load_average_at_start": [round(x, 2) for x in load],
                      "load_average_at_end": [round(x, 2) for x in os.getloadavg()]}, indent=1))


if __name__ == "__main__":
    main()

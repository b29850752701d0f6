"""Where a tick's CPU time goes, by replacing one part at a time with a replay of what it did in
a real run; A/B between two checkouts, for a shared and loaded machine. Prints JSON.

Per experiment (implementation, FMU back end, recorded to memory), in one process per sample:
the tick loop (:func:`~afc_hil.loop.master.run_loop`) is timed in CPU time
(``time.process_time``, best of ``--loops``) as it is (``full``), with the plant replaced by a
replay of the real run's outputs (``plant_replayed``: ``outputs()`` hands back tick k's
recorded y, ``step`` does nothing), with the controller replaced by a replay of its recorded u,
mode and diagnostics (``controller_replayed``; its diagnostics row where it has one, as the
master calls it), with only its diagnostics replayed (``diagnostics_replayed``), and with both
plant and controller replayed (``both_replayed``). The replays are :mod:`replay_loop`'s (since
round 9; before, the sample's own, which replayed the diagnostics as dicts and the mode as
"balance"). Every replay sees the same inputs the real part saw, so the other parts take the
same paths.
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

# The replays are benchmarks/replay_loop.py's (this folder, put on the sample's path), run
# against the checkout's own afc_hil: the plant's outputs, the controller's u, mode and
# diagnostics (its row where it has one) of a real run, handed back in tick order.
SAMPLE = SAMPLE_PRELUDE + r'''
import os
sys.path.insert(0, os.environ["AFC_HIL_BENCH_DIR"])
import replay_loop


def diagnostics_only_replayed(controller, rec):
    """The real update, the diagnostics handed back from the recording (the tick update saw)."""
    replayed, real_update = replay_loop.ReplayController(controller, rec), controller.update

    def update(k, t, sensors, reference):
        replayed._k = k
        return real_update(k, t, sensors, reference)

    controller.update = update
    if rec.diagnostics_by_row:
        controller.diagnostics_row = replayed._row
    else:
        controller.diagnostics = lambda: replayed._keys if replayed._k < 0 else replayed._diag[replayed._k]
    return [name for name in ("update", "diagnostics_row", "diagnostics") if name in vars(controller)]


out = {}
for name, plant, loop in experiment_loops(root, files):
    rec = replay_loop.record_run(loop)
    controller = loop.controller
    full = best(loop, loops)
    plant_replayed = best(replay_loop.replay(loop, rec, controller=False), loops)
    controller_replayed = best(replay_loop.replay(loop, rec, plant=False), loops)
    patched = diagnostics_only_replayed(controller, rec)
    diagnostics_replayed = best(loop, loops)
    for attr in patched:
        delattr(controller, attr)
    both = best(replay_loop.replay(loop, rec), loops)
    plant.close()
    out[name] = {"full": full, "plant": full - plant_replayed, "controller": full - controller_replayed,
                 "diagnostics": full - diagnostics_replayed, "master": both}
print(json.dumps(out))
'''


def sample(checkout: Path, loops: int, files: list[str], compiled: bool = False) -> dict:
    env = {**sample_env(checkout, compiled), "AFC_HIL_BENCH_DIR": str(Path(__file__).resolve().parent)}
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

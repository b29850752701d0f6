"""The part of a tick-timing sample that :mod:`tick_ab` and :mod:`tick_breakdown` share: the
source text a fresh process in one checkout runs (``python -c``) to build each experiment's tick
loop (implementation, FMU back end) and time :func:`~afc_hil.loop.master.run_loop` in CPU time.

The text is source, not an import, so that it runs against the checkout on ``PYTHONPATH``
(A or B), not this one. It defines ``best(loop, loops)`` (the fastest of ``loops`` runs in
``time.process_time``, us per tick) and ``experiment_loops(root, files)`` (yields
``(name, plant, loop)`` per experiment file), and reads ``root, loops, files`` from ``sys.argv``.

:func:`interleaved` takes the samples of two checkouts in turns (A, B, B, A, ...).
:func:`sample_env` is the sample process's environment: the checkout on ``PYTHONPATH``, the
controllers' path chosen (``AFC_HIL_COMPILED`` 1 or 0, :mod:`afc_hil.controllers.compiled`; a
checkout without the compiled path ignores it), and the checkout's own FMU folder
(:func:`checkout_fmu_dir`): two checkouts whose FMU sources or compiler flags differ would
otherwise rebuild each other's FMUs, in turns, in the one default folder.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["SAMPLE_PRELUDE", "checkout_fmu_dir", "interleaved", "sample_env"]


def interleaved(samples: int, sides: Sequence[str], take: Callable[[str], dict]) -> dict[str, list[dict]]:
    """``take(side)`` ``samples`` times for each side, the sides' order reversed every other
    round (A, B, B, A, ...), so that a slow minute of a shared host falls on both alike."""
    got: dict[str, list[dict]] = {side: [] for side in sides}
    for r in range(samples):
        for side in (sides if r % 2 == 0 else sides[::-1]):
            got[side].append(take(side))
    return got


def sample_env(checkout: Path, compiled: bool) -> dict[str, str]:
    """The environment of a sample process in ``checkout``, on the compiled path or the Python one."""
    # One BLAS thread: process_time counts every thread of the process, and OpenBLAS's threads spin
    # for a while after each LQR design (every reset of rip_lqr, rip_dafc_lqr), which made those
    # experiments' tick look 2x dearer than it is (as a sweep worker runs, threadpoolctl).
    return {**os.environ, "PYTHONPATH": str(checkout), "AFC_HIL_COMPILED": "1" if compiled else "0",
            "OPENBLAS_NUM_THREADS": "1", "AFC_HIL_FMU_DIR": str(checkout_fmu_dir(checkout))}


def checkout_fmu_dir(checkout: Path) -> Path:
    """The FMU folder of ``checkout``'s samples: one per checkout path, under the system's
    temporary folder (built there by the first sample, then reused)."""
    key = hashlib.sha256(str(Path(checkout).resolve()).encode()).hexdigest()[:12]
    return Path(tempfile.gettempdir()) / "afc-hil-ab-fmus" / key

SAMPLE_PRELUDE = r'''
import dataclasses, json, sys, time
from pathlib import Path
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _loop, _make_plant, make_controller
from afc_hil.loop.master import run_loop
from afc_hil.sessions.data import Recorder


def best(loop, loops):
    b = float("inf")
    for _ in range(loops):
        t0 = time.process_time()
        run_loop(loop, [Recorder()], {})
        b = min(b, time.process_time() - t0)
    return 1e6 * b / loop.n_ticks


def experiment_loops(root, files):
    for name in files:
        exp = load_experiment(root / "experiments" / name)
        cond, dist = exp.condition("implementation"), exp.disturbance("nominal", "implementation")
        plant, _ = _make_plant(exp, "fmu2")
        yield name, plant, _loop(exp, cond, dist, plant, make_controller(exp, "implementation"),
                                 exp.duration, exp.seed)


root, loops, files = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
'''

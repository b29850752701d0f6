"""``afc-hil run EXPERIMENT.toml``: one co-simulated experiment, logged and reviewed.

Writes ``DIR/session.mcap`` (the MCAP session), ``DIR/metrics.json`` and ``DIR/figure.png``
(default ``DIR = runs/<name>-<conditions>-<disturbance>``), prints the metrics as a table and
the paths. Bad experiment files, plant and FMU errors are one-line ``UserError``s.
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from afc_hil.experiment.loading import BACKENDS
from afc_hil.cli import COMMANDS, UserError

CONDITIONS = ("ideal", "implementation")


@COMMANDS.register("run")
def add_run(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run one experiment; write session.mcap, metrics.json, figure.png")
    p.add_argument("experiment", type=Path, help="experiment file (TOML)")
    p.add_argument("--conditions", choices=CONDITIONS, default="implementation")
    p.add_argument("--disturbance", default="nominal", help="a disturbance the experiment file defines")
    p.add_argument("--out", type=Path, default=None, help="output folder (default runs/<name>-<conditions>-<disturbance>)")
    p.add_argument("--seed", type=int, default=None, help="seed of every random stream (default: the file's)")
    p.add_argument("--duration", type=float, default=None, help="experiment time in s (default: the file's)")
    p.add_argument("--backend", choices=BACKENDS, default=None, help="plant back end (default: the file's)")
    p.set_defaults(func=run)


def bench_errors() -> tuple[type[BaseException], ...]:
    """The errors a user's input can cause in a run (reported as one line, not a traceback)."""
    from afc_hil.experiment.loading import ExperimentError
    from afc_hil.loop.master import RunError
    from afc_hil.sessions.mcap_log import SessionFileError
    from afc_hil.review.metrics import MetricsError
    from plant_emulators.plant import PlantError

    errors: list[type[BaseException]] = [ExperimentError, RunError, PlantError, SessionFileError, MetricsError]
    try:
        from plant_emulators.fmu.backend import FmuFileError

        errors.append(FmuFileError)
    except ImportError:
        pass
    return tuple(errors)


@contextmanager
def progress_bar(console: Console, label: str):
    """A rich progress bar; yields the ``progress(fraction)`` callback the runner calls."""
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeElapsedColumn(), console=console, transient=True) as bar:
        task = bar.add_task(label, total=1.0)
        yield lambda fraction: bar.update(task, completed=fraction)


def run(args: argparse.Namespace) -> int:
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.sessions.mcap_log import McapSessionWriter
    from afc_hil.experiment.runner import run_experiment
    from afc_hil.review.outputs import metrics_table, write_outputs

    if args.duration is not None and not args.duration > 0:
        raise UserError(f"--duration must be > 0 s, got {args.duration}")
    console = Console()
    try:
        exp = load_experiment(args.experiment)
        exp.disturbance(args.disturbance, args.conditions)  # both known, and allowed together: before any folder
        out = args.out or Path("runs") / f"{exp.name}-{args.conditions}-{args.disturbance}"
        out.mkdir(parents=True, exist_ok=True)
        session = out / "session.mcap"
        with progress_bar(console, f"{exp.name} ({args.conditions}, {args.disturbance})") as progress:
            data = run_experiment(exp, conditions=args.conditions, disturbance=args.disturbance,
                                  observers=(McapSessionWriter(session),), duration=args.duration,
                                  seed=args.seed, backend=args.backend, progress=progress)
        metrics, metrics_path, figure_path = write_outputs(data, out)
    except bench_errors() as exc:
        raise UserError(str(exc)) from exc
    console.print(metrics_table(metrics, data.metadata, f"{exp.name}: {args.conditions}, {args.disturbance}"))
    for path in (session, metrics_path, figure_path):
        console.print(f"wrote {path}")
    return 0

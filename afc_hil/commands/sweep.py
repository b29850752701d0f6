"""``afc-hil sweep SWEEP.toml --out DIR``: run a sweep (docs/sweeps.md).

Writes ``DIR/points.parquet`` and ``DIR/points.csv`` (one row per point: its parameters,
seed, every metric, each rule's verdict, the error of a point that failed), the figures
(``success_map.png``, ``heatmap_<metric>.png`` or ``line_<metric>.png``) and the journal
``DIR/points.jsonl``; with ``--sessions`` the sessions in ``DIR/sessions/``.

Ctrl-C stops it at once: the workers are stopped, the table of the points that finished
is written, exit code 130; ``--resume`` then runs only the missing points. A malformed
sweep file is one line and exit code 2.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
from rich.text import Text

from afc_hil.cli import COMMANDS, UserError, check_output_folder


@COMMANDS.register("sweep")
def add_sweep(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="run a sweep file: a table of every point, success maps, heatmaps")
    p.add_argument("sweep", type=Path, help="sweep file (TOML)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--executor", choices=("processes", "dask"), default="processes",
                   help="local worker processes (default) or a Dask LocalCluster")
    p.add_argument("--scheduler", default=None, help="tcp://HOST:PORT of an existing Dask scheduler (implies --executor dask)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: one per core)")
    p.add_argument("--sessions", nargs="?", const="all", default="none", choices=("none", "all", "failed"),
                   help="keep every session (--sessions), or those whose success rule failed (--sessions failed)")
    p.add_argument("--resume", action="store_true", help="keep the finished points in --out and run only the others")
    p.set_defaults(func=sweep_command)


class RateColumn(ProgressColumn):
    """Points per second since the bar started."""

    def render(self, task) -> Text:
        speed = task.finished_speed or task.speed
        return Text(f"{speed:.2f} points/s" if speed else "-- points/s")


def sweep_command(args: argparse.Namespace) -> int:
    from afc_hil.sweeps.engine import run_sweep
    from afc_hil.sweeps.executors import ExecutorOptions, warm_up
    from afc_hil.sweeps.figures import draw_figures
    from afc_hil.sweeps.spec import SweepError, load_sweep
    from afc_hil.sessions.out_lock import FolderInUseError, OutputLock

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers must be >= 1, got {args.workers}")
    check_output_folder(args.out)
    executor = "dask" if args.scheduler is not None else args.executor
    options = ExecutorOptions(args.workers, args.scheduler)
    warm_up(executor, options)  # the workers' fork server imports while the sweep file loads
    try:
        sweep = load_sweep(args.sweep)
    except SweepError as exc:
        raise UserError(str(exc)) from exc
    console = Console(stderr=True)
    try:  # one command per folder, held to the last rename (docs/review.md, "Output folders")
        lock = OutputLock(args.out).acquire()
    except (FolderInUseError, OSError) as exc:
        raise UserError(str(exc)) from None
    with lock:
        with Progress(TextColumn(sweep.name), BarColumn(), MofNCompleteColumn(), RateColumn(), TextColumn("left"),
                      TimeRemainingColumn(), console=console) as bar:
            tasks: list = []

            def progress(done: int, total: int) -> None:
                if not tasks:  # created at the resumed count, so the rate counts only points run now
                    tasks.append(bar.add_task("points", total=total, completed=done))
                bar.update(tasks[0], completed=done, total=total)

            try:
                outcome = run_sweep(sweep, args.out, executor, options, args.sessions, args.resume, progress)
            except KeyboardInterrupt:
                bar.stop()
                console.print(f"interrupted: the finished points are in {args.out / 'points.parquet'}; "
                              f"--resume runs the others")
                raise
            except OSError as exc:  # no scheduler at --scheduler, an output that cannot be written
                raise UserError(f"sweep {args.sweep}: {exc}") from exc
        figures = draw_figures(sweep, outcome.table.to_pylist(), args.out)
    print(f"{outcome.points} points ({outcome.ran} run now, {outcome.failed} failed)")
    for path in (outcome.parquet, outcome.csv, *figures):
        print(f"wrote {path}")
    return 0

"""``afc-hil reproduce --out DIR``: every design in both conditions, the claims, the sweeps;
writes ``DIR/report.html`` and ``DIR/report.md`` (docs/review.md).

Ctrl-C stops it at once: the workers are terminated, and every file is whole or absent (each
is written under a temporary name and renamed); exit code 130.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from afc_hil.cli import COMMANDS, UserError, check_output_folder


@COMMANDS.register("reproduce")
def add_reproduce(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="reproduce the papers: every design, the claims, report.html/.md")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--experiments", type=Path, default=None, help="folder of experiment files (default: the project's)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: the CPU count)")
    p.set_defaults(func=reproduce_command)


def reproduce_command(args: argparse.Namespace) -> int:
    from afc_hil.experiment.loading import ExperimentError
    from afc_hil.reproduction.report import EXPERIMENTS_DIR, reproduce
    from afc_hil.sweeps.spec import SweepError
    from afc_hil.sessions.out_lock import FolderInUseError, OutputLock

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers must be >= 1, got {args.workers}")
    check_output_folder(args.out)
    try:  # one command per folder, held to the last rename (docs/review.md, "Output folders")
        lock = OutputLock(args.out).acquire()
    except (FolderInUseError, OSError) as exc:
        raise UserError(str(exc)) from None
    console = Console()
    with lock, Progress(TextColumn("reproducing"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console) as bar:
        task = bar.add_task("runs", total=None)
        try:
            md, page = reproduce(args.out, lambda done, total: bar.update(task, completed=done, total=total),
                                 args.experiments or EXPERIMENTS_DIR, args.workers)
        except (ExperimentError, SweepError, FileNotFoundError) as exc:
            raise UserError(str(exc)) from exc
    console.print(f"wrote {page}\nwrote {md}")
    return 0

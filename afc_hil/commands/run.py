"""``afc-hil run EXPERIMENT.toml``: one co-simulated experiment, logged and reviewed.

Writes ``DIR/session.mcap`` (the MCAP session), ``DIR/metrics.json`` and ``DIR/figure.png``
(``DIR``: ``--out``, else ``<[logging] out_dir>/<conditions>-<disturbance>``, else
``runs/<name>-<conditions>-<disturbance>``), prints the metrics as a table and the paths.
Bad experiment files, plant and FMU errors, and an output folder that cannot be written are
one-line ``UserError``s.

What a user finds in ``DIR`` is always one run's (docs/review.md, "Output folders"):

* the folder is created only when the run starts (after the experiment file, the controller,
  the plant and its FMU were accepted): a refused run creates nothing;
* when the run starts, the outputs of an earlier run in ``DIR`` (``session.mcap``,
  ``metrics.json``, ``figure.png`` and temporaries of an interrupted run) are removed, so
  an interrupted run never leaves old metrics beside its new session;
* every file is written under a temporary name and renamed into place (the session when its
  writer is done, also when the run is killed; the metrics and the figure when both are).
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from afc_hil.experiment.loading import BACKENDS
from afc_hil.cli import COMMANDS, UserError, check_output_folder
from afc_hil.commands.faults import add_fault_option, cosim_faults

CONDITIONS = ("ideal", "implementation")
#: The files a run writes into its folder (an earlier run's are removed when a run starts).
RUN_OUTPUTS = ("session.mcap", "metrics.json", "figure.png")


@COMMANDS.register("run")
def add_run(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run one experiment; write session.mcap, metrics.json, figure.png")
    p.add_argument("experiment", type=Path, help="experiment file (TOML)")
    p.add_argument("--conditions", choices=CONDITIONS, default="implementation")
    p.add_argument("--disturbance", default="nominal", help="a disturbance the experiment file defines")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: <[logging] out_dir>/<conditions>-<disturbance>, "
                   "else runs/<name>-<conditions>-<disturbance>)")
    p.add_argument("--seed", type=int, default=None, help="seed of every random stream (default: the file's)")
    p.add_argument("--duration", type=float, default=None, help="experiment time in s (default: the file's)")
    p.add_argument("--backend", choices=BACKENDS, default=None, help="plant back end (default: the file's)")
    add_live_arguments(p)
    add_fault_option(p)
    p.add_argument("--pace", type=float, default=None, metavar="P",
                   help="run at P experiment s per wall-clock s (default with --live: 1, real time; docs/live.md)")
    p.add_argument("--tick-deadline", type=float, default=None, metavar="S",
                   help="wall-time s a tick may take, inf for none (default: the file's [run] tick_deadline_s, "
                        "else 1; docs/user_models.md)")
    p.set_defaults(func=run)


def add_live_arguments(p: argparse.ArgumentParser) -> None:
    """``--live [PORT]``: serve the run's channels to Foxglove on 127.0.0.1 (docs/live.md)."""
    p.add_argument("--live", type=int, nargs="?", const=8765, default=None, metavar="PORT",
                   help="serve every channel live over the Foxglove WebSocket protocol on 127.0.0.1:PORT (default 8765)")


def bench_errors() -> tuple[type[BaseException], ...]:
    """The errors a user's input can cause in a run (reported as one line, not a traceback)."""
    from afc_hil.experiment.loading import ExperimentError
    from afc_hil.loop.master import RunError
    from afc_hil.sessions.mcap_log import SessionFileError
    from afc_hil.review.metrics import MetricsError
    from plant_emulators.plant import PlantError

    from afc_hil.sessions.out_lock import FolderInUseError

    errors: list[type[BaseException]] = [ExperimentError, RunError, PlantError, SessionFileError, MetricsError,
                                         FolderInUseError]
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


class FreshFolder:
    """Observer that, when the run starts, creates the run's folder and removes an earlier
    run's outputs from it (``names`` and temporaries); it records nothing.

    Put it before the session writer: the master starts observers in order.
    """

    def __init__(self, folder: Path, names: tuple[str, ...] = RUN_OUTPUTS, lock=None) -> None:
        self.folder, self.names, self.lock = folder, names, lock  # lock: the run's OutputLock on folder

    def start(self, metadata, fields) -> None:
        from afc_hil.sessions.atomic import remove_partials
        from afc_hil.sessions.mcap_log import SessionFileError

        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            if self.lock is not None:
                self.lock.acquire()  # before anything is removed: a folder in use is refused
            for name in self.names:
                (self.folder / name).unlink(missing_ok=True)
            remove_partials(self.folder)
        except OSError as exc:
            raise SessionFileError(f"cannot prepare output folder {self.folder}: {exc.strerror or exc}") from None

    def record_rows(self, t: float, rows: tuple) -> None:
        """Nothing to record."""

    def record(self, t: float, messages) -> None:
        """Nothing to record."""

    def finish(self) -> None:
        """Nothing to close."""


def output_folder(args: argparse.Namespace, exp) -> Path:
    """``--out``, else ``<[logging] out_dir>/<conditions>-<disturbance>``, else
    ``runs/<name>-<conditions>-<disturbance>``."""
    if args.out is not None:
        return args.out
    out_dir = exp.logging.get("out_dir")
    if out_dir:
        return Path(out_dir) / f"{args.conditions}-{args.disturbance}"
    return Path("runs") / f"{exp.name}-{args.conditions}-{args.disturbance}"


def _write_outputs(data, out: Path) -> tuple[dict, Path, Path]:
    """``metrics.json`` and ``figure.png`` written in a staging folder, then renamed into ``out``."""
    from afc_hil.review.outputs import write_outputs
    from afc_hil.sessions.atomic import staging_folder

    try:
        with staging_folder(out) as stage:
            metrics, metrics_path, figure_path = write_outputs(data, stage)
    except OSError as exc:  # the folder went away, the disk is full
        raise UserError(f"cannot write the outputs in {out}: {exc.strerror or exc}") from exc
    return metrics, out / metrics_path.name, out / figure_path.name


def run(args: argparse.Namespace) -> int:
    from afc_hil.experiment.loading import check_duration, load_experiment
    from afc_hil.sessions.mcap_log import McapSessionWriter
    from afc_hil.sessions.processes import start_server
    from afc_hil.experiment.runner import run_experiment
    from afc_hil.review.outputs import metrics_table
    from afc_hil.live.cosim import cosim_live, live_errors
    from afc_hil.faults.record import annotate, fault_channel
    from afc_hil.sessions.out_lock import OutputLock

    if args.duration is not None and not args.duration > 0:
        raise UserError(f"--duration must be > 0 s, got {args.duration}")
    start_server()  # the session writer server loads while the experiment does
    console = Console()
    try:
        exp = cosim_faults(load_experiment(args.experiment), args.fault)
        exp.disturbance(args.disturbance, args.conditions)  # both known, and allowed together
        if args.duration is not None:
            check_duration(exp, args.duration, conditions=args.conditions)  # what a run holds (docs/experiments.md, "Bounds")
        out = output_folder(args, exp)
        check_output_folder(out, "--out" if args.out is not None else "[logging] out_dir")
        session = out / "session.mcap"
        with OutputLock(out, "--out" if args.out is not None else "[logging] out_dir") as lock:  # held to the last rename
            with cosim_live(args.live, args.pace, console.print) as live:
                observers = (FreshFolder(out, lock=lock), *live.before, fault_channel(McapSessionWriter(session), exp.faults), *live.after)
                with progress_bar(console, f"{exp.name} ({args.conditions}, {args.disturbance})") as progress:
                    data = run_experiment(exp, conditions=args.conditions, disturbance=args.disturbance,
                                          observers=observers, duration=args.duration,
                                          seed=args.seed, backend=args.backend, progress=progress,
                                          tick_deadline_s=args.tick_deadline)
                    annotate(data, exp.faults)  # the /faults channel (docs/faults.md)
            if live.summary():
                console.print(live.summary())
            metrics, metrics_path, figure_path = _write_outputs(data, out)
    except (*bench_errors(), *live_errors()) as exc:
        raise UserError(str(exc)) from exc
    console.print(metrics_table(metrics, data.metadata, f"{exp.name}: {args.conditions}, {args.disturbance}"))
    for path in (session, metrics_path, figure_path):
        console.print(f"wrote {path}")
    return 0

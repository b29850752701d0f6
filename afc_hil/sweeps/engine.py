"""Run a sweep: plan its points, run the missing ones on an executor, write the table.

    outcome = run_sweep(load_sweep("sweeps/x.toml"), Path("out/x"))

Every finished point is appended to the journal (``points.jsonl``) at once; the table
(``points.parquet``, ``points.csv``) is written at the end from the finished points, and also
when the sweep is interrupted (then from the journal read back, so that it holds exactly the
points ``--resume`` will not run again, and the interruption re-raised). ``resume=True`` keeps
the journal and runs only the points not in it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from afc_hil.sweeps.executors import EXECUTORS, ExecutorOptions
from afc_hil.sweeps.journal import Journal, read_journal
from afc_hil.sweeps.point_run import SESSIONS, PointResult, PointTask
from afc_hil.sweeps.points import Point, plan_points
from afc_hil.sweeps.spec import Sweep
from afc_hil.sweeps.table import arrow_table, table_rows, write_table

#: progress(done, total): called once before the first point and after each finished one.
Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep left: its table (a ``pyarrow.Table``), the files, the counts."""

    table: object
    parquet: Path
    csv: Path
    points: int
    ran: int
    failed: int


def run_sweep(sweep: Sweep, out_dir: Path, executor: str = "processes", options: ExecutorOptions = ExecutorOptions(),
              sessions: str = "none", resume: bool = False, progress: Progress | None = None) -> SweepOutcome:
    """Run ``sweep``'s points that are not finished yet and write its table into ``out_dir``.

    Parameters
    ----------
    executor : str
        A name of :data:`~afc_hil.sweeps.executors.EXECUTORS` (``processes``, ``dask``).
    sessions : {"none", "all", "failed"}
        Which points keep their session (``out_dir/sessions/``).
    resume : bool
        Keep the points of an earlier, interrupted sweep in ``out_dir`` and run only the others.

    Raises
    ------
    KeyboardInterrupt
        After the table of the finished points is written.
    """
    if sessions not in SESSIONS:
        raise ValueError(f"sessions must be one of {', '.join(SESSIONS)}, got {sessions!r}")
    run_points = EXECUTORS.get(executor)
    out_dir = out_dir.resolve()
    points = plan_points(sweep)
    results = read_journal(out_dir) if resume else {}
    missing = [p for p in points if p.key not in results]
    tasks = [PointTask(p, sweep.rules, sessions, str(out_dir / "sessions")) for p in missing]
    done = len(points) - len(missing)
    ran = 0
    if progress is not None:
        progress(done, len(points))

    def finished(result: PointResult) -> None:
        nonlocal done, ran
        journal.append(result)
        results[result.key] = result
        done, ran = done + 1, ran + 1
        if progress is not None:
            progress(done, len(points))

    with Journal(out_dir, fresh=not resume) as journal:
        try:
            run_points(tasks, finished, options)
        except BaseException:
            # A Ctrl-C may land between a point's journal line and its entry here: the table
            # of an interrupted sweep is the journal's, which is what --resume reads back.
            results = read_journal(out_dir)
            raise
        finally:
            table = _write(sweep, points, results, out_dir)
    return SweepOutcome(table[0], table[1], table[2], len(points), ran,
                        sum(1 for p in points if p.key in results and results[p.key].error))


def _write(sweep: Sweep, points: list[Point], results: dict[str, PointResult], out_dir: Path):
    rule_names = [r.name for r in sweep.rules]
    table = arrow_table(table_rows(points, results, rule_names), [a.name for a in sweep.axes], rule_names)
    return (table, *write_table(table, out_dir))


__all__ = ["SweepOutcome", "run_sweep"]

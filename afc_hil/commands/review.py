"""``afc-hil review SESSION.mcap``: the figure and the metrics of a recorded session.

Reads any session the bench wrote, a truncated one included (a killed run), and says how
much of it was recovered. The figure's format is ``--out``'s suffix (any format matplotlib
writes: .png, .svg, .pdf ...); an existing file of that name is replaced once the new figure
is complete (it is written under a temporary name and renamed).

``afc-hil review --recover OUT.mcap SESSION.mcap`` writes instead a complete, indexed MCAP
file from a truncated session (what the bench's reader recovers, rewritten by the ``mcap``
library's writer: :mod:`afc_hil.review.recover`), which any MCAP tool reads (docs/review.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from afc_hil.cli import COMMANDS, UserError, check_output_file


@COMMANDS.register("review")
def add_review(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("review", help="figure and metrics of a recorded session (truncated ones too)")
    p.add_argument("session", type=Path, help="an MCAP session written by the bench")
    p.add_argument("--out", type=Path, default=None, help="figure file, its format from its suffix: .png, .svg, .pdf ... (default: SESSION with .png)")
    p.add_argument("--recover", type=Path, default=None, metavar="OUT.mcap",
                   help="write a complete, indexed MCAP file OUT.mcap from a truncated session (a killed run), "
                        "readable by any MCAP tool; no figure")
    p.set_defaults(func=review)


def figure_formats() -> dict[str, str]:
    """The file formats matplotlib writes (suffix without the dot -> description)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return FigureCanvasBase.get_supported_filetypes()


def review(args: argparse.Namespace) -> int:
    if args.recover is not None:
        return recover(args)
    from afc_hil.review.figures import session_figure, session_heading
    from afc_hil.sessions.atomic import atomic_path
    from afc_hil.sessions.mcap_log import SessionFileError, read_session_status
    from afc_hil.review.metrics import MetricsError, compute_metrics
    from afc_hil.review.outputs import metrics_table

    out = args.out or args.session.with_suffix(".png")
    check_output_file(out, figure_formats(), "--out" if args.out is not None else "figure")
    console = Console()
    try:
        data, status = read_session_status(args.session)
        if status.ticks == 0:
            raise UserError(f"{args.session}: no complete tick could be recovered ({status.describe()})")
        metrics = compute_metrics(data)
        with atomic_path(out) as temporary:
            session_figure(data, temporary)
        figure = out
    except (SessionFileError, MetricsError) as exc:
        raise UserError(str(exc)) from exc
    except OSError as exc:  # the folder went away, the disk is full
        raise UserError(f"cannot write {out}: {exc.strerror or exc}") from exc
    md = data.metadata
    title = session_heading(md)
    console.print(f"{args.session}: {status.describe()}")
    if not status.complete:
        console.print("[yellow]the session is truncated: the metrics cover only the recovered part[/yellow]")
    console.print(metrics_table(metrics, md, title))
    console.print(f"wrote {figure}")
    return 0


def recover(args: argparse.Namespace) -> int:
    """``--recover OUT.mcap``: the complete file; one line saying what it holds."""
    from afc_hil.review.recover import recover_session
    from afc_hil.sessions.mcap_log import SessionFileError

    check_output_file(args.recover, {"mcap": "MCAP"}, "--recover")
    if args.recover.resolve() == args.session.resolve():
        raise UserError(f"--recover {args.recover}: is the session itself; name another file")
    try:
        recovered = recover_session(args.session, args.recover)
    except SessionFileError as exc:
        raise UserError(str(exc)) from exc
    except OSError as exc:  # the folder went away, the disk is full
        raise UserError(f"cannot write {args.recover}: {exc.strerror or exc}") from exc
    print(f"{args.session}: {recovered.describe()}")
    print(f"wrote {recovered.path}")
    return 0

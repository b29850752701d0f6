"""``afc-hil fmus``: build the plant FMUs, or list an FMU's variables.

``afc-hil fmus build [--out DIR] [--plant NAME ...]`` builds every plant FMU (FMI 2.0 and
3.0) and prints one line per FMU: ``built`` or ``up to date`` (skipped), and where it is. Up
to date means built from the current sources *and* still the file that build wrote (its
SHA-256 is its stamp's): a replaced ``.fmu`` is rebuilt. A read-only folder whose FMUs are
all up to date is fine; one that needs a build is one line, exit 2.

``afc-hil fmus inspect FMU`` prints the model's variables (name, causality, variability,
type, unit, start) as a table, the names a ``[plant.map]`` needs (docs/user_models.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from afc_hil.cli import COMMANDS, UserError


@COMMANDS.register("fmus")
def add_fmus(sub: argparse._SubParsersAction) -> None:
    """Register ``afc-hil fmus build`` and ``afc-hil fmus inspect``."""
    p = sub.add_parser("fmus", help="build the plant FMUs, or list an FMU's variables")
    actions = p.add_subparsers(dest="fmus_action", required=True)
    build = actions.add_parser("build", help="build every plant FMU for FMI 2.0 and 3.0 (skips what is up to date)")
    build.add_argument("--out", type=Path, default=None,
                       help="output folder (default: $AFC_HIL_FMU_DIR or ~/.cache/afc-hil/fmus)")
    build.add_argument("--plant", action="append", default=None,
                       help="build only this plant (repeatable; default: every plant with sources)")
    build.set_defaults(func=run_build)
    inspect = actions.add_parser("inspect", help="list an FMU's variables (name, causality, variability, type, "
                                                 "unit, start) to write a [plant.map]")
    inspect.add_argument("fmu", type=Path, help="a .fmu file (FMI 2.0 or 3.0)")
    inspect.set_defaults(func=run_inspect)


def run_build(args: argparse.Namespace) -> int:
    """Build the FMUs into ``args.out``; returns 0."""
    from plant_emulators.fmu.build import FmuBuildError, FmuCacheError, build_fmu, plant_names
    from plant_emulators.fmu.locate import default_fmu_dir

    out = args.out if args.out is not None else default_fmu_dir()
    names = args.plant or plant_names()
    unknown = sorted(set(names) - set(plant_names()))
    if unknown:
        raise UserError(f"no plant sources for {unknown} (plants: {', '.join(plant_names())})")
    _output_folder(out)
    failed = []
    for name in names:
        for version in (2, 3):
            try:
                result = build_fmu(name, out, version)
            except FmuBuildError as exc:
                failed.append(f"{name} (FMI {version}):\n{exc}")
                continue
            except FmuCacheError as exc:  # must be rebuilt, and the folder is read-only
                raise UserError(str(exc)) from None
            except OSError as exc:  # the folder went away or refuses a file
                raise UserError(f"--out {out}: cannot write {name}'s FMU there ({exc.strerror or exc})") from None
            state = "built     " if result.built else "up to date"
            print(f"{state} {result.path}")
    if failed:
        raise UserError("building failed for " + "\n".join(failed))
    _fused_step_library(out)
    _session_records_library(out)
    return 0


def _fused_step_library(out: Path) -> None:
    """Build the fused step's library beside the FMUs (a shared folder gets it too); without
    it the FMUs step by three calls from Python, so it is reported, not raised."""
    from plant_emulators.fmu import fused_step

    if fused_step.library(out) is not None:
        print(f"fused step {fused_step.library_path(out)}")
    else:
        print(f"fused step unavailable (the FMUs step by three calls): {fused_step.unavailable_reason(out)}")


def _session_records_library(out: Path) -> None:
    """Build the session writer's record assembler beside the FMUs too; without it the writer
    takes its Python path (the same files, slower), so it is reported, not raised."""
    from afc_hil.sessions import native_records

    if native_records.library(out) is not None:
        print(f"session records {native_records.library_path(out)}")
    else:
        print(f"session records unavailable (the writer encodes in Python): {native_records.unavailable_reason(out)}")


def _output_folder(out: Path) -> None:
    """Make ``out`` (and its parents) or refuse it in one line: an existing file, a path
    under a file, a place that cannot be created. An existing folder is not written to here:
    a read-only one whose FMUs are up to date is fine (a build it needs is refused by
    ``build_fmu``)."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    if out.is_dir():
        return
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create the folder ({exc.strerror or exc})") from None


def run_inspect(args: argparse.Namespace) -> int:
    """Print ``args.fmu``'s variables as a table; a missing or broken file is a UserError."""
    from rich.console import Console
    from rich.table import Table

    from plant_emulators.fmu.description import read_description, variable_rows
    from plant_emulators.fmu.errors import FmuFileError

    try:
        md = read_description(args.fmu)
    except FmuFileError as exc:
        raise UserError(str(exc)) from None
    rows = variable_rows(md)
    columns = ("name", "causality", "variability", "type", "unit", "start")
    title = (f"{md.modelName} ({args.fmu.name}, FMI {md.fmiVersion} co-simulation, "
             f"model identifier {md.coSimulation.modelIdentifier})")
    table = Table()
    for column in columns:
        table.add_column(column, no_wrap=True)
    for row in rows:
        table.add_row(*(getattr(row, c) for c in columns))
    console = Console()
    if not console.is_terminal:  # a pipe or a file: as wide as the table, never cut
        widths = [max([len(c)] + [len(getattr(r, c)) for r in rows]) for c in columns]
        console = Console(width=max(sum(widths) + 3 * len(columns) + 1, len(title)))
    console.print(title, soft_wrap=True)
    console.print(table)
    return 0

"""``afc-hil fmus build [--out DIR]``: build every plant FMU (FMI 2.0 and 3.0).

Prints one line per FMU: ``built`` or ``up to date`` (skipped), and where it is.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from afc_hil.cli import COMMANDS, UserError


@COMMANDS.register("fmus")
def add_fmus(sub: argparse._SubParsersAction) -> None:
    """Register ``afc-hil fmus build``."""
    p = sub.add_parser("fmus", help="build the plant FMUs")
    actions = p.add_subparsers(dest="fmus_action", required=True)
    build = actions.add_parser("build", help="build every plant FMU for FMI 2.0 and 3.0 (skips what is up to date)")
    build.add_argument("--out", type=Path, default=None,
                       help="output folder (default: $AFC_HIL_FMU_DIR or ~/.cache/afc-hil/fmus)")
    build.add_argument("--plant", action="append", default=None,
                       help="build only this plant (repeatable; default: every plant with sources)")
    build.set_defaults(func=run_build)


def run_build(args: argparse.Namespace) -> int:
    """Build the FMUs into ``args.out``; returns 0."""
    from plant_emulators.fmu.build import FmuBuildError, build_fmu, plant_names
    from plant_emulators.fmu.locate import default_fmu_dir

    out = args.out if args.out is not None else default_fmu_dir()
    names = args.plant or plant_names()
    unknown = sorted(set(names) - set(plant_names()))
    if unknown:
        raise UserError(f"no plant sources for {unknown} (plants: {', '.join(plant_names())})")
    failed = []
    for name in names:
        for version in (2, 3):
            try:
                result = build_fmu(name, out, version)
            except FmuBuildError as exc:
                failed.append(f"{name} (FMI {version}):\n{exc}")
                continue
            state = "built     " if result.built else "up to date"
            print(f"{state} {result.path}")
    if failed:
        raise UserError("building failed for " + "\n".join(failed))
    return 0

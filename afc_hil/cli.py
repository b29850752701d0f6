"""The ``afc-hil`` console script.

Each sub-command lives in its own module under ``afc_hil/commands/`` and registers itself::

    @COMMANDS.register("run")
    def add_run(sub: argparse._SubParsersAction) -> None:
        p = sub.add_parser("run", help="...")
        p.set_defaults(func=run)          # func(args) -> int exit code

The error boundary: errors that a user caused (a bad experiment file, a missing FMU, an
output path that cannot be written) are ``UserError``: one clear line on stderr and exit
code 2, never a traceback. Any other exception is a bug (in the bench, or in a user's
controller): its full traceback, with its notes (the master adds the tick, the time and the
side), then one line saying so, and exit code 1. Ctrl-C is exit code 130.
"""

from __future__ import annotations

import argparse
import os
import pkgutil
import sys
import traceback
from importlib import import_module
from pathlib import Path

from afc_hil import __version__
from afc_hil.registry import Registry
from afc_hil.stacks import dump_stacks_on_sigusr2

COMMANDS: Registry = Registry("command")


class UserError(Exception):
    """An error in what the user gave us; printed as one line, exit code 2."""


def check_output_folder(path: Path, option: str = "--out") -> None:
    """Refuse (``UserError``) an output folder that is a file, lies under a file, or cannot
    be written; nothing is created."""
    if path.exists() and not path.is_dir():
        raise UserError(f"{option} {path}: exists and is not a folder")
    existing = next(p for p in (path, *path.parents) if p.exists()) if not path.exists() else path
    if not existing.is_dir():
        raise UserError(f"{option} {path}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise UserError(f"{option} {path}: cannot write into {existing} (permission denied)")


def check_output_file(path: Path, formats: dict[str, str] | None = None, option: str = "--out") -> None:
    """Refuse (``UserError``) an output file that is a folder, whose folder is missing or not
    writable, or (given ``formats``, suffix -> description) whose suffix is not one of them.
    An existing file is allowed: it is replaced when the new one is complete."""
    if path.is_dir():
        raise UserError(f"{option} {path}: is a folder, not a file")
    if formats is not None and path.suffix.lstrip(".").lower() not in formats:
        known = ", ".join(f".{k}" for k in sorted(formats))
        raise UserError(f"{option} {path}: unknown file format {path.suffix or '(no suffix)'!r} (known: {known})")
    folder = path.parent
    if not folder.is_dir():
        raise UserError(f"{option} {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"{option} {path}: cannot write into {folder} (permission denied)")


def _load_commands() -> None:
    from afc_hil import commands

    for info in pkgutil.iter_modules(commands.__path__):
        import_module(f"{commands.__name__}.{info.name}")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    _load_commands()
    parser = argparse.ArgumentParser(prog="afc-hil", description="Adaptive fuzzy control test bench")
    parser.add_argument("--version", action="version", version=f"afc-hil {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS.names():
        COMMANDS.get(name)(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run the sub-command; returns the exit code.

    SIGUSR2 makes the command print every thread's stack to stderr and go on (``kill -USR2
    PID``): where a run that seems hung is."""
    dump_stacks_on_sigusr2()
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"afc-hil: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("afc-hil: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug, not the user's mistake: show where it happened
        traceback.print_exception(exc, file=sys.stderr)
        print(f"afc-hil: internal error ({type(exc).__name__}): a bug in the bench or in the controller; "
              f"the traceback above says where", file=sys.stderr)
        return 1


if __name__ == "__main__":
    # Run through the installed module so that the commands register in the same COMMANDS
    # that ``main`` reads (as ``__main__`` this file would be a second copy of the module).
    from afc_hil.cli import main as installed_main

    sys.exit(installed_main())

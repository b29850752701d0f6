"""The ``afc-hil`` console script.

Each sub-command lives in its own module under ``afc_hil/commands/`` and registers itself::

    @COMMANDS.register("run")
    def add_run(sub: argparse._SubParsersAction) -> None:
        p = sub.add_parser("run", help="...")
        p.set_defaults(func=run)          # func(args) -> int exit code

Errors that a user caused (a bad experiment file, a missing FMU) are ``UserError``: one clear
line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import pkgutil
import sys
from importlib import import_module

from afc_hil import __version__
from afc_hil.registry import Registry

COMMANDS: Registry = Registry("command")


class UserError(Exception):
    """An error in what the user gave us; printed as one line, exit code 2."""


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
    """Parse ``argv`` and run the sub-command; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"afc-hil: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("afc-hil: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    # Run through the installed module so that the commands register in the same COMMANDS
    # that ``main`` reads (as ``__main__`` this file would be a second copy of the module).
    from afc_hil.cli import main as installed_main

    sys.exit(installed_main())

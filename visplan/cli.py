"""The ``visplan`` command line: the composition root.

Each subcommand lives in its own module of :mod:`visplan.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a function taking the parsed
arguments and returning an exit code. This is the only module of visplan that may reach the
simulator (``sim``), and only lazily, inside the commands that run it.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from visplan.errors import VisplanError

__all__ = ["COMMANDS", "build_parser", "main"]

#: Subcommand modules under visplan.commands, in the order --help lists them.
COMMANDS: tuple[str, ...] = ("show", "plan", "region", "edr", "run", "sweep")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="visplan",
        description=(
            "Visibility-based planning of sensor control strategies (Briggs & Donald 2000): "
            "visibility regions of polygonal targets, sensor placement, and a simulated "
            "two-robot surveillance testbed. Units are metres and radians."
        ),
    )
    from visplan import __version__

    parser.add_argument("--version", action="version", version=f"visplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"visplan.commands.{name}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 failure, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except VisplanError as exc:
        print(f"visplan {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # pragma: no cover - interactive
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

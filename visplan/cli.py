"""The ``visplan`` command line: the composition root.

Each subcommand lives in its own module of :mod:`visplan.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a function taking the parsed
arguments and returning an exit code. The command line is the only part of visplan that reaches
the simulator (``sim``): the commands that run it (``run``, ``sweep``, ``list``) import it inside
their functions, and only this module imports the commands (``docs/architecture.md``).

The command modules import nothing heavy at module level (numpy, shapely, matplotlib, OpenCV
load inside the functions that need them), so ``visplan --help`` costs little more than the
interpreter's own start (``benchmarks/bench_import.py``).

Exit codes: 0 success, 1 a failure the command reports (unreachable, an expectation not met),
2 bad input or an output that cannot be written, 130 interrupted (SIGINT), 143 terminated
(SIGTERM, ``run`` and ``sweep`` write what they did first), 141 the reader of the output went
away (``visplan plan ... | head``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from visplan.errors import VisplanError
from visplan.text import printable

__all__ = ["COMMANDS", "UNITS", "HelpFormatter", "Parser", "build_parser", "main"]

#: Subcommands, in the order --help lists them, and the module under visplan.commands of each.
_MODULES: dict[str, str] = {
    "show": "show",
    "plan": "plan",
    "region": "region",
    "edr": "edr",
    "run": "run",
    "sweep": "sweep",
    "report": "report",
    "list": "listing",
}

#: The subcommands' names, in the order --help lists them.
COMMANDS: tuple[str, ...] = tuple(_MODULES)

UNITS = (
    "Units: metres and seconds; angles in degrees on the command line and in printed output, "
    "radians in files (scenes, scenarios, report.json, JSON outputs) and in the Python API."
)


class HelpFormatter(argparse.HelpFormatter):
    """Shows every option's default, unless its help text already says it."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        if (
            "default" not in text
            and default is not None
            and default is not argparse.SUPPRESS
            and not isinstance(default, bool)
            and action.option_strings
            and action.nargs != 0
        ):
            text += " (default: %(default)s)"
        return text


class Parser(argparse.ArgumentParser):
    """Every parser of the command line: no abbreviated options, defaults in ``--help``.

    ``--see`` is not silently taken as ``--seed``: an option must be spelled out.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    from visplan import __version__

    parser = Parser(
        prog="visplan",
        description=(
            "Visibility-based planning of sensor control strategies (Briggs & Donald 2000): "
            "visibility regions of polygonal targets, sensor placement, and a simulated "
            f"two-robot surveillance testbed. {UNITS}"
        ),
        epilog="File formats: docs/scene-format.md (scenes), docs/scenario-format.md (scenarios).",
    )
    parser.add_argument("--version", action="version", version=f"visplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for module_name in _MODULES.values():
        module = importlib.import_module(f"visplan.commands.{module_name}")
        module.register(sub)
    return parser


def _subparser(parser: argparse.ArgumentParser, name: str | None) -> argparse.ArgumentParser:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and name in action.choices:
            chosen: argparse.ArgumentParser = action.choices[name]
            return chosen
    return parser


def _quiet_broken_pipe() -> int:
    """The reader of stdout went away: stop quietly, as a pipe's writer should."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the final flush at exit must not fail again
    except (OSError, ValueError):  # pragma: no cover - stdout without a file descriptor
        pass
    return 141


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module's docstring).

    argparse's own exits (``--help``, ``--version``: 0; a usage error: 2) are returned as
    codes too, so that a caller (a test, a script) never has to catch ``SystemExit``.
    """
    if threading.current_thread() is threading.main_thread() and argv is None:
        # Ctrl-C while starting up (importing, loading files) just ends the process, without a
        # traceback; commands that must finish their files on a signal (run, sweep) install
        # their own handling once their work begins.
        signal.signal(signal.SIGINT, signal.SIG_DFL)
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:
            # A misspelled option: the subcommand's usage, not the top level's.
            _subparser(parser, getattr(args, "command", None)).error(
                f"unrecognized arguments: {printable(' '.join(extra))}"
            )
    except SystemExit as exc:  # argparse's --help, --version and usage errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        code = int(args.func(args))
        sys.stdout.flush()
        return code
    except VisplanError as exc:
        try:
            sys.stdout.flush()
        except BrokenPipeError:
            return _quiet_broken_pipe()
        print(f"visplan {args.command}: error: {printable(str(exc))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except KeyboardInterrupt:
        return 130
    except ImportError as exc:
        # Ctrl-C while a compiled library is being imported surfaces as its ImportError.
        if _interrupted(exc):
            return 130
        raise


def _interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` was caused by a KeyboardInterrupt somewhere down its chain."""
    seen = 0
    cur: BaseException | None = exc
    while cur is not None and seen < 50:
        if isinstance(cur, KeyboardInterrupt):
            return True
        cur = cur.__cause__ or cur.__context__
        seen += 1
    return False


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""``visplan sweep SCENARIO ... --seeds 0-9``: many runs, on one machine or a Ray cluster.

Runs every scenario once per seed (:func:`sim.sweep.run_sweep`; paper section 6.5 repeated
the experiment from several starts), each into ``OUT/<scenario name>/seed-<n>/``, in warm worker
processes or Ray actors, and writes ``summary.jsonl`` as runs finish and ``summary.json``,
``summary.csv`` and ``summary.png`` at the end. Prints a table of outcomes per scenario.

Exit codes: 0 every run met its expectation; 1 one did not, or the summary could not be
written (the table is printed and the per-run reports stay); 2 bad input (a bad seed range, an
unknown scenario, an output folder that holds another sweep); 130 / 143 stopped by SIGINT /
SIGTERM (the summary of what was done is written; ``--resume`` completes the sweep).
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

__all__ = ["register", "run"]

#: The most runs listed as "not as expected" under the table (the rest are in summary.csv).
_SHOWN = 20


def _workers(text: str) -> int:
    if not text.isascii() or not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r:.40}")
    return int(text)


def _retries(text: str) -> int:
    if not text.isascii() or not text.isdigit() or int(text) > 10:
        raise argparse.ArgumentTypeError(f"expected an integer in 0-10, got {text!r:.40}")
    return int(text)


def register(sub: Any) -> None:
    """Add the ``sweep`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "sweep",
        help="run scenarios for many seeds, in parallel or on a Ray cluster, and summarise",
        description=(
            "Run each scenario once per seed in the simulator, in warm worker processes (or "
            "Ray actors), into OUT/<scenario name>/seed-<n>/, and write summary.jsonl (as runs "
            "finish), summary.json, summary.csv and summary.png to OUT. A failing run is "
            "recorded with its reason; the sweep goes on. A run whose worker or Ray node dies "
            "is retried elsewhere (--retries) and marked so in the summary. On a Ray cluster "
            "every run's files come back to this machine and are written under OUT here: no "
            "shared file system is needed. An OUT that holds an earlier sweep is refused "
            "unless --resume or --overwrite is given; a non-empty OUT that holds no sweep is "
            "always refused. Ctrl-C (SIGINT) or SIGTERM stops the sweep at once, kills the "
            "workers, marks the runs in flight 'interrupted' and writes the summary of what "
            "was done. Exit code 0 when every run met its expectation, 1 when not (or the "
            "summary could not be written), 2 for bad input, 130/143 when stopped by "
            "SIGINT/SIGTERM."
        ),
        allow_abbrev=False,
    )
    p.add_argument("scenario", nargs="+", help="scenario files or shipped names (lab_west)")
    p.add_argument(
        "--seeds",
        default="0",
        help="seeds (ASCII digits): a range 0-9 (inclusive), a list 0,3,5, or both (default 0)",
    )
    p.add_argument(
        "-o", "--output", default="runs/sweep", metavar="OUT", help="output folder (runs/sweep)"
    )
    p.add_argument(
        "--workers",
        type=_workers,
        default=None,
        help="worker processes or Ray actors (default: one per CPU, of the Ray cluster with "
        "--ray-address)",
    )
    p.add_argument("--backend", choices=("local", "ray"), default="local", help="where runs go")
    p.add_argument(
        "--ray-address",
        default=None,
        metavar="ADDR",
        help="a Ray cluster's address, e.g. 10.0.0.5:6379 (default: a local Ray instance); "
        "implies --backend ray",
    )
    again = p.add_mutually_exclusive_group()
    again.add_argument(
        "--resume",
        action="store_true",
        help="complete the sweep in OUT: keep each run whose report exists and whose scenario "
        "and scene files and visplan version are unchanged, run the rest",
    )
    again.add_argument(
        "--overwrite",
        action="store_true",
        help="remove the earlier sweep in OUT (its run folders and summary) first",
    )
    p.add_argument(
        "--retries",
        type=_retries,
        default=2,
        help="how many more times a run whose worker or node died is tried (0-10, default 2)",
    )
    p.add_argument(
        "--no-pictures",
        dest="pictures",
        action="store_false",
        help="bring home only each run's report.json, not map.png and the frames",
    )
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar or table: only the verdict line"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the sweep; see the module docstring for the exit codes."""
    from visplan.errors import VisplanError

    try:
        from sim.sweep import SweepSpec, format_table, parse_seeds, run_sweep
    except ImportError as exc:  # the simulator only now (visplan stays pure)
        raise VisplanError(
            f"the simulator cannot be loaded ({exc}); it needs pybullet: pip install pybullet"
        ) from None

    seeds = parse_seeds(args.seeds)
    backend = "ray" if args.ray_address is not None else args.backend
    workers = args.workers  # None: one per CPU (of this machine, or of the Ray cluster)
    spec = SweepSpec(
        tuple(args.scenario),
        seeds,
        args.output,
        workers,
        backend,
        args.ray_address,
        resume=args.resume,
        overwrite=args.overwrite,
        retries=args.retries,
        pictures=args.pictures,
    )
    try:
        result = run_sweep(spec, progress=not args.quiet)
    except KeyboardInterrupt:  # before the sweep's own handler was in place (start-up)
        print("visplan sweep: interrupted while starting; nothing ran", file=sys.stderr)
        return 128 + signal.SIGINT
    if not args.quiet:
        print(format_table(result))
        shown = 0
        for row in result.iter_rows():
            if row["expected_met"] or row["outcome"] == "interrupted":
                continue
            shown += 1
            if shown <= _SHOWN:
                why = f" ({row['reason']})" if row["reason"] else ""
                run_name = f"{row['scenario']} seed {row['seed']}"
                print(f"  not as expected: {run_name}: {row['outcome']}{why}")
        if shown > _SHOWN:
            print(f"  ... and {shown - _SHOWN} more (see summary.csv)")
        if result.retried:
            print(f"  {result.retried} run(s) retried after a lost worker (see 'retried')")
        if result.kept:
            print(f"  {result.kept} run(s) kept from the earlier sweep (--resume)")
    met = sum(c["met"] for c in result.counts.values())
    done = result.runs_done
    where = f"{spec.out}/summary.csv"
    if result.summary_error is not None:
        print(
            f"visplan sweep: error: the summary was not written: {result.summary_error}",
            file=sys.stderr,
        )
        where = f"{spec.out} (per-run reports; summary.jsonl)"
    if result.interrupted is not None:
        print(
            f"stopped by {result.interrupted}: {done}/{result.runs_planned} runs recorded "
            f"({met} as expected) in {result.wall_s:.1f} s -> {where}; --resume completes it"
        )
        return 128 + int(getattr(signal, result.interrupted))
    print(f"{met}/{result.runs_planned} runs as expected in {result.wall_s:.1f} s -> {where}")
    if result.summary_error is not None:
        return 1
    return 0 if result.all_met else 1

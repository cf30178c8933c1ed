"""``visplan sweep SCENARIO ... --seeds 0-9``: many runs, on one machine or a Ray cluster.

Runs every scenario once per seed (:func:`sim.sweep.run_sweep`; paper section 6.5 repeated
the experiment from several starts), each into ``OUT/<scenario>/seed-<n>/``, in worker
processes or as Ray tasks, and writes ``summary.json``, ``summary.csv`` and ``summary.png``.
Prints a table of outcomes per scenario. Exit code 0 when every run met its scenario's
expectation, 1 when one did not, 2 for bad input (a bad seed range, an unknown scenario).
"""

from __future__ import annotations

import argparse
import os
from typing import Any

__all__ = ["register", "run"]


def register(sub: Any) -> None:
    """Add the ``sweep`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "sweep",
        help="run scenarios for many seeds, in parallel or on a Ray cluster, and summarise",
        description=(
            "Run each scenario once per seed in the simulator, in worker processes (or as Ray "
            "tasks), into OUT/<scenario>/seed-<n>/, and write summary.json, summary.csv and "
            "summary.png to OUT. A failing run is recorded with its reason; the sweep goes on. "
            "Exit code 0 when every run met its expectation, 1 when not, 2 for bad input."
        ),
    )
    p.add_argument("scenario", nargs="+", help="scenario files or shipped names (lab_west)")
    p.add_argument(
        "--seeds", default="0", help="seeds: a range 0-9 (inclusive), a list 0,3,5, or both"
    )
    p.add_argument(
        "-o", "--output", default="runs/sweep", metavar="OUT", help="output folder (runs/sweep)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (default: the number of CPUs)",
    )
    p.add_argument("--backend", choices=("local", "ray"), default="local", help="where runs go")
    p.add_argument(
        "--ray-address",
        default=None,
        metavar="ADDR",
        help="a Ray cluster's address (default: a local Ray instance); implies --backend ray",
    )
    p.add_argument("--quiet", action="store_true", help="print only the verdict line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the sweep; 0 when every run met its expectation, 1 when not."""
    from visplan.errors import SceneError, VisplanError

    try:
        from sim.sweep import SweepSpec, format_table, parse_seeds, run_sweep
    except ImportError as exc:  # the simulator only now (visplan stays pure)
        raise VisplanError(
            f"the simulator cannot be loaded ({exc}); it needs pybullet: pip install pybullet"
        ) from None

    seeds = parse_seeds(args.seeds)
    workers = args.workers if args.workers is not None else max(1, os.cpu_count() or 1)
    if workers < 1:
        raise SceneError(f"--workers: expected an integer >= 1, got {workers}")
    backend = "ray" if args.ray_address is not None else args.backend
    spec = SweepSpec(tuple(args.scenario), seeds, args.output, workers, backend, args.ray_address)
    result = run_sweep(spec)
    if not args.quiet:
        print(format_table(result))
        for row in result.rows:
            if not row["expected_met"]:
                why = f" ({row['reason']})" if row["reason"] else ""
                run_name = f"{row['scenario']} seed {row['seed']}"
                print(f"  not as expected: {run_name}: {row['outcome']}{why}")
    n = len(result.rows)
    met = sum(bool(r["expected_met"]) for r in result.rows)
    print(f"{met}/{n} runs as expected in {result.wall_s:.1f} s -> {spec.out}/summary.csv")
    return 0 if result.all_met else 1

"""``visplan run SCENARIO``: the paper's surveillance experiment in the simulator (section 6).

Loads a scenario file (``scenarios/lab_west.yaml``, or a shipped name such as ``lab_west``),
runs it headless (:func:`sim.runner.run_scenario`), prints a short timeline and the outcome
(:func:`visplan.commands.report.format_report`, as ``visplan report`` does later), and writes
``report.json``, ``map.png`` and the camera frames around the detection to the output folder.
On a terminal each stage is announced as it starts (on standard error; ``--quiet`` or a pipe:
nothing). SIGINT (Ctrl-C) or SIGTERM stops the run promptly and still writes its report, with
outcome ``interrupted``. Exit code 0 when the outcome is what the scenario's ``expect:`` says,
1 when it is not, 2 for bad input (a malformed scenario file, an unknown name), 130 / 143
after SIGINT / SIGTERM.
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

__all__ = ["default_folder", "register", "run"]


def register(sub: Any) -> None:
    """Add the ``run`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "run",
        help="run a surveillance scenario in the simulator and report what happened",
        description=(
            "Run a scenario of the paper's section 6 in the PyBullet testbed, headless: TOMMY "
            "plans a viewing pose from which it can recognize LILY in the goal, drives there, "
            "watches with Canny edges and a Hausdorff matcher tied to LILY's footprint until "
            "she is in the goal, turns to her and bumps her; she leaves. Writes report.json, "
            "map.png and camera frames to OUTDIR. Exit code 0 when the outcome matches the "
            "scenario's expectation, 1 when not, 2 for bad input, 130/143 when interrupted "
            "(the report is written). Angles are printed in degrees; files hold radians."
        ),
    )
    p.add_argument("scenario", help="scenario file (scenarios/lab_west.yaml) or shipped name")
    p.add_argument(
        "-o",
        "--output",
        default=None,
        metavar="OUTDIR",
        help="output folder (default: runs/<scenario name>/seed-<seed>)",
    )
    p.add_argument(
        "--seed", type=int, default=None, help="override the scenario's seed (default: its own)"
    )
    p.add_argument("--quiet", action="store_true", help="print only the outcome line")
    p.add_argument(
        "--video",
        action="store_true",
        help="also film the run: OUTDIR/run.gif, TOMMY's camera beside the map every 0.5 s "
        "of simulated time, captioned with the time and the stage",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier run's files in OUTDIR (without it, a folder that holds a "
        "report.json is refused: two runs' frames would mix)",
    )
    p.set_defaults(func=run)


#: Files a run writes (and ``--overwrite`` removes before a new run).
RUN_FILES = ("report.json", "map.png", "frame-*.png", "run.gif")


def _clear_earlier_run(out: Any, overwrite: bool) -> None:
    from visplan.errors import VisplanError
    from visplan.text import printable

    if not (out / "report.json").exists():
        return
    if not overwrite:
        raise VisplanError(
            f"{printable(str(out))} holds an earlier run (report.json): give another -o, or "
            "--overwrite to replace it"
        )
    for pattern in RUN_FILES:
        for f in out.glob(pattern):
            if f.is_file():
                f.unlink()


def default_folder(scenario_name: str, seed: int) -> str:
    """Where a run goes when ``-o`` is not given: ``runs/<scenario name>/seed-<seed>`` (the
    same folders a sweep makes under its ``-o``)."""
    return f"runs/{scenario_name}/seed-{seed}"


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that the run stops and writes its report."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise _Terminated("SIGTERM")


def run(args: argparse.Namespace) -> int:
    """Run the scenario; 0 when its expectation is met, 1 when not."""
    from pathlib import Path

    from visplan.atomic import inside
    from visplan.commands.report import format_report
    from visplan.errors import SceneError, VisplanError
    from visplan.scenario import load_scenario
    from visplan.text import printable

    if args.seed is not None and args.seed < 0:
        raise SceneError(f"--seed: expected an integer >= 0, got {args.seed}")
    scenario = load_scenario(args.scenario)
    seed = scenario.seed if args.seed is None else int(args.seed)
    if args.output:
        out = Path(args.output)
    else:
        out = inside(inside("runs", scenario.name), f"seed-{seed}")
    _clear_earlier_run(out, args.overwrite)
    try:
        from sim.runner import run_scenario  # the simulator only now (visplan stays pure)
    except ImportError as exc:
        raise VisplanError(
            f"the simulator cannot be loaded ({exc}); it needs pybullet: pip install pybullet"
        ) from None

    show = not args.quiet and sys.stderr.isatty()

    def progress(stage: str) -> None:
        if show:
            print(f"  ... {stage}", file=sys.stderr, flush=True)

    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    code = 0
    try:
        report = run_scenario(scenario, out, seed=seed, progress=progress, video=args.video)
    except KeyboardInterrupt as exc:
        code = 143 if isinstance(exc, _Terminated) else 130
        print(
            f"visplan run: interrupted ({'SIGTERM' if code == 143 else 'SIGINT'}); "
            f"report written to {printable(str(out / 'report.json'))}",
            file=sys.stderr,
        )
        return code
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
    import json

    doc = json.loads((out / "report.json").read_text(encoding="utf-8"))
    lines = format_report(doc)
    if args.quiet:
        lines = lines[-1:]
    else:
        lines[0] += f" -> {out}"
    for line in lines:
        print(printable(line))
    return 0 if report.expectation["met"] else 1

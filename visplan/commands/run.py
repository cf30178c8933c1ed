"""``visplan run SCENARIO``: the paper's surveillance experiment in the simulator (section 6).

Loads a scenario file (``scenarios/lab_west.yaml``, or a shipped name such as ``lab_west``),
runs it headless (:func:`sim.runner.run_scenario`), prints a short timeline and the outcome,
and writes ``report.json``, ``map.png`` and the camera frames around the detection to the
output folder. Exit code 0 when the outcome is what the scenario's ``expect:`` says, 1 when it
is not, 2 for bad input (a malformed scenario file, an unknown name).
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register", "run"]

#: Timeline entries worth a line on the terminal (the report has them all).
_SHOWN = {
    "planned",
    "arrived",
    "watching",
    "match",
    "not-detected",
    "centring",
    "approach-path",
    "guarded-move",
    "guarded-move-ended",
    "entering",
    "in-doorway",
    "bumped",
    "left",
    "failed",
}


def register(sub: Any) -> None:
    """Add the ``run`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "run",
        help="run a surveillance scenario in the simulator and report what happened",
        description=(
            "Run a scenario of the paper's section 6 in the PyBullet testbed, headless: TOMMY "
            "plans a viewing pose for the goal, drives there, watches with Canny edges and a "
            "Hausdorff matcher until LILY is in the doorway, turns to her and bumps her; she "
            "leaves. Writes report.json, map.png and camera frames to OUTDIR. Exit code 0 when "
            "the outcome matches the scenario's expectation, 1 when not, 2 for bad input."
        ),
    )
    p.add_argument("scenario", help="scenario file (scenarios/lab_west.yaml) or shipped name")
    p.add_argument(
        "-o",
        "--output",
        default=None,
        metavar="OUTDIR",
        help="output folder (default: runs/<scenario file name>)",
    )
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    p.add_argument("--quiet", action="store_true", help="print only the outcome line")
    p.set_defaults(func=run)


def _event_line(e: dict[str, Any]) -> str:
    extra = {k: v for k, v in e.items() if k not in ("t", "robot", "kind")}
    tail = " ".join(f"{k}={v}" for k, v in extra.items())
    return f"  {e['t']:8.2f} s  {e['robot']:<6} {e['kind']:<19} {tail}".rstrip()


def run(args: argparse.Namespace) -> int:
    """Run the scenario; 0 when its expectation is met, 1 when not."""
    from pathlib import Path

    from visplan.errors import SceneError, VisplanError
    from visplan.scenario import load_scenario

    if args.seed is not None and args.seed < 0:
        raise SceneError(f"--seed: expected an integer >= 0, got {args.seed}")
    scenario = load_scenario(args.scenario)
    out = Path(args.output) if args.output else Path("runs") / Path(str(args.scenario)).stem
    try:
        from sim.runner import run_scenario  # the simulator only now (visplan stays pure)
    except ImportError as exc:
        raise VisplanError(
            f"the simulator cannot be loaded ({exc}); it needs pybullet: pip install pybullet"
        ) from None

    report = run_scenario(scenario, out, seed=args.seed)
    met = bool(report.expectation["met"])
    if not args.quiet:
        print(f"{scenario.name} (seed {report.seed}) -> {out}")
        for e in report.events:
            if e["kind"] in _SHOWN:
                print(_event_line(e))
        p = report.placement
        if p is not None:
            print(
                f"placement  ({p['x']:.2f}, {p['y']:.2f}, {p['theta']:.2f} rad), "
                f"{p['distance_to_goal']:.2f} m from the goal; motion "
                f"{report.motion['planner']}, {report.motion['length']:.2f} m"
            )
        for person in report.truth.get("people", []):
            spans = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b in person["in_goal"]) or "never"
            print(f"person     {person['name']} in the goal region {spans} (ground truth)")
        d = report.detection
        if d.get("time") is not None:
            rec = d.get("recognition_s")
            rec_text = (
                "" if rec is None else f", {rec:.2f} s after LILY was in the doorway and watched"
            )
            print(f"detection  at {d['time']:.2f} s{rec_text}, false matches {d['false_matches']}")
        t = report.timing
        rtf = t.get("real_time_factor")
        print(
            f"timing     {t['sim_s']:.1f} s simulated in {t['wall_s']:.1f} s"
            + (f" ({rtf:.0f}x real time)" if rtf else "")
        )
    why = f" ({report.reason})" if report.reason else ""
    verdict = (
        "as expected" if met else "NOT as expected: " + "; ".join(report.expectation["failures"])
    )
    print(f"outcome    {report.outcome}{why}: {verdict}")
    return 0 if met else 1

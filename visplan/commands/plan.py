"""``visplan plan SCENE``: choose a viewing pose for a goal and the motion to it (paper 6.2-6.3).

Prints the plan (viewpoint, heading, distance to the goal's centroid, the motion and how it was
found, the regions' areas and the timings) and draws a picture like the paper's Figure 16, or
writes the plan as JSON (``-o plan.json``).
Exit code 0 when a pose and a motion were found, 1 when the answer is 'unreachable' (the reason
is printed), 2 for bad input.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from visplan.errors import SceneError

__all__ = ["parse_pose", "register", "run"]

#: The default robot size [m]: TOMMY's wheels reach 0.215 m from its centre (its base is
#: 0.20 m; sim/tommy.py collision_radius), plus 1.5 cm for path-tracking error.
DEFAULT_RADIUS = 0.23


def parse_pose(text: str) -> tuple[float, float, float]:
    """``"x,y,theta"`` (metres, metres, radians) as a pose; SceneError if malformed.

    Examples
    --------
    >>> parse_pose("1.8, 4.2, 0")
    (1.8, 4.2, 0.0)
    """
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 3:
        raise SceneError(f"--start: expected x,y,theta (3 numbers), got {text!r}")
    try:
        x, y, t = (float(p) for p in parts)
    except ValueError:
        raise SceneError(f"--start: expected x,y,theta (3 numbers), got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, t)):
        raise SceneError(f"--start: coordinates must be finite, got {text!r}")
    return x, y, t


def register(sub: Any) -> None:
    """Add the ``plan`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "plan",
        help="choose a pose from which the goal is completely visible, and the motion there",
        description=(
            "Compute the complete visibility region of a goal region of SCENE, shrink it by the "
            "position uncertainty and the robot's radius, pick the nearest pose reachable by "
            "one straight move (or plan a path with OMPL when none is), aim it at the goal's "
            "centroid, print the plan and draw it (paper sections 6.2-6.3, Figure 16). Exit "
            "code 1 when the goal cannot be watched from anywhere reachable."
        ),
    )
    p.add_argument("scene", help="scene file (scenes/cornell_lab.yaml) or shipped scene name")
    start = p.add_mutually_exclusive_group(required=True)
    start.add_argument("--start", metavar="X,Y,THETA", help="start pose [m, m, rad]")
    start.add_argument("--start-pose", metavar="NAME", help="a pose named in the scene")
    p.add_argument("--goal", required=True, metavar="NAME", help="a region named in the scene")
    p.add_argument(
        "--shrink",
        type=float,
        default=0.10,
        metavar="EPS",
        help="position uncertainty: shrink the region by EPS metres (default 0.10)",
    )
    p.add_argument(
        "--robot-radius",
        type=float,
        default=DEFAULT_RADIUS,
        metavar="R",
        help=f"the robot's disc radius [m] (default {DEFAULT_RADIUS:g}: TOMMY with a margin)",
    )
    p.add_argument(
        "--spacing",
        type=float,
        default=0.10,
        metavar="S",
        help="distance between candidate points along the region's edges [m] (default 0.10)",
    )
    p.add_argument("--seed", type=int, default=0, help="OMPL seed (default 0)")
    p.add_argument(
        "--time-limit",
        type=float,
        default=5.0,
        metavar="T",
        help="seconds OMPL may plan (default 5)",
    )
    p.add_argument(
        "--no-ompl", action="store_true", help="only the paper's one-step search, no planner"
    )
    p.add_argument("--verbose", action="store_true", help="let OMPL log")
    p.add_argument(
        "-o",
        "--output",
        default="plan.png",
        help="picture to write (.png, .svg or .pdf), or .json for the plan as data "
        "(default: plan.png)",
    )
    p.add_argument("--no-labels", action="store_true", help="leave out the names")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Plan, print the plan, draw it; 0 when reachable, 1 when not."""
    from visplan.drawing.plan import plan_figure
    from visplan.placement import plan_viewpoint
    from visplan.scene import load_scene

    scene = load_scene(args.scene)
    start = parse_pose(args.start) if args.start is not None else scene.pose(args.start_pose)
    plan = plan_viewpoint(
        scene.environment,
        scene.region(args.goal),
        start,
        robot_radius=args.robot_radius,
        position_uncertainty=args.shrink,
        spacing=args.spacing,
        seed=args.seed,
        time_limit=args.time_limit,
        use_ompl=not args.no_ompl,
        verbose=args.verbose,
    )
    if str(args.output).lower().endswith(".json"):
        import json
        from pathlib import Path

        doc = {"scene": scene.name, "goal": args.goal, **plan.to_dict()}
        Path(args.output).write_text(json.dumps(doc, indent=1))
    else:
        plan_figure(scene, plan, args.output, labels=not args.no_labels)
    where = args.start_pose or "start"
    print(f"{scene.name}: watch {args.goal!r} from {where} -> {args.output}")
    print(plan.summary())
    return 0 if plan.reachable else 1

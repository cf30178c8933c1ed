"""``visplan plan SCENE``: choose a viewing pose for a goal and the motion to it (paper 6.2-6.3).

Prints the plan (viewpoint, heading, distance to the goal's centroid, the motion and how it was
found, the regions' areas and the timings) and draws a picture like the paper's Figure 16, or
writes the plan as JSON (``-o plan.json``; radians there, degrees on the terminal).
Exit code 0 when a pose and a motion were found, 1 when the answer is 'unreachable' (the reason
is printed), 2 for bad input or a file that cannot be written (the plan is printed first).
"""

from __future__ import annotations

import argparse
from typing import Any

from visplan.commands.arguments import number, parse_pose
from visplan.commands.outputs import PICTURES

__all__ = [
    "DEFAULT_RADIUS",
    "MAX_SPACING",
    "MAX_TIME_LIMIT",
    "MIN_SPACING",
    "parse_pose",
    "register",
    "run",
]

#: The default robot size [m]: TOMMY's wheels reach 0.215 m from its centre (its base is
#: 0.20 m; sim/tommy.py collision_radius), plus 1.5 cm for path-tracking error.
DEFAULT_RADIUS = 0.23

#: The range of ``--spacing`` [m]: candidates along the region's edges number about the
#: perimeter over the spacing (1e-7 m never finished).
MIN_SPACING = 0.01
MAX_SPACING = 10.0

#: The most seconds ``--time-limit`` may give OMPL, as in scenario files.
MAX_TIME_LIMIT = 600.0

#: What ``-o`` may end in: a picture, or the plan as JSON.
_OUTPUTS = (*PICTURES, ".json")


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
            "code 1 when the goal cannot be watched from anywhere reachable. Angles on the "
            "command line and in the printed plan are in degrees; the JSON plan holds radians."
        ),
    )
    p.add_argument("scene", help="scene file (scenes/cornell_lab.yaml) or shipped scene name")
    start = p.add_mutually_exclusive_group(required=True)
    start.add_argument("--start", metavar="X,Y,THETA", help="start pose [m, m, deg]")
    start.add_argument("--start-pose", metavar="NAME", help="a pose named in the scene")
    p.add_argument("--goal", required=True, metavar="NAME", help="a region named in the scene")
    p.add_argument(
        "--shrink",
        type=float,
        default=0.10,
        metavar="EPS",
        help="position uncertainty: shrink the region by EPS metres",
    )
    p.add_argument(
        "--robot-radius",
        type=float,
        default=DEFAULT_RADIUS,
        metavar="R",
        help="the robot's disc radius [m] (TOMMY with a margin)",
    )
    p.add_argument(
        "--spacing",
        type=number(MIN_SPACING, MAX_SPACING, "m"),
        default=0.10,
        metavar="S",
        help=f"distance between candidate points along the region's edges [m], in "
        f"[{MIN_SPACING:g}, {MAX_SPACING:g}]",
    )
    p.add_argument(
        "--seed", type=number(0, 2**32 - 1, "", integer=True), default=0, help="OMPL seed"
    )
    p.add_argument(
        "--time-limit",
        type=number(0.0, MAX_TIME_LIMIT, "s", low_open=True),
        default=5.0,
        metavar="T",
        help=f"seconds OMPL may plan, in (0, {MAX_TIME_LIMIT:g}]",
    )
    p.add_argument(
        "--no-ompl", action="store_true", help="only the paper's one-step search, no planner"
    )
    p.add_argument("--verbose", action="store_true", help="let OMPL log")
    p.add_argument(
        "-o",
        "--output",
        default="plan.png",
        metavar="FILE",
        help=f"picture to write ({', '.join(PICTURES)}), or .json for the plan as data",
    )
    p.add_argument("--no-labels", action="store_true", help="leave out the names")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Plan, write the picture or JSON, print the plan; 0 when reachable, 1 when not."""
    from visplan.commands.outputs import attempt, check_output, finish, write_json
    from visplan.placement import plan_viewpoint
    from visplan.scene import load_scene
    from visplan.text import printable

    check_output(args.output, _OUTPUTS)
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

    def write() -> None:
        if str(args.output).lower().endswith(".json"):
            write_json(args.output, {"scene": scene.name, "goal": args.goal, **plan.to_dict()})
        else:
            from visplan.drawing.plan import plan_figure

            plan_figure(scene, plan, args.output, labels=not args.no_labels)

    # The file first (a reader that goes away, as in `| head`, must not cost it), then the
    # plan on the terminal, then a failed write: the computed plan is never lost.
    failure = attempt(args.output, write)
    where = args.start_pose or "start"
    print(printable(f"{scene.name}: watch {args.goal!r} from {where}"))
    print(printable(plan.summary()))
    finish(args.output, failure)
    return 0 if plan.reachable else 1

"""``visplan region SCENE``: the placements that see a target (paper 3.1, 3.2 and 4).

Complete visibility (the default model) of a named scene region or a polygon given on the
command line: stationary, or translating (``--goal`` or ``--goal-polygon``, of any shape) and
optionally rotating (``--rotating``) through a goal region, a goal that is not convex under the
paper's hull rule or exactly over its convex pieces (``--goal-pieces``); optionally shrunk for
positional uncertainty (``--shrink``). Prints the
area [m^2], the number of vertices and the time; writes a picture like the paper's Figures 4
to 7, GeoJSON of the region, or a JSON summary, chosen by the output's suffix. The partial
visibility model (``--model partial``) is :mod:`visplan.commands.region_partial`.
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING, Any

from visplan.commands.arguments import number
from visplan.commands.outputs import DATA, OUTPUTS, PICTURES
from visplan.errors import SceneError

if TYPE_CHECKING:
    from shapely.geometry import Polygon

__all__ = ["GOAL_PIECES", "MAX_RESOLUTION", "MIN_RESOLUTION", "register", "run"]

#: ``--goal-pieces``: :data:`visplan.complete_visibility.GOAL_PIECES` (kept here as plain
#: strings: the parser must not import the geometry).
GOAL_PIECES = ("hull", "convex")

#: The range of ``--resolution`` [m]: the work grows as the inverse square of the cell side
#: (0.05 m over the lab's doorway took 15 s); finer cells are for the Python API.
MIN_RESOLUTION = 0.02
MAX_RESOLUTION = 10.0


def register(sub: Any) -> None:
    """Add the ``region`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "region",
        help="where a sensor sees a target completely (or partially), in metres",
        description=(
            "Compute the region of sensor placements from which a target is completely "
            "visible (Briggs & Donald 2000, section 3.1), for a stationary target or one "
            "translating (--goal) and rotating (--rotating) through a goal region, optionally "
            "shrunk by the sensor's position uncertainty (section 4). --model partial computes "
            "partial visibility instead (section 3.2). Prints area, vertices and time; -o "
            "writes a picture (.png/.svg/.pdf), GeoJSON (.geojson) or a JSON summary (.json). "
            "Angles on the command line are in degrees."
        ),
    )
    p.add_argument("scene", help="scene file (scenes/cornell_lab.yaml) or shipped scene name")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument(
        "--target", metavar="NAME", help="a named region of the scene: a stationary target"
    )
    which.add_argument(
        "--target-polygon",
        metavar='"x,y x,y ..."',
        help="the target's vertices [m]: world frame, or with --goal the body frame "
        "(reference point at the origin)",
    )
    goal = p.add_mutually_exclusive_group()
    goal.add_argument(
        "--goal", metavar="NAME", help="named region the target's reference point moves in"
    )
    goal.add_argument(
        "--goal-polygon",
        metavar='"x,y x,y ..."',
        help="the goal's vertices [m], world frame: any simple polygon, convex or not",
    )
    p.add_argument(
        "--goal-pieces",
        choices=GOAL_PIECES,
        help="complete model, a goal that is not convex: 'hull' (default) the paper's rule, one "
        "hull of the whole sweep; 'convex' exactly, the target seen wherever it is in the goal "
        "(the regions of the goal's convex pieces intersected)",
    )
    p.add_argument(
        "--rotating", action="store_true", help="with --goal: the target may take any orientation"
    )
    p.add_argument(
        "--shrink",
        type=float,
        metavar="EPS",
        help="also shrink by a position uncertainty [m] (default: not shrunk)",
    )
    p.add_argument(
        "--model",
        choices=("complete", "partial"),
        default="complete",
        help="visibility model",
    )
    p.add_argument(
        "--aim-uncertainty",
        type=number(0.0, 180.0, "deg"),
        metavar="DEG",
        help="partial model: sensor aim uncertainty [deg], in [0, 180] (default: 0)",
    )
    p.add_argument(
        "--resolution",
        type=number(MIN_RESOLUTION, MAX_RESOLUTION, "m"),
        metavar="R",
        help=f"partial model with --goal: largest cell side of the inner/outer bounds [m], in "
        f"[{MIN_RESOLUTION:g}, {MAX_RESOLUTION:g}] (default: chosen from the target, cells "
        "that fit in its inscribed disc, at most a few hundred)",
    )
    p.add_argument(
        "--exact",
        action="store_true",
        help="partial model with --goal: the exact region of the swept sweep (conic arcs, "
        "approximated from inside to --tolerance) instead of the fast certified inner bound",
    )
    p.add_argument(
        "--aim-rule",
        choices=("paper", "cone"),
        default=None,
        help="partial model with --aim-uncertainty, stationary target: 'paper' drops visibility "
        "wedges narrower than the aim error (the paper's filter, the default); 'cone' keeps the "
        "placements from which some aim has its whole cone on the target (section 4's definition)",
    )
    p.add_argument(
        "--tolerance",
        type=number(1e-6, 1.0, "m"),
        metavar="M",
        help="with --exact or --aim-rule cone: how far inside its curved boundary the region "
        "may be [m], in [1e-06, 1] (default: 1e-4 of the scene's size)",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        help=f"write a picture ({', '.join(PICTURES)}), GeoJSON (.geojson) or a JSON summary "
        "(.json) (default: print only)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the scene and the target, compute the region, report it and write the output."""
    from visplan.commands.arguments import parse_polygon
    from visplan.commands.outputs import check_output
    from visplan.scene import load_scene

    if args.output is not None:
        check_output(args.output, OUTPUTS)
    scene = load_scene(args.scene)
    if args.target is not None:
        if args.goal is not None or args.goal_polygon is not None:
            raise SceneError(
                "--target: with --goal the target is a body-frame polygon "
                "(reference point at the origin); give it with --target-polygon"
            )
        target = scene.region(args.target)
        label = f"region {args.target!r}"
    else:
        target = parse_polygon(args.target_polygon)
        label = "the given polygon"
    goal: Polygon | None = None
    if args.goal is not None:
        goal = scene.region(args.goal)
    elif args.goal_polygon is not None:
        goal = parse_polygon(args.goal_polygon, "--goal-polygon")
    if args.goal_pieces is not None and goal is None:
        raise SceneError("--goal-pieces: needs a goal (--goal or --goal-polygon)")
    if args.model == "partial":
        if args.goal_pieces is not None:
            raise SceneError("--goal-pieces: applies to --model complete only")
        from visplan.commands.region_partial import run_partial

        return run_partial(args, scene, target, goal)
    for option, value in (
        ("--aim-uncertainty", args.aim_uncertainty),
        ("--resolution", args.resolution),
        ("--aim-rule", args.aim_rule),
        ("--tolerance", args.tolerance),
        ("--exact", args.exact or None),
    ):
        if value is not None:
            raise SceneError(f"{option}: applies to --model partial only")
    return _run_complete(args, scene, target, goal, label)


def _run_complete(
    args: argparse.Namespace, scene: Any, target: Polygon, goal: Polygon | None, label: str
) -> int:
    from visplan.commands.outputs import attempt, finish, n_vertices
    from visplan.complete_visibility import complete_visibility_details
    from visplan.convex_pieces import is_convex
    from visplan.geometry import polygons_of
    from visplan.text import printable
    from visplan.uncertainty import shrink

    env = scene.environment
    rule = args.goal_pieces or "hull"
    start = time.perf_counter()
    details = complete_visibility_details(
        env, target, goal, rotating=args.rotating, goal_pieces=rule
    )
    elapsed = time.perf_counter() - start
    region = details.region
    motion = ""
    if goal is not None:
        how = "rotating and translating" if args.rotating else "translating"
        motion = f" {how} through {repr(args.goal) if args.goal else 'the given goal'}"
        if len(details.piece_hulls) > 1:
            motion += f" (exactly: the goal in {len(details.piece_hulls)} convex pieces)"
        elif rule == "hull" and not is_convex(goal, "goal"):
            motion += " (the paper's hull rule; --goal-pieces convex for the exact region)"
    shrunk = None
    elapsed_s = 0.0
    if args.shrink is not None:
        start = time.perf_counter()
        shrunk = shrink(region, args.shrink)
        elapsed_s = time.perf_counter() - start
    # Write before printing: a reader that goes away (| head) must not lose the file, and a
    # failed write is reported after the result, which is printed all the same.
    failure = None
    if args.output is not None:
        failure = attempt(args.output, lambda: _write(args, scene, details, shrunk, label + motion))
    print(
        printable(
            f"{scene.name}: complete visibility of {label}{motion}: {region.area:.3f} m^2, "
            f"{n_vertices(region)} vertices, {len(polygons_of(region))} piece(s), "
            f"{elapsed * 1000:.1f} ms"
        )
    )
    if shrunk is not None:
        print(
            f"  shrunk by {args.shrink:g} m: {shrunk.area:.3f} m^2, {n_vertices(shrunk)} vertices, "
            f"{elapsed_s * 1000:.1f} ms"
        )
    finish(args.output, failure)
    return 0


def _write(args: argparse.Namespace, scene: Any, details: Any, shrunk: Any, what: str) -> None:
    from pathlib import Path

    from visplan.commands.outputs import feature, n_vertices, write_json

    suffix = Path(args.output).suffix.lower()
    if suffix in PICTURES:
        from visplan.drawing.complete import region_figure
        from visplan.drawing.scene import save_figure

        title = f"{scene.name}: complete visibility of {what}"
        if shrunk is not None:
            title += f", shrunk by {args.shrink:g} m"
        save_figure(region_figure(scene, details, shrunk=shrunk, title=title), args.output)
        return
    assert suffix in DATA
    features = [
        feature("region", details.region, model="complete", n_vertices=n_vertices(details.region)),
        feature("target_hull", details.hull),
    ]
    if len(details.piece_hulls) > 1:
        features.extend(
            feature("piece_hull", k, piece=i) for i, k in enumerate(details.piece_hulls)
        )
    if shrunk is not None:
        features.append(
            feature(
                "shrunk", shrunk, position_uncertainty_m=args.shrink, n_vertices=n_vertices(shrunk)
            )
        )
    if suffix == ".geojson":
        doc: dict[str, Any] = {"type": "FeatureCollection", "features": features}
    else:
        doc = {
            "scene": scene.name,
            "model": "complete",
            "target": what,
            "area_m2": float(details.region.area),
            "n_vertices": n_vertices(details.region),
            "goal_pieces": args.goal_pieces or "hull",
            "n_pieces": len(details.piece_hulls),
            "shrunk_area_m2": None if shrunk is None else float(shrunk.area),
            "features": features,
        }
    write_json(args.output, doc)

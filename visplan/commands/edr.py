"""``visplan edr SCENE``: EDR placements that tell the goal from the failure region (paper 5).

For a target polygon (body frame, reference point at the origin) whose reference point ends in
the goal region ``--goal`` or in the failure region ``--failure`` of the scene, computes the
placements ``R(G) & R(H) - C(G, H)`` from which either outcome is seen and the two are never
confused, and the confusable placements ``C(G, H)``. Prints the areas [m^2] and the time;
writes a picture like the paper's Figures 1, 3 and 11 to 14, GeoJSON, or a JSON summary, chosen
by the output's suffix.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

from visplan.commands.arguments import number
from visplan.commands.outputs import OUTPUTS, PICTURES
from visplan.commands.region import MAX_RESOLUTION, MIN_RESOLUTION

__all__ = ["ANGLE_TOLERANCE_DEG", "register", "run"]

#: :data:`visplan.edr.ANGLE_TOLERANCE` (1e-9 rad) in degrees, the default of
#: ``--angle-tolerance`` as ``--help`` shows it (a test holds the two equal; importing
#: visplan.edr here would load numpy and shapely for ``--help``).
ANGLE_TOLERANCE_DEG = 5.7295779513082324e-08


def register(sub: Any) -> None:
    """Add the ``edr`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "edr",
        help="where a sensor tells goal from failure and never confuses them, in metres",
        description=(
            "Compute the EDR placements R(G) & R(H) - C(G, H) of Briggs & Donald 2000, "
            "section 5: from them a range finder (distance and surface normal) sees the target "
            "wherever its reference point is in the goal or the failure region, and a reading "
            "of the target in the goal can never come from the target in the failure region. "
            "Also the confusable placements C(G, H). For polygonal regions the recognizable "
            "region is a certified inner bound and the confusable one an inner bound. Prints "
            "areas and time; -o writes a picture (.png/.svg/.pdf), GeoJSON (.geojson) or a "
            "JSON summary (.json)."
        ),
    )
    p.add_argument("scene", help="scene file (scenes/cornell_lab.yaml) or shipped scene name")
    p.add_argument(
        "--target-polygon",
        required=True,
        metavar='"x,y x,y ..."',
        help="the target's vertices in its body frame (reference point at the origin) [m]",
    )
    p.add_argument("--goal", required=True, metavar="NAME", help="named region: the goal G")
    p.add_argument(
        "--failure", required=True, metavar="NAME", help="named region: the failure region H"
    )
    p.add_argument(
        "--resolution",
        type=number(MIN_RESOLUTION, MAX_RESOLUTION, "m"),
        metavar="R",
        help=f"largest cell side of the regions [m], in [{MIN_RESOLUTION:g}, "
        f"{MAX_RESOLUTION:g}]; the result depends on it (default: a third of the target's median "
        "edge, capped so that a region has at most a few hundred cells)",
    )
    p.add_argument(
        "--angle-tolerance",
        type=number(0.0, 90.0, "deg"),
        default=ANGLE_TOLERANCE_DEG,
        metavar="DEG",
        help="edges whose normals differ by at most this angle have the same orientation "
        "[deg], in [0, 90] (default: %(default).3g deg = 1e-9 rad)",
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
    """Load the scene, compute the EDR placements, report them and write the output."""
    from visplan.commands.arguments import parse_polygon
    from visplan.commands.outputs import attempt, check_output, finish
    from visplan.edr import ANGLE_TOLERANCE, edr_placements
    from visplan.scene import load_scene
    from visplan.text import printable

    if args.output is not None:
        check_output(args.output, OUTPUTS)
    scene = load_scene(args.scene)
    target = parse_polygon(args.target_polygon)
    goal = scene.region(args.goal)
    failure = scene.region(args.failure)
    angle = math.radians(args.angle_tolerance)
    if args.angle_tolerance == ANGLE_TOLERANCE_DEG:
        angle = ANGLE_TOLERANCE  # the default exactly, not through a round trip in degrees
    start = time.perf_counter()
    result = edr_placements(
        scene.environment,
        target,
        goal,
        failure,
        resolution=args.resolution,
        angle_tolerance=angle,
    )
    elapsed = time.perf_counter() - start
    rec, conf = result.recognizable, result.confusable
    how = "exact" if result.exact else "certified inner bound"
    wrote = None
    if args.output is not None:
        wrote = attempt(args.output, lambda: _write(args, scene, result, target))
    print(
        printable(
            f"{scene.name}: EDR placements for goal {args.goal!r} and failure "
            f"{args.failure!r}: recognizable {rec.area:.3f} m^2 ({how}; outer bound "
            f"{result.recognizable_outer.area:.3f} m^2), confusable {conf.area:.3f} m^2, "
            f"overlap {sum(o.area for _, o in result.overlap):.4f} m^2, {elapsed:.2f} s"
        )
    )
    finish(args.output, wrote)
    return 0


def _write(args: argparse.Namespace, scene: Any, result: Any, target: Any) -> None:
    from visplan.commands.outputs import feature as _feature
    from visplan.commands.outputs import n_vertices, write_json

    suffix = Path(args.output).suffix.lower()
    what = f"goal {args.goal!r}, failure {args.failure!r}"
    if suffix in PICTURES:
        from visplan.drawing.edr import edr_figure

        edr_figure(scene, args.output, f"{scene.name}: EDR placements, {what}", result, target)
        return
    features = [
        _feature(
            "recognizable",
            result.recognizable,
            bound="exact" if result.exact else "inner",
            n_vertices=n_vertices(result.recognizable),
        ),
        _feature("recognizable_outer", result.recognizable_outer, bound="outer"),
        _feature("confusable", result.confusable, bound="exact" if result.exact else "inner"),
        *(
            _feature("overlap", o, normal_rad=float(alpha), length_m=float(o.length))
            for alpha, o in result.overlap
        ),
        _feature("swept_goal", result.swept_goal),
        _feature("swept_failure", result.swept_failure),
    ]
    if suffix == ".geojson":
        doc: dict[str, Any] = {"type": "FeatureCollection", "features": features}
    else:
        doc = {
            "scene": scene.name,
            "goal": args.goal,
            "failure": args.failure,
            "exact": bool(result.exact),
            "recognizable_area_m2": float(result.recognizable.area),
            "recognizable_outer_area_m2": float(result.recognizable_outer.area),
            "confusable_area_m2": float(result.confusable.area),
            "features": features,
        }
    write_json(args.output, doc)

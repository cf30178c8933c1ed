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
import json
import math
import time
from pathlib import Path
from typing import Any

from shapely.geometry import mapping
from shapely.geometry.base import BaseGeometry

from visplan.commands.region import OUTPUTS, PICTURES, n_vertices, parse_polygon
from visplan.errors import SceneError

__all__ = ["register", "run"]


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
        "--resolution", type=float, metavar="R", help="largest cell side of the regions [m]"
    )
    p.add_argument(
        "--angle-tolerance",
        type=float,
        metavar="DEG",
        help="edges within this angle have the same orientation [deg] (default 1e-9 rad)",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        help="write a picture (.png, .svg, .pdf), GeoJSON (.geojson) or a JSON summary (.json)",
    )
    p.set_defaults(func=run)


def _feature(name: str, geom: BaseGeometry, **props: Any) -> dict[str, Any]:
    return {
        "type": "Feature",
        "properties": {"name": name, "area_m2": float(geom.area), **props},
        "geometry": mapping(geom) if not geom.is_empty else None,
    }


def run(args: argparse.Namespace) -> int:
    """Load the scene, compute the EDR placements, report them and write the output."""
    from visplan.edr import ANGLE_TOLERANCE, edr_placements
    from visplan.scene import load_scene

    if args.output is not None and Path(args.output).suffix.lower() not in OUTPUTS:
        raise SceneError(
            f"--output: cannot write {args.output!r} (valid endings: {', '.join(OUTPUTS)})"
        )
    scene = load_scene(args.scene)
    target = parse_polygon(args.target_polygon)
    goal = scene.region(args.goal)
    failure = scene.region(args.failure)
    angle = ANGLE_TOLERANCE
    if args.angle_tolerance is not None:
        if not math.isfinite(args.angle_tolerance):
            raise SceneError(f"--angle-tolerance: must be finite, got {args.angle_tolerance}")
        angle = math.radians(args.angle_tolerance)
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
    print(
        f"{scene.name}: EDR placements for goal {args.goal!r} and failure {args.failure!r}: "
        f"recognizable {rec.area:.3f} m^2 ({how}; outer bound "
        f"{result.recognizable_outer.area:.3f} m^2), confusable {conf.area:.3f} m^2, "
        f"overlap {sum(o.area for _, o in result.overlap):.4f} m^2, {elapsed:.2f} s"
    )
    if args.output is not None:
        try:
            _write(args, scene, result, target)
        except OSError as exc:
            raise SceneError(f"--output: cannot write {args.output!r} ({exc})") from exc
        print(f"  -> {args.output}")
    return 0


def _write(args: argparse.Namespace, scene: Any, result: Any, target: Any) -> None:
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
    Path(args.output).write_text(json.dumps(doc, indent=1))

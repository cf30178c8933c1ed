"""``visplan region SCENE``: the placements that see a target (paper 3.1, 3.2 and 4).

Complete visibility (the default model) of a named scene region or a polygon given on the
command line: stationary, or translating (``--goal``) and optionally rotating (``--rotating``)
through a goal region; optionally shrunk for positional uncertainty (``--shrink``). Prints the
area [m^2], the number of vertices and the time; writes a picture like the paper's Figures 4
to 7, GeoJSON of the region, or a JSON summary, chosen by the output's suffix. The partial
visibility model (``--model partial``) is handed to :mod:`visplan.commands.region_partial`.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon, mapping
from shapely.geometry.base import BaseGeometry

from visplan.errors import SceneError
from visplan.geometry import as_polygon, polygons_of

__all__ = ["OUTPUTS", "PICTURES", "parse_polygon", "register", "run"]

#: The output endings the region-like commands write: pictures, then data.
PICTURES = (".png", ".svg", ".pdf")
OUTPUTS = (*PICTURES, ".geojson", ".json")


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
            "writes a picture (.png/.svg/.pdf), GeoJSON (.geojson) or a JSON summary (.json)."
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
    p.add_argument(
        "--goal", metavar="NAME", help="named region the target's reference point moves in"
    )
    p.add_argument(
        "--rotating", action="store_true", help="with --goal: the target may take any orientation"
    )
    p.add_argument(
        "--shrink", type=float, metavar="EPS", help="also shrink by a position uncertainty [m]"
    )
    p.add_argument(
        "--model",
        choices=("complete", "partial"),
        default="complete",
        help="visibility model (default: complete)",
    )
    p.add_argument(
        "--aim-uncertainty",
        type=float,
        metavar="DEG",
        help="partial model: sensor aim uncertainty [deg]",
    )
    p.add_argument(
        "--resolution",
        type=float,
        metavar="R",
        help="partial model with --goal: resolution of the inner/outer bounds [m]",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        help="write a picture (.png, .svg, .pdf), GeoJSON (.geojson) or a JSON summary (.json)",
    )
    p.set_defaults(func=run)


def parse_polygon(text: str, what: str = "--target-polygon") -> Polygon:
    """A polygon from ``"x,y x,y ..."`` [m]; malformed text raises SceneError naming ``what``.

    Examples
    --------
    >>> parse_polygon("0,0 1,0 1,1").area
    0.5
    """
    vertices = []
    for i, token in enumerate(text.replace(";", " ").split()):
        parts = token.split(",")
        if len(parts) != 2:
            raise SceneError(f"{what}: vertex {i} {token!r} is not of the form x,y")
        try:
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            raise SceneError(f"{what}: vertex {i} {token!r} is not a pair of numbers") from None
        vertices.append((x, y))
    return as_polygon(vertices, what)


def n_vertices(geom: BaseGeometry) -> int:
    """Distinct vertices of a polygonal region (closing points not counted)."""
    return sum(
        len(ring.coords) - 1 for p in polygons_of(geom) for ring in (p.exterior, *p.interiors)
    )


def _feature(name: str, geom: BaseGeometry, **props: Any) -> dict[str, Any]:
    return {
        "type": "Feature",
        "properties": {"name": name, "area_m2": float(geom.area), **props},
        "geometry": mapping(geom) if not geom.is_empty else None,
    }


def _check_output(output: str | None) -> None:
    if output is not None and Path(output).suffix.lower() not in OUTPUTS:
        raise SceneError(f"--output: cannot write {output!r} (valid endings: {', '.join(OUTPUTS)})")


def run(args: argparse.Namespace) -> int:
    """Load the scene and the target, compute the region, report it and write the output."""
    from visplan.scene import load_scene

    _check_output(args.output)
    scene = load_scene(args.scene)
    if args.target is not None:
        if args.goal is not None:
            raise SceneError(
                "--target: with --goal the target is a body-frame polygon "
                "(reference point at the origin); give it with --target-polygon"
            )
        target = scene.region(args.target)
        label = f"region {args.target!r}"
    else:
        target = parse_polygon(args.target_polygon)
        label = "the given polygon"
    goal = scene.region(args.goal) if args.goal is not None else None
    if args.model == "partial":
        return _run_partial(args, scene, target, goal)
    for option, value in (
        ("--aim-uncertainty", args.aim_uncertainty),
        ("--resolution", args.resolution),
    ):
        if value is not None:
            raise SceneError(f"{option}: applies to --model partial only")
    return _run_complete(args, scene, target, goal, label)


def _run_partial(
    args: argparse.Namespace, scene: Any, target: Polygon, goal: Polygon | None
) -> int:
    try:
        module = importlib.import_module("visplan.commands.region_partial")
    except ModuleNotFoundError as exc:
        if exc.name != "visplan.commands.region_partial":
            raise
        print("visplan region: error: partial visibility is not available yet", file=sys.stderr)
        return 2
    return int(module.run_partial(args, scene, target, goal))


def _run_complete(
    args: argparse.Namespace, scene: Any, target: Polygon, goal: Polygon | None, label: str
) -> int:
    from visplan.complete_visibility import complete_visibility_details
    from visplan.uncertainty import shrink

    env = scene.environment
    start = time.perf_counter()
    details = complete_visibility_details(env, target, goal, rotating=args.rotating)
    elapsed = time.perf_counter() - start
    region = details.region
    motion = ""
    if goal is not None:
        how = "rotating and translating" if args.rotating else "translating"
        motion = f" {how} through {args.goal!r}"
    print(
        f"{scene.name}: complete visibility of {label}{motion}: {region.area:.3f} m^2, "
        f"{n_vertices(region)} vertices, {len(polygons_of(region))} piece(s), "
        f"{elapsed * 1000:.1f} ms"
    )
    shrunk = None
    if args.shrink is not None:
        start = time.perf_counter()
        shrunk = shrink(region, args.shrink)
        elapsed_s = time.perf_counter() - start
        print(
            f"  shrunk by {args.shrink:g} m: {shrunk.area:.3f} m^2, {n_vertices(shrunk)} vertices, "
            f"{elapsed_s * 1000:.1f} ms"
        )
    if args.output is not None:
        try:
            _write(args, scene, details, shrunk, label + motion)
        except OSError as exc:
            raise SceneError(f"--output: cannot write {args.output!r} ({exc})") from exc
        print(f"  -> {args.output}")
    return 0


def _write(args: argparse.Namespace, scene: Any, details: Any, shrunk: Any, what: str) -> None:
    suffix = Path(args.output).suffix.lower()
    if suffix in PICTURES:
        from visplan.drawing.complete import region_figure
        from visplan.drawing.scene import save_figure

        title = f"{scene.name}: complete visibility of {what}"
        if shrunk is not None:
            title += f", shrunk by {args.shrink:g} m"
        save_figure(region_figure(scene, details, shrunk=shrunk, title=title), args.output)
        return
    features = [
        _feature("region", details.region, model="complete", n_vertices=n_vertices(details.region)),
        _feature("target_hull", details.hull),
    ]
    if shrunk is not None:
        features.append(
            _feature(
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
            "shrunk_area_m2": None if shrunk is None else float(shrunk.area),
            "features": features,
        }
    Path(args.output).write_text(json.dumps(doc, indent=1))

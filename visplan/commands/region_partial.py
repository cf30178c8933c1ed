"""``visplan region ... --model partial``: partial visibility regions (paper 3.2 and 4).

The ``region`` command (:mod:`visplan.commands.region`) parses the arguments, loads the scene
and the target, and hands over to :func:`run_partial` for the partial visibility model. This
prints the area [m^2], the number of vertices and the time, and for a goal the certified inner
and the outer bound and their gap; it writes a picture like the paper's Figures 8 to 10 (rays,
triangles, shadows, the region), GeoJSON or a JSON summary, chosen by the output's suffix.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from visplan.commands.outputs import (
    OUTPUTS,
    PICTURES,
    attempt,
    check_output,
    finish,
    n_vertices,
    write_json,
)
from visplan.commands.outputs import feature as _feature
from visplan.errors import SceneError
from visplan.geometry import Region, polygons_of
from visplan.scene import Scene
from visplan.text import printable

__all__ = ["n_vertices", "run_partial"]


def _aim_radians(args: argparse.Namespace) -> float:
    deg = getattr(args, "aim_uncertainty", None)
    if deg is None:
        return 0.0
    value = float(deg)
    if math.isnan(value) or value < 0.0 or math.isinf(value):
        raise SceneError(f"--aim-uncertainty: must be a finite angle >= 0 degrees, got {deg}")
    return math.radians(value)


def _shrink(region: Region, args: argparse.Namespace) -> Region | None:
    eps = getattr(args, "shrink", None)
    if eps is None:
        return None
    from visplan import shrink

    return shrink(region, float(eps))


def _write(path: str, features: list[dict[str, Any]], summary: dict[str, Any]) -> None:
    suffix = Path(path).suffix.lower()
    if suffix == ".geojson":
        doc: dict[str, Any] = {"type": "FeatureCollection", "features": features}
    else:
        doc = {**summary, "features": features}
    write_json(path, doc)


def run_partial(
    args: argparse.Namespace, scene: Scene, target: Polygon, goal: Polygon | None
) -> int:
    """Compute and report a partial visibility region; returns the exit code.

    Parameters
    ----------
    args
        The parsed ``region`` arguments: ``aim_uncertainty`` [deg] or None, ``resolution`` [m]
        or None, ``shrink`` [m] or None, ``output`` (a path ending in .png, .svg, .pdf,
        .geojson or .json, or None), ``rotating`` (any orientation in the goal; needs a goal).
    scene
        The loaded scene.
    target
        The target: world frame if ``goal`` is None, else body frame (reference point at the
        origin) [m].
    goal
        The goal region of the reference point [m], or None for a stationary target.
    """
    from visplan.partial_visibility import partial_visibility_details
    from visplan.swept_partial import partial_visibility_bounds_details

    rotating = bool(getattr(args, "rotating", False))
    if rotating and goal is None:
        raise SceneError(
            "--rotating: a rotating target needs --goal (the region its reference point may "
            "occupy); without a goal the target is stationary"
        )
    output = getattr(args, "output", None)
    if output is not None:
        check_output(output, OUTPUTS)
    eps = _aim_radians(args)
    env = scene.environment
    t0 = time.perf_counter()
    if goal is None:
        result = partial_visibility_details(env, target, aim_uncertainty=eps)
        region = result.region
        bounds = None
    else:
        bounds = partial_visibility_bounds_details(
            env,
            target,
            goal,
            resolution=getattr(args, "resolution", None),
            aim_uncertainty=eps,
            rotating=rotating,
        )
        region = bounds.inner
        result = None
    elapsed = time.perf_counter() - t0
    shrunk = _shrink(region, args)

    aim_txt = f", aim uncertainty {math.degrees(eps):g} deg" if eps > 0 else ""
    lines: list[str] = []
    lines.append(
        f"{scene.name}: partial visibility region {region.area:.3f} m^2, "
        f"{n_vertices(region)} vertices, {len(polygons_of(region))} parts{aim_txt}, "
        f"{elapsed * 1000:.1f} ms"
    )
    summary: dict[str, Any] = {
        "scene": scene.name,
        "model": "partial",
        "area_m2": float(region.area),
        "vertices": n_vertices(region),
        "time_s": elapsed,
        "aim_uncertainty_rad": eps,
    }
    features = [_feature("region", region)]
    if result is not None:
        lines.append(
            f"  {len(result.triangles)} visibility triangles, {len(result.triangles.rays)} rays, "
            f"shadows {result.shadows.area:.3f} m^2"
        )
        summary["triangles"] = len(result.triangles)
        summary["shadows_area_m2"] = float(result.shadows.area)
        if eps > 0:
            lines.append(f"  unfiltered region {result.unfiltered.area:.3f} m^2")
            summary["unfiltered_area_m2"] = float(result.unfiltered.area)
            features.append(_feature("unfiltered", result.unfiltered))
        features.append(_feature("shadows", result.shadows))
        features.append(_feature("target", result.target))
    if bounds is not None:
        lines.append(
            f"  inner bound {bounds.inner.area:.3f} m^2 (certified), outer bound "
            f"{bounds.outer.area:.3f} m^2, gap {bounds.gap_area:.4f} m^2 at resolution "
            f"{bounds.resolution:g} m ({len(bounds.cells)} cells, {len(bounds.samples)} samples)"
        )
        summary.update(
            inner_area_m2=float(bounds.inner.area),
            outer_area_m2=float(bounds.outer.area),
            gap_area_m2=float(bounds.gap_area),
            resolution_m=float(bounds.resolution),
        )
        features.append(_feature("outer", bounds.outer))
        features.append(_feature("swept", bounds.swept))
    if shrunk is not None:
        lines.append(f"  shrunk by {float(args.shrink):g} m: {shrunk.area:.3f} m^2")
        summary["shrunk_area_m2"] = float(shrunk.area)
        features.append(_feature("shrunk", shrunk, shrink_m=float(args.shrink)))

    failure = None
    if output is not None:
        failure = attempt(
            output,
            lambda: _write_output(
                output, scene, features, summary, result, bounds, goal, shrunk, rotating, aim_txt
            ),
        )
    for line in lines:
        print(printable(line))
    finish(output, failure)
    return 0


def _write_output(
    output: str,
    scene: Scene,
    features: list[dict[str, Any]],
    summary: dict[str, Any],
    result: Any,
    bounds: Any,
    goal: Polygon | None,
    shrunk: Region | None,
    rotating: bool,
    aim_txt: str,
) -> None:
    if Path(output).suffix.lower() not in PICTURES:
        _write(output, features, summary)
        return
    from visplan.drawing.partial import partial_figure

    region = bounds.inner if bounds is not None else result.region
    what = "stationary"
    if goal is not None:
        what = "rotating and translating" if rotating else "translating through the goal"
    title = f"{scene.name}: partial visibility, target {what}{aim_txt}: {region.area:.2f} m^2"
    if bounds is not None and goal is not None:
        title += f", gap {bounds.gap_area:.3f} m^2"
    partial_figure(scene, output, title, result=result, bounds=bounds, goal=goal, shrunk=shrunk)

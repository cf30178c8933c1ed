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
from collections.abc import Callable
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
    exact = bool(getattr(args, "exact", False))
    aim_rule = getattr(args, "aim_rule", None) or "paper"
    if rotating and goal is None:
        raise SceneError(
            "--rotating: a rotating target needs --goal (the region its reference point may "
            "occupy); without a goal the target is stationary"
        )
    output = getattr(args, "output", None)
    if output is not None:
        check_output(output, OUTPUTS)
    eps = _aim_radians(args)
    _check_combination(args, goal, exact, aim_rule, eps, rotating)
    if exact:
        assert goal is not None  # _check_combination: --exact needs --goal
        return _run_exact(args, scene, target, goal, output)
    if aim_rule == "cone":
        return _run_cone(args, scene, target, eps, output)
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
    _report_shrunk(shrunk, args, lines, summary, features)

    return _finish(
        output,
        lambda: _write_output(
            str(output), scene, features, summary, result, bounds, goal, shrunk, rotating, aim_txt
        ),
        lines,
    )


def _report_shrunk(
    shrunk: Region | None,
    args: argparse.Namespace,
    lines: list[str],
    summary: dict[str, Any],
    features: list[dict[str, Any]],
) -> None:
    """Add the shrunk region (``--shrink``) to the printed lines, the summary and the features."""
    if shrunk is None:
        return
    lines.append(f"  shrunk by {float(args.shrink):g} m: {shrunk.area:.3f} m^2")
    summary["shrunk_area_m2"] = float(shrunk.area)
    features.append(_feature("shrunk", shrunk, shrink_m=float(args.shrink)))


def _check_combination(
    args: argparse.Namespace,
    goal: Polygon | None,
    exact: bool,
    aim_rule: str,
    eps: float,
    rotating: bool,
) -> None:
    """Refuse option combinations that have no meaning, naming the option and why."""
    if exact:
        if goal is None:
            raise SceneError(
                "--exact: the exact swept region is for a target moving through a goal "
                "(give --goal); a stationary target's region is already exact"
            )
        for option, value in (
            ("--rotating", rotating or None),
            ("--aim-uncertainty", eps or None),
            ("--resolution", getattr(args, "resolution", None)),
        ):
            if value is not None:
                raise SceneError(f"{option}: not available with --exact (fixed orientation)")
    if aim_rule == "cone":
        if goal is not None:
            raise SceneError("--aim-rule cone: for a stationary target (without --goal)")
        if eps <= 0.0:
            raise SceneError("--aim-rule cone: give --aim-uncertainty > 0 (the cone's half-width)")
        if eps >= math.pi / 2:
            raise SceneError(
                f"--aim-uncertainty: with --aim-rule cone it must be below 90 deg (the cone "
                f"(psi - eps, psi + eps) is narrower than a half-turn), got {math.degrees(eps):g}"
            )
    if getattr(args, "tolerance", None) is not None and not (exact or aim_rule == "cone"):
        raise SceneError("--tolerance: applies to --exact or --aim-rule cone only")


def _run_exact(
    args: argparse.Namespace, scene: Scene, target: Polygon, goal: Polygon, output: str | None
) -> int:
    """The exact swept region (paper 3.2.2-3.2.3): print it, write the output."""
    from visplan.swept_exact import swept_partial_visibility_details

    t0 = time.perf_counter()
    result = swept_partial_visibility_details(
        scene.environment, target, goal, tolerance=getattr(args, "tolerance", None)
    )
    elapsed = time.perf_counter() - t0
    region = result.region
    shrunk = _shrink(region, args)
    lines = [
        f"{scene.name}: exact partial visibility region over the goal {region.area:.3f} m^2, "
        f"{n_vertices(region)} vertices, {len(polygons_of(region))} parts, "
        f"{elapsed * 1000:.1f} ms",
        f"  {len(result.arcs)} conic boundary arcs (chords within {result.tolerance:.2g} m, "
        f"kept inside), {result.n_faces} faces, {result.n_rays} rays, "
        f"{result.n_candidate_arcs} candidate arcs",
    ]
    summary: dict[str, Any] = {
        "scene": scene.name,
        "model": "partial",
        "exact": True,
        "area_m2": float(region.area),
        "vertices": n_vertices(region),
        "time_s": elapsed,
        "tolerance_m": float(result.tolerance),
        "conic_arcs": len(result.arcs),
        "faces": result.n_faces,
    }
    features = [
        _feature("region", region),
        _feature("merged", result.merged),
        _feature("swept", result.swept),
    ]
    _report_shrunk(shrunk, args, lines, summary, features)

    def draw() -> None:
        from visplan.drawing.exact import swept_exact_figure

        title = (
            f"{scene.name}: exact partial visibility, target translating through the goal: "
            f"{region.area:.2f} m^2, {len(result.arcs)} conic arcs"
        )
        swept_exact_figure(scene, str(output), title, result, goal)

    return _finish(output, _picture_or_data(output, features, summary, draw), lines)


def _run_cone(
    args: argparse.Namespace, scene: Scene, target: Polygon, eps: float, output: str | None
) -> int:
    """Section 4's aim-robust region of a stationary target: print it, write the output."""
    from visplan.aim_cone import aim_cone_details
    from visplan.partial_visibility import partial_visibility_details

    env = scene.environment
    t0 = time.perf_counter()
    result = aim_cone_details(env, target, eps, tolerance=getattr(args, "tolerance", None))
    elapsed = time.perf_counter() - t0
    paper = partial_visibility_details(env, target, aim_uncertainty=eps).region
    region = result.region
    shrunk = _shrink(region, args)
    deg = math.degrees(eps)
    lines = [
        f"{scene.name}: aim-robust partial visibility region {region.area:.3f} m^2 (some aim's "
        f"whole cone +-{deg:g} deg on the target), {n_vertices(region)} vertices, "
        f"{len(polygons_of(region))} parts, {elapsed * 1000:.1f} ms",
        f"  the paper's filter keeps {paper.area:.3f} m^2; {len(result.circles)} candidate "
        f"circles, {result.n_faces} faces, arcs kept inside to {result.tolerance:.2g} m",
    ]
    summary: dict[str, Any] = {
        "scene": scene.name,
        "model": "partial",
        "aim_rule": "cone",
        "area_m2": float(region.area),
        "paper_area_m2": float(paper.area),
        "vertices": n_vertices(region),
        "time_s": elapsed,
        "aim_uncertainty_rad": eps,
        "tolerance_m": float(result.tolerance),
    }
    features = [_feature("region", region), _feature("paper", paper)]
    _report_shrunk(shrunk, args, lines, summary, features)

    def draw() -> None:
        from visplan.drawing.exact import aim_cone_figure

        title = (
            f"{scene.name}: aim-robust region (whole cone +-{deg:g} deg on the target) "
            f"{region.area:.2f} m^2 vs the paper's filter {paper.area:.2f} m^2"
        )
        aim_cone_figure(scene, str(output), title, result, paper, target)

    return _finish(output, _picture_or_data(output, features, summary, draw), lines)


def _picture_or_data(
    output: str | None,
    features: list[dict[str, Any]],
    summary: dict[str, Any],
    draw: Callable[[], None],
) -> Callable[[], None]:
    """The output's writer: ``draw`` for a picture suffix, else the features as (Geo)JSON."""

    def write() -> None:
        if Path(str(output)).suffix.lower() in PICTURES:
            draw()
        else:
            _write(str(output), features, summary)

    return write


def _finish(output: str | None, write: Callable[[], None], lines: list[str]) -> int:
    """Write the output (if any) before printing, then raise its failure (see ``attempt``)."""
    failure = attempt(output, write) if output is not None else None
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

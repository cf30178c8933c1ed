"""The placement region of a viewing plan: phases 1 and 2 of plan_viewpoint (paper 3.1, 4, 6.2).

From the goal (and, optionally, a target moving through it) to the region the robot may stop
in: the complete visibility region of the goal (paper 3.1), cut by the sensing constraints
(field of view, recognition range), shrunk for the sensor's position uncertainty (paper 4),
intersected with the free space eroded by the robot's radius plus that uncertainty, minus the
(swept) target's hull grown by the radius, and finally the part the robot can reach: the
start's connected component of the free space eroded by its radius (paper 6.2). Each step's
removed area is recorded for the plan's report.

Frames and units: world frame, metres.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

from visplan.complete_visibility import (
    complete_visibility,
    goal_visibility,
    piece_hulls,
    swept_hull,
    swept_target,
)
from visplan.convex_pieces import convex_pieces
from visplan.environment import Environment
from visplan.errors import PlanningError
from visplan.geometry import Region, arc_factor, as_polygon, as_region, polygons_of
from visplan.motion import DiscChecker
from visplan.sensing import SensingModel, SensingRegion, sensing_region
from visplan.uncertainty import QUAD_SEGMENTS, shrink
from visplan.viewing_plan import Pose

__all__: list[str] = []

#: Outward buffers are polygons with vertices on the arc: growing the radius by this puts every
#: chord outside the true circle (visplan.geometry.arc_factor).
ARC = arc_factor(QUAD_SEGMENTS)


def _component(fit: Region, x: float, y: float, slack: float) -> Region:
    """The connected part of ``fit`` holding ``(x, y)`` (or within ``slack`` of it)."""
    p = Point(x, y)
    parts = polygons_of(fit)
    if not parts:
        return Polygon()
    best = min(parts, key=lambda q: q.distance(p))
    return best if best.distance(p) <= slack else Polygon()


@dataclass
class _Regions:
    """The regions of phases 1 and 2 (module docstring), and what each constraint removed."""

    visibility: Region
    hull: Polygon
    centroid: tuple[float, float]
    sensed: Region
    shrunk: Region
    placement: Region
    reach: Region
    constraints: list[dict[str, Any]]
    sensing: SensingRegion | None
    sensing_satisfied: bool | None
    t_vis: float


def _regions(
    env: Environment,
    goal: Polygon,
    start: Pose,
    *,
    r: float,
    eps: float,
    target: Any,
    rotating: bool,
    goal_pieces: str,
    sensing: SensingModel | None,
    sensing_rule: str,
    check: DiscChecker,
) -> _Regions:
    """Phases 1 and 2: the visibility region, the sensing constraints, the shrink and the fit."""
    t0 = time.perf_counter()
    if target is None:
        if rotating:
            raise PlanningError("rotating: only a target moving through the goal can rotate")
        region = goal_visibility(env, goal, goal_pieces=goal_pieces)
        hulls: tuple[Polygon, ...] = (
            tuple(convex_pieces(goal, "goal")) if goal_pieces == "convex" else (swept_hull(goal),)
        )
        centroid_pt = goal.centroid
    else:
        region = complete_visibility(env, target, goal, rotating=rotating, goal_pieces=goal_pieces)
        hulls = piece_hulls(target, goal, rotating=rotating, goal_pieces=goal_pieces)
        centroid_pt = swept_target(target, goal, rotating=rotating).centroid
    hull = _occupied(hulls)
    centroid = (float(centroid_pt.x), float(centroid_pt.y))
    t_vis = time.perf_counter() - t0
    constraints: list[dict[str, Any]] = [
        {"name": "complete visibility", "area_m2": region.area, "removed_m2": None}
    ]

    def step(name: str, before: Region, after: Region, **extra: Any) -> Region:
        constraints.append(
            {
                "name": name,
                "area_m2": after.area,
                "removed_m2": max(0.0, before.area - after.area),
                **extra,
            }
        )
        return after

    sensed: Region = region
    found: SensingRegion | None = None
    satisfied: bool | None = None
    if sensing is not None:
        found = sensing_region(env, goal, sensing)
        near, far = found.recognition_range
        fov = step("field of view", region, as_region(region.intersection(found.field_of_view)))
        close = step(
            "near enough to recognize",
            fov,
            as_region(fov.intersection(found.far)),
            max_distance_m=far,
        )
        sensed = step(
            "far enough to frame",
            close,
            as_region(close.intersection(found.near)),
            min_distance_m=near,
        )
        satisfied = not sensed.is_empty
        if not satisfied and sensing_rule == "fallback":
            sensed = region  # the paper's rule, as the user allowed; the plan says so
    shrunk = step("shrunk by the position uncertainty", sensed, shrink(sensed, eps))
    # The robot must fit at the viewpoint even when it stops eps off it: its disc (wheels
    # included) stays clear by the position uncertainty too.
    clear = shrink(env.free_space, r + eps)
    keep_out = hull.buffer(r * ARC, quad_segs=QUAD_SEGMENTS)
    placement = step(
        "the robot fits, clear by the uncertainty",
        shrunk,
        as_region(shrunk.intersection(clear).difference(keep_out)),
    )
    sx, sy, _ = start
    fit = shrink(env.free_space, r)
    start_free = check.disc_free(sx, sy)
    # A start exactly r from an obstacle may fall just outside the conservative erosion.
    component = _component(fit, sx, sy, 0.01 * r + env.tolerance) if start_free else Polygon()
    reach = as_region(placement.intersection(component)) if not component.is_empty else Polygon()
    step("reachable from the start", placement, reach)
    return _Regions(
        region,
        hull,
        centroid,
        sensed,
        shrunk,
        placement,
        reach,
        constraints,
        found,
        satisfied,
        t_vis,
    )


def _occupied(hulls: tuple[Polygon, ...]) -> Polygon:
    """Where the target may be: the one hull, or the union of the pieces' hulls (a polygon: the
    pieces of a connected goal overlap or share edges; its hull if rounding split it)."""
    if len(hulls) == 1:
        return hulls[0]
    union = unary_union(hulls)
    return union if isinstance(union, Polygon) else as_polygon(union.convex_hull, "target hull")

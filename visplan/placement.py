"""Choosing a viewing pose and a motion to it (paper 6.2 and 6.3).

The planner turns a visibility region into a sensor control strategy for a robot at a known
start pose:

1. the complete visibility region of the goal (paper 3.1): the goal region itself as a
   stationary target, or a target polygon translating (or rotating) through the goal; a goal
   that is not convex under the paper's hull rule or exactly, over its convex pieces
   (``goal_pieces``, :func:`visplan.complete_visibility.complete_visibility`);
2. shrunk for the sensor's positional uncertainty ``eps`` (paper 4, :func:`visplan.shrink`),
   and intersected with the free space eroded by the robot's radius ``r`` (again with
   :func:`visplan.shrink`, whose erosion is conservative: every point left is at least ``r``
   from every wall and obstacle, so the robot's disc fits there), minus the placements where the
   disc would overlap the (swept) target's hull;
3. the boundary of that placement region is discretised into candidate points (its vertices
   and points every ``spacing`` along its edges), sorted by distance from the robot, and the
   first one reachable by a *one-step motion* (turn in place, then a straight segment along
   which the robot's disc stays in free space, :meth:`visplan.motion.DiscChecker.segment_free`)
   is the placement (paper 6.2). The paper stops here when there is none; here OMPL then plans a
   path to a candidate (:func:`visplan.motion.plan_motion`) and the end of the path is improved
   by the same one-step search from each of its vertices;
4. the heading is the direction from the placement to the goal's centroid, and the distance to
   that centroid is returned for the vision loop, which scales its model by it (paper 6.3).

A planning question without an answer (the region is empty, the start is not free, the start
cannot reach the region, OMPL found nothing in time) is a :class:`ViewingPlan` with
``reachable=False`` and a ``reason``, not an exception. Malformed input raises
:class:`~visplan.errors.SceneError` or :class:`~visplan.errors.PlanningError`.

Frames and units: world frame, metres, radians (docs/architecture.md, Conventions).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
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
from visplan.errors import PlanningError, SceneError
from visplan.geometry import Region, arc_factor, as_polygon, as_pose, as_region, polygons_of
from visplan.motion import DEFAULT_ITERATIONS, DiscChecker, path_length, plan_motion, poses_along
from visplan.sensing import SensingModel, SensingRegion, sensing_region
from visplan.uncertainty import QUAD_SEGMENTS, shrink
from visplan.viewing_plan import FAILURES, PlanTimings, ViewingPlan

#: Outward buffers are polygons with vertices on the arc: growing the radius by this puts every
#: chord outside the true circle (visplan.geometry.arc_factor).
ARC = arc_factor(QUAD_SEGMENTS)

__all__ = [
    "FAILURES",
    "PlanTimings",
    "ViewingPlan",
    "boundary_candidates",
    "plan_viewpoint",
]

Pose = tuple[float, float, float]

#: How a sensing model may shape the viewpoint (see :func:`plan_viewpoint`).
SENSING_RULES = ("required", "fallback")


def _positive(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise PlanningError(f"{what}: expected a number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise PlanningError(f"{what}: must be finite and > 0, got {v}")
    return v


def boundary_candidates(region: Region, spacing: float) -> np.ndarray:
    """Points on the boundary of ``region``: its vertices and points along each edge.

    Each edge (of every exterior and hole) of length ``L`` is split into ``ceil(L / spacing)``
    equal pieces; the piece ends are the candidates, so no boundary point is farther than
    ``spacing / 2`` along the boundary from a candidate (paper 6.2: "we discretize the edges of
    the shrunk visibility region").

    Parameters
    ----------
    region
        A Polygon or MultiPolygon [m].
    spacing
        The largest distance between neighbouring candidates along an edge [m], > 0.

    Returns
    -------
    ndarray, shape (N, 2)
        The points [m], without repeats, in boundary order.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> len(boundary_candidates(box(0, 0, 2, 1), 0.5))
    12
    """
    step = _positive(spacing, "spacing")
    chunks: list[np.ndarray] = []
    for poly in polygons_of(region):
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords, dtype=float)
            for a, b in itertools.pairwise(c):
                n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
                f = np.arange(n)[:, None] / n
                chunks.append(a + f * (b - a))
    if not chunks:
        return np.zeros((0, 2))
    pts = np.concatenate(chunks)
    _, first = np.unique(pts, axis=0, return_index=True)
    return pts[np.sort(first)]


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


def _candidates(reach: Region, spacing: float, start: Pose, check: DiscChecker) -> np.ndarray:
    """Phase 3's candidates: boundary points of ``reach``, nearest to the start first, where the
    disc fits."""
    sx, sy, _ = start
    cands = boundary_candidates(reach, spacing) if not reach.is_empty else np.zeros((0, 2))
    if len(cands):
        order = np.argsort(np.hypot(cands[:, 0] - sx, cands[:, 1] - sy), kind="stable")
        cands = cands[order]
        cands = cands[[check.disc_free(float(x), float(y)) for x, y in cands]]
    cands.setflags(write=False)
    return cands


def plan_viewpoint(
    env: Environment,
    goal_region: Any,
    start_pose: Any,
    *,
    robot_radius: float,
    position_uncertainty: float,
    target: Any = None,
    rotating: bool = False,
    goal_pieces: str = "hull",
    spacing: float = 0.1,
    seed: int = 0,
    time_limit: float = 5.0,
    use_ompl: bool = True,
    verbose: bool = False,
    sensing: SensingModel | None = None,
    sensing_rule: str = "required",
    iterations: int = DEFAULT_ITERATIONS,
) -> ViewingPlan:
    """Choose a viewing pose for the goal and a motion to it (paper 6.2 and 6.3).

    Parameters
    ----------
    env
        The environment.
    goal_region
        The goal polygon [m, world frame] (for example the doorway LILY stops in).
    start_pose
        The robot's pose ``(x, y, theta)`` [m, m, rad].
    robot_radius
        The robot's disc radius ``r`` [m], > 0: the disc must fit at every point of the motion
        and at the viewpoint.
    position_uncertainty
        The worst-case placement error ``eps`` [m], >= 0: the visibility region is shrunk by it,
        and the disc at the viewpoint keeps that much clearance.
    target
        None: the goal region itself is the (stationary) target to watch. Otherwise a target
        polygon in its body frame (reference point at the origin) translating through the goal.
    rotating
        With a target: it may also rotate (swept goal, paper 3.1.2).
    goal_pieces
        How a goal that is not convex is watched (the same for a convex one): ``"hull"`` (the
        default), the paper's rule, the hull of the goal (or of the target's sweep through
        it); ``"convex"``, exactly, over the goal's convex pieces: without a target every
        point of the goal (:func:`visplan.complete_visibility.goal_visibility`), with one the
        target wherever it is in the goal. The robot then only keeps off the pieces' hulls,
        not off the goal's notches.
    spacing
        The distance between candidate points along the placement region's edges [m].
    seed
        Seed of the OMPL planner: the same seed gives the same plan.
    time_limit
        Wall-clock safety cap of one OMPL round [s] (planning ends by ``iterations`` first).
    use_ompl
        False: only the paper's one-step search; ``failure == "no-path"`` if it finds nothing.
    verbose
        Let OMPL log at its INFO level.
    sensing
        The camera, the target's model and the matcher's tolerances
        (:class:`visplan.sensing.SensingModel`): the viewpoint must also keep the goal in the
        field of view and lie within the recognition range. None: the paper's rule alone.
    sensing_rule
        ``"required"``: no viewpoint satisfying the sensing constraints is ``region-empty``
        with the reason; ``"fallback"``: then plan with the paper's rule and say so
        (:attr:`ViewingPlan.sensing_satisfied` False).
    iterations
        OMPL's deterministic budget of checks per round (:func:`visplan.motion.plan_motion`).

    Returns
    -------
    ViewingPlan
        With ``reachable`` and, when False, ``failure`` and ``reason``;
        :attr:`ViewingPlan.constraints` says what each constraint removed.

    Raises
    ------
    SceneError
        A malformed goal, target or start pose (NaN, wrong length), a negative or non-finite
        ``position_uncertainty``, a goal that overlaps an obstacle, an unknown ``goal_pieces``,
        or ``env`` not an Environment.
    PlanningError
        A radius, spacing, time limit or budget out of range; a bad seed; ``rotating``
        without a target; an unknown ``sensing_rule``.

    Notes
    -----
    The robot's disc must fit: the free space is eroded by ``r`` with :func:`visplan.shrink`
    (points of the result are at least ``r`` from every wall and obstacle; arcs are approximated
    from inside, so the erosion is at most about 0.3 % of ``r`` too deep), and the placement
    region is the shrunk visibility region intersected with the free space eroded by
    ``r + eps``, minus the target's hull grown by ``r`` (the robot must not stand where the
    target goes). The start's connected component of the free space eroded by ``r`` decides
    ``start-enclosed`` without running a planner. Candidates and motions are then checked
    exactly (:class:`visplan.motion.DiscChecker`).

    Examples
    --------
    >>> wall = [[4, 0], [4.4, 0], [4.4, 4], [4, 4]]
    >>> env = Environment([[0, 0], [10, 0], [10, 6], [0, 6]], [wall])
    >>> plan = plan_viewpoint(env, [[8, 1], [9, 1], [9, 2], [8, 2]], (1, 1, 0),
    ...                       robot_radius=0.2, position_uncertainty=0.1)
    >>> plan.reachable, plan.planner, [round(v, 2) for v in plan.viewpoint]
    (True, 'one-step', [3.97, 4.49, -0.58])
    >>> plan_viewpoint(env, [[8, 1], [9, 1], [9, 2], [8, 2]], (1, 1, 0), robot_radius=0.2,
    ...                position_uncertainty=3.0).failure
    'region-empty'
    """
    t_start = time.perf_counter()
    if not isinstance(env, Environment):
        raise SceneError(f"env: expected a visplan.Environment, got {type(env).__name__}")
    goal = as_polygon(goal_region, "goal_region")
    start = as_pose(start_pose, "start_pose")
    r = _positive(robot_radius, "robot_radius")
    step = _positive(spacing, "spacing")
    _positive(time_limit, "time_limit")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise PlanningError(f"seed: expected an integer >= 0, got {seed!r:.40}")
    if sensing_rule not in SENSING_RULES:
        raise PlanningError(
            f"sensing_rule: {sensing_rule!r:.40} is not one of {', '.join(SENSING_RULES)}"
        )
    eps = float(position_uncertainty)
    _check_candidate_count(env, step)
    check = DiscChecker(env, r)
    reg = _regions(
        env,
        goal,
        start,
        r=r,
        eps=position_uncertainty,
        target=target,
        rotating=rotating,
        goal_pieces=goal_pieces,
        sensing=sensing,
        sensing_rule=sensing_rule,
        check=check,
    )
    t_vis = reg.t_vis
    t_shrink = time.perf_counter() - t_start - t_vis
    cands = _candidates(reg.reach, step, start, check)
    build = _Builder(start, r, eps, step, int(seed), cands, reg, t_start, t_vis, t_shrink)
    sx, sy, _ = start
    if not check.disc_free(sx, sy):
        return build.result(
            "start-not-free",
            f"start not free: a disc of radius {r:g} m at ({sx:g}, {sy:g}) overlaps a wall or "
            "an obstacle",
        )
    if reg.visibility.is_empty:
        return build.result("region-empty", "region empty: no placement sees the goal completely")
    if reg.sensing_satisfied is False and sensing_rule == "required":
        return build.result("region-empty", _sensing_failure(reg))
    if reg.placement.is_empty:
        return build.result(
            "region-empty",
            f"region empty: nothing of the visibility region ({reg.visibility.area:.3g} m^2) is "
            f"left after the constraints: {_removed(reg.constraints)}",
        )
    if reg.reach.is_empty or not len(cands):
        return build.result(
            "start-enclosed",
            f"start enclosed: the free space reachable by a disc of {r:g} m from "
            f"({sx:g}, {sy:g}) does not meet the placement region ({reg.placement.area:.3g} m^2)",
        )

    t1 = time.perf_counter()
    if reg.reach.covers(Point(sx, sy)):
        return build.result("", "", [(sx, sy)], "one-step", time.perf_counter() - t1)
    hit = _first_one_step(check, (sx, sy), cands)
    t_one = time.perf_counter() - t1
    if hit is not None:
        return build.result("", "", [(sx, sy), hit], "one-step", t_one)
    if not use_ompl:
        return build.result(
            "no-path",
            f"no one-step motion to any of {len(cands)} candidates (OMPL not used)",
            t_one=t_one,
        )

    t2 = time.perf_counter()
    motion = plan_motion(
        env,
        (sx, sy),
        [(float(x), float(y)) for x, y in cands],
        robot_radius=r,
        seed=int(seed),
        time_limit=float(time_limit),
        verbose=verbose,
        checker=check,
        iterations=iterations,
    )
    build.capped = motion.capped
    if not motion.found:
        return build.result(
            "no-path",
            f"no path: no one-step motion to any of {len(cands)} candidates, and {motion.reason}",
            t_one=t_one,
            t_motion=time.perf_counter() - t2,
        )
    points = _improve_end(check, list(motion.points), cands)
    return build.result("", "", points, "ompl", t_one, time.perf_counter() - t2)


#: Candidate viewpoints one plan may consider at most (``spacing`` against the room's size).
MAX_CANDIDATES = 200_000


def _check_candidate_count(env: Environment, spacing: float) -> None:
    """Refuse a spacing that would lay out more candidates than :data:`MAX_CANDIDATES`."""
    perimeter = env.free_space.length
    estimate = perimeter / spacing
    if estimate > MAX_CANDIDATES:
        raise PlanningError(
            f"spacing: {spacing:g} m lays out about {estimate:.3g} candidates along "
            f"{perimeter:.3g} m of free-space boundary (at most {MAX_CANDIDATES}); use a spacing "
            f"of at least {perimeter / MAX_CANDIDATES:.2g} m"
        )


def _removed(constraints: list[dict[str, Any]]) -> str:
    parts = [
        f"{c['name']} removed {c['removed_m2']:.3g} m^2"
        for c in constraints
        if c.get("removed_m2") is not None
    ]
    return "; ".join(parts)


def _sensing_failure(reg: _Regions) -> str:
    assert reg.sensing is not None
    near, far = reg.sensing.recognition_range
    if far < near:
        why = (
            f"the camera cannot tell the target in the goal from one behind it at any distance "
            f"(it must stand at least {near:.2f} m away to frame it)"
        )
    else:
        why = f"it must stand {near:.2f}-{far:.2f} m from the goal, with the goal in view"
    return (
        f"region empty: no placement that sees the goal completely satisfies the sensing "
        f"constraints ({why}): {_removed(reg.constraints)}"
    )


@dataclass
class _Builder:
    """Phase 4: turns a chosen path (or a failure) into a :class:`ViewingPlan`."""

    start: Pose
    r: float
    eps: float
    spacing: float
    seed: int
    cands: np.ndarray
    reg: _Regions
    t_start: float
    t_vis: float
    t_shrink: float
    capped: bool = False

    def result(
        self,
        failure: str,
        reason: str,
        points: list[tuple[float, float]] | None = None,
        planner: str | None = None,
        t_one: float = 0.0,
        t_motion: float = 0.0,
    ) -> ViewingPlan:
        reg = self.reg
        cx, cy = reg.centroid
        viewpoint = None
        dist = None
        path: tuple[Pose, ...] = ()
        if points:
            vx, vy = points[-1]
            heading = math.atan2(cy - vy, cx - vx)
            path = poses_along(points, self.start[2], heading)
            if len(path) == 1:  # already in the region: the motion is a turn in place
                path = (self.start, (vx, vy, path[0][2]))
            viewpoint = path[-1]
            dist = math.hypot(cx - vx, cy - vy)
        return ViewingPlan(
            reachable=not failure,
            failure=failure,
            reason=reason,
            viewpoint=viewpoint,
            distance_to_goal=dist,
            goal_centroid=reg.centroid,
            path=path,
            planner=planner,
            path_length=path_length(points) if points else 0.0,
            start_pose=self.start,
            robot_radius=self.r,
            position_uncertainty=self.eps,
            spacing=self.spacing,
            seed=self.seed,
            candidates=self.cands,
            visibility_region=reg.visibility,
            shrunk_region=reg.shrunk,
            placement_region=reg.placement,
            reachable_region=reg.reach,
            target_hull=reg.hull,
            timings=PlanTimings(
                visibility_s=self.t_vis,
                shrink_s=self.t_shrink,
                one_step_s=t_one,
                motion_s=t_motion,
                total_s=time.perf_counter() - self.t_start,
            ),
            constraints=tuple(reg.constraints),
            sensing_region=None if reg.sensing is None else reg.sensing.region,
            sensing_satisfied=reg.sensing_satisfied,
            recognition_range=None if reg.sensing is None else reg.sensing.recognition_range,
            motion_capped=self.capped,
        )


def _first_one_step(
    check: DiscChecker, origin: tuple[float, float], cands: np.ndarray
) -> tuple[float, float] | None:
    """The first candidate (in the given order) reachable from ``origin`` in one straight move."""
    for x, y in cands:
        c = (float(x), float(y))
        if check.segment_free(origin, c):
            return c
    return None


def _improve_end(
    check: DiscChecker, points: list[tuple[float, float]], cands: np.ndarray
) -> list[tuple[float, float]]:
    """Cut the path short: from the vertex that gives the shortest total, go straight to the
    nearest candidate visible from it (the paper's one-step search, run from each vertex).

    The vertices ``0 .. k`` of the path are kept and a straight stretch to the nearest
    one-step-reachable candidate from vertex ``k`` is appended; the ``k`` with the shortest
    total wins. The planned path itself is one option, so the result is never longer. Vertex 0
    (the start) has no one-step candidate, or no planner would have run.
    """
    best = points
    best_len = path_length(points)
    along = 0.0
    for k in range(1, len(points)):
        along += math.dist(points[k - 1], points[k])
        if along >= best_len:
            break
        px, py = points[k]
        order = np.argsort(np.hypot(cands[:, 0] - px, cands[:, 1] - py), kind="stable")
        for i in order:
            c = (float(cands[i, 0]), float(cands[i, 1]))
            total = along + math.dist(points[k], c)
            if total >= best_len:
                break  # farther candidates only make it longer
            if check.segment_free(points[k], c):
                best = [*points[: k + 1], c]
                best_len = total
                break
    if best is not points:
        assert check.path_free(best)
    return best

"""Choosing a viewing pose and a motion to it (paper 6.2 and 6.3).

The planner turns a visibility region into a sensor control strategy for a robot at a known
start pose:

1. the complete visibility region of the goal (paper 3.1): the goal region itself as a
   stationary target, or a target polygon translating (or rotating) through the goal;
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

Frames and units: world frame, metres, radians (DESIGN.md).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from visplan.complete_visibility import complete_visibility, swept_hull, swept_target
from visplan.environment import Environment
from visplan.errors import PlanningError
from visplan.geometry import Region, as_polygon, as_pose, as_region, polygons_of
from visplan.motion import DiscChecker, path_length, plan_motion, poses_along
from visplan.uncertainty import QUAD_SEGMENTS, shrink

__all__ = [
    "FAILURES",
    "PlanTimings",
    "ViewingPlan",
    "boundary_candidates",
    "plan_viewpoint",
]

Pose = tuple[float, float, float]

#: The codes of :attr:`ViewingPlan.failure`, with what each means.
FAILURES: dict[str, str] = {
    "": "reachable",
    "start-not-free": "the robot's disc at the start overlaps a wall or an obstacle",
    "region-empty": "no placement sees the goal completely once shrunk for uncertainty and size",
    "start-enclosed": "the free space around the start does not reach the placement region",
    "no-path": "the motion planner found no verified path within its time limit",
}

#: Outward buffers are polygonised with vertices on the arc; growing the radius by this factor
#: puts every chord outside the true disc, so the keep-out area around the target is
#: conservative (the same argument as in :mod:`visplan.uncertainty`).
_ARC_FACTOR = 1.0 / math.cos(3.0 * math.pi / (8.0 * QUAD_SEGMENTS))


@dataclass(frozen=True)
class PlanTimings:
    """Wall times of the planning stages [s]."""

    visibility_s: float
    shrink_s: float
    one_step_s: float
    motion_s: float
    total_s: float


@dataclass(frozen=True)
class ViewingPlan:
    """A viewing pose, the motion to it, and the regions it was chosen from (paper 6.2-6.3).

    Attributes
    ----------
    reachable : bool
        Whether a pose was found and a verified collision-free motion to it.
    failure : str
        ``""`` when reachable, else a code of :data:`FAILURES`.
    reason : str
        Why not reachable, in words (empty when reachable).
    viewpoint : (x, y, theta) or None
        The viewing pose [m, m, rad]: theta points at the goal's centroid.
    distance_to_goal : float or None
        From the viewpoint to the goal's centroid [m].
    goal_centroid : (x, y)
        The centroid of the goal [m] (of the target's swept area when a target is given).
    path : tuple of (x, y, theta)
        The start pose, then each waypoint with the heading of the stretch that arrives there,
        the last one being the viewpoint (see :func:`visplan.motion.poses_along`); empty when
        not reachable. Execute it as turn, drive straight, ..., final turn.
    planner : str or None
        ``"one-step"`` (turn in place and one straight move, or only a turn when the start is
        already in the region) or ``"ompl"``; None when not reachable.
    path_length : float
        Length of the path [m] (0 when not reachable).
    start_pose : (x, y, theta)
        The start [m, m, rad].
    robot_radius, position_uncertainty, spacing : float
        The parameters used [m].
    seed : int
        The OMPL seed.
    candidates : ndarray, shape (N, 2)
        The candidate points [m] on the placement region's boundary, nearest to the start first.
    visibility_region : Polygon or MultiPolygon
        The complete visibility region of the goal [m].
    shrunk_region : Polygon or MultiPolygon
        ``shrink(visibility_region, position_uncertainty)`` [m].
    placement_region : Polygon or MultiPolygon
        The shrunk region where the robot's disc fits and leaves the target alone [m].
    reachable_region : Polygon or MultiPolygon
        The part of ``placement_region`` in the start's connected component of free space
        (for the robot's disc) [m].
    target_hull : Polygon
        The hull of the (swept) target [m], for drawing.
    timings : PlanTimings

    Two plans compare equal when everything but the candidates (an array, read-only) and the
    timings is equal: the same inputs and seed give equal plans.
    """

    reachable: bool
    failure: str
    reason: str
    viewpoint: Pose | None
    distance_to_goal: float | None
    goal_centroid: tuple[float, float]
    path: tuple[Pose, ...]
    planner: str | None
    path_length: float
    start_pose: Pose
    robot_radius: float
    position_uncertainty: float
    spacing: float
    seed: int
    candidates: np.ndarray = field(compare=False)
    visibility_region: Region
    shrunk_region: Region
    placement_region: Region
    reachable_region: Region
    target_hull: Polygon
    timings: PlanTimings = field(compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The plan as plain JSON-ready values, in the run report's terms (DESIGN.md).

        ``outcome`` (``"planned"`` or ``"unreachable"``), ``failure``, ``reason``, ``start``,
        ``placement`` (``x``, ``y``, ``theta``, ``distance_to_goal``; None when unreachable),
        ``goal_centroid``, ``motion`` (``planner``, ``path`` as ``[x, y, theta]`` lists,
        ``length``), ``parameters`` and ``timing`` (seconds).

        Examples
        --------
        >>> env = Environment([[0, 0], [6, 0], [6, 4], [0, 4]])
        >>> plan = plan_viewpoint(env, [[4, 1], [5, 1], [5, 2], [4, 2]], (1, 3, 0),
        ...                       robot_radius=0.2, position_uncertainty=0.1)
        >>> d = plan.to_dict()
        >>> d["outcome"], d["motion"]["planner"], sorted(d["placement"])
        ('planned', 'one-step', ['distance_to_goal', 'theta', 'x', 'y'])
        """
        placement = None
        if self.viewpoint is not None:
            x, y, t = self.viewpoint
            placement = {"x": x, "y": y, "theta": t, "distance_to_goal": self.distance_to_goal}
        tm = self.timings
        return {
            "outcome": "planned" if self.reachable else "unreachable",
            "failure": self.failure,
            "reason": self.reason,
            "start": list(self.start_pose),
            "placement": placement,
            "goal_centroid": list(self.goal_centroid),
            "motion": {
                "planner": self.planner,
                "path": [list(p) for p in self.path],
                "length": self.path_length,
            },
            "parameters": {
                "robot_radius": self.robot_radius,
                "position_uncertainty": self.position_uncertainty,
                "spacing": self.spacing,
                "seed": self.seed,
                "candidates": len(self.candidates),
            },
            "timing": {
                "visibility_s": tm.visibility_s,
                "shrink_s": tm.shrink_s,
                "one_step_s": tm.one_step_s,
                "motion_s": tm.motion_s,
                "total_s": tm.total_s,
            },
        }

    def summary(self) -> str:
        """A few lines describing the plan, for the command line and logs."""
        x, y, t = self.start_pose
        lines = [f"start      ({x:.3f}, {y:.3f}, {math.degrees(t):.1f} deg)"]
        if not self.reachable or self.viewpoint is None:
            lines.append(f"unreachable ({self.failure}): {self.reason}")
        else:
            vx, vy, vt = self.viewpoint
            lines += [
                f"viewpoint  ({vx:.3f}, {vy:.3f}, {math.degrees(vt):.1f} deg)",
                f"goal       centroid ({self.goal_centroid[0]:.3f}, {self.goal_centroid[1]:.3f})"
                f", distance {self.distance_to_goal:.3f} m",
                f"motion     {self.planner}, {len(self.path) - 1} stretch(es), "
                f"{self.path_length:.3f} m",
            ]
            lines += [
                f"  ({px:.3f}, {py:.3f}, {math.degrees(pt):.1f} deg)" for px, py, pt in self.path
            ]
        tm = self.timings
        lines.append(
            f"regions    visibility {self.visibility_region.area:.2f} m^2, shrunk "
            f"{self.shrunk_region.area:.2f} m^2, placement {self.placement_region.area:.2f} m^2, "
            f"{len(self.candidates)} candidates"
        )
        lines.append(
            f"timing     visibility {tm.visibility_s * 1e3:.1f} ms, "
            f"shrink {tm.shrink_s * 1e3:.1f} ms, one-step {tm.one_step_s * 1e3:.1f} ms, "
            f"motion {tm.motion_s * 1e3:.1f} ms, "
            f"total {tm.total_s * 1e3:.1f} ms"
        )
        return "\n".join(lines)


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


def plan_viewpoint(
    env: Environment,
    goal_region: Any,
    start_pose: Any,
    *,
    robot_radius: float,
    position_uncertainty: float,
    target: Any = None,
    rotating: bool = False,
    spacing: float = 0.1,
    seed: int = 0,
    time_limit: float = 5.0,
    use_ompl: bool = True,
    verbose: bool = False,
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
        The worst-case placement error ``eps`` [m], >= 0: the visibility region is shrunk by it.
    target
        None: the goal region itself is the (stationary) target to watch. Otherwise a target
        polygon in its body frame (reference point at the origin) translating through the goal.
    rotating
        With a target: it may also rotate (swept goal, paper 3.1.2).
    spacing
        The distance between candidate points along the placement region's edges [m].
    seed
        Seed of the OMPL planner: the same seed gives the same plan.
    time_limit
        Seconds OMPL may plan (a round; see :func:`visplan.motion.plan_motion`).
    use_ompl
        False: only the paper's one-step search; ``failure == "no-path"`` if it finds nothing.
    verbose
        Let OMPL log at its INFO level.

    Returns
    -------
    ViewingPlan
        With ``reachable`` and, when False, ``failure`` and ``reason``.

    Raises
    ------
    SceneError
        A malformed goal, target or start pose (NaN, wrong length), a negative or non-finite
        ``position_uncertainty``, or a goal that overlaps an obstacle.
    PlanningError
        A radius, spacing or time limit that is not a positive finite number; a bad seed;
        ``rotating`` without a target.

    Notes
    -----
    The robot's disc must fit: the free space is eroded by ``r`` with :func:`visplan.shrink`
    (points of the result are at least ``r`` from every wall and obstacle; arcs are approximated
    from inside, so the erosion is at most about 0.3 % of ``r`` too deep), and the placement
    region is that erosion intersected with the shrunk visibility region, minus the target's
    hull grown by ``r`` (the robot must not stand where the target goes). The start's connected
    component of the eroded free space decides ``start-enclosed`` without running a planner.
    Candidates and motions are then checked exactly (:class:`visplan.motion.DiscChecker`).

    Examples
    --------
    >>> wall = [[4, 0], [4.4, 0], [4.4, 4], [4, 4]]
    >>> env = Environment([[0, 0], [10, 0], [10, 6], [0, 6]], [wall])
    >>> plan = plan_viewpoint(env, [[8, 1], [9, 1], [9, 2], [8, 2]], (1, 1, 0),
    ...                       robot_radius=0.2, position_uncertainty=0.1)
    >>> plan.reachable, plan.planner, [round(v, 2) for v in plan.viewpoint]
    (True, 'one-step', [3.93, 4.52, -0.58])
    >>> plan_viewpoint(env, [[8, 1], [9, 1], [9, 2], [8, 2]], (1, 1, 0), robot_radius=0.2,
    ...                position_uncertainty=3.0).failure
    'region-empty'
    """
    t_start = time.perf_counter()
    if not isinstance(env, Environment):
        raise PlanningError(f"env: expected a visplan.Environment, got {type(env).__name__}")
    goal = as_polygon(goal_region, "goal_region")
    start = as_pose(start_pose, "start_pose")
    r = _positive(robot_radius, "robot_radius")
    step = _positive(spacing, "spacing")
    _positive(time_limit, "time_limit")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise PlanningError(f"seed: expected an integer >= 0, got {seed!r:.40}")

    if target is None:
        if rotating:
            raise PlanningError("rotating: only a target moving through the goal can rotate")
        region = complete_visibility(env, goal)
        hull = swept_hull(goal)
        centroid_pt = goal.centroid
    else:
        region = complete_visibility(env, target, goal, rotating=rotating)
        hull = swept_hull(target, goal, rotating=rotating)
        centroid_pt = swept_target(target, goal, rotating=rotating).centroid
    centroid = (float(centroid_pt.x), float(centroid_pt.y))
    t_vis = time.perf_counter()

    shrunk = shrink(region, position_uncertainty)
    eps = float(position_uncertainty)
    fit = shrink(env.free_space, r)
    keep_out = hull.buffer(r * _ARC_FACTOR, quad_segs=QUAD_SEGMENTS)
    placement = as_region(shrunk.intersection(fit).difference(keep_out))
    sx, sy, st = start
    check = DiscChecker(env, r)
    start_free = check.disc_free(sx, sy)
    # A start exactly r from an obstacle may fall just outside the conservative erosion.
    component = _component(fit, sx, sy, 0.01 * r + env.tolerance) if start_free else Polygon()
    reach = as_region(placement.intersection(component)) if not component.is_empty else Polygon()
    t_shrink = time.perf_counter()

    cands = boundary_candidates(reach, step) if not reach.is_empty else np.zeros((0, 2))
    if len(cands):
        order = np.argsort(np.hypot(cands[:, 0] - sx, cands[:, 1] - sy), kind="stable")
        cands = cands[order]
        cands = cands[[check.disc_free(float(x), float(y)) for x, y in cands]]
    cands.setflags(write=False)

    def result(
        failure: str,
        reason: str,
        points: list[tuple[float, float]] | None = None,
        planner: str | None = None,
        t_one: float = 0.0,
        t_motion: float = 0.0,
    ) -> ViewingPlan:
        viewpoint = None
        dist = None
        path: tuple[Pose, ...] = ()
        if points:
            vx, vy = points[-1]
            heading = math.atan2(centroid[1] - vy, centroid[0] - vx)
            path = poses_along(points, st, heading)
            if len(path) == 1:  # already in the region: the motion is a turn in place
                path = (start, (vx, vy, path[0][2]))
            viewpoint = path[-1]
            dist = math.hypot(centroid[0] - vx, centroid[1] - vy)
        return ViewingPlan(
            reachable=not failure,
            failure=failure,
            reason=reason,
            viewpoint=viewpoint,
            distance_to_goal=dist,
            goal_centroid=centroid,
            path=path,
            planner=planner,
            path_length=path_length(points) if points else 0.0,
            start_pose=start,
            robot_radius=r,
            position_uncertainty=eps,
            spacing=step,
            seed=int(seed),
            candidates=cands,
            visibility_region=region,
            shrunk_region=shrunk,
            placement_region=placement,
            reachable_region=reach,
            target_hull=hull,
            timings=PlanTimings(
                visibility_s=t_vis - t_start,
                shrink_s=t_shrink - t_vis,
                one_step_s=t_one,
                motion_s=t_motion,
                total_s=time.perf_counter() - t_start,
            ),
        )

    if not start_free:
        return result(
            "start-not-free",
            f"start not free: a disc of radius {r:g} m at ({sx:g}, {sy:g}) overlaps a wall or "
            "an obstacle",
        )
    if region.is_empty:
        return result("region-empty", "region empty: no placement sees the goal completely")
    if placement.is_empty:
        return result(
            "region-empty",
            f"region empty: nothing of the visibility region ({region.area:.3g} m^2) is left "
            f"after shrinking by {eps:g} m and fitting a disc of {r:g} m",
        )
    if reach.is_empty or not len(cands):
        return result(
            "start-enclosed",
            f"start enclosed: the free space reachable by a disc of {r:g} m from "
            f"({sx:g}, {sy:g}) does not meet the placement region ({placement.area:.3g} m^2)",
        )

    t1 = time.perf_counter()
    if reach.covers(Point(sx, sy)):
        return result("", "", [(sx, sy)], "one-step", time.perf_counter() - t1)
    hit = _first_one_step(check, (sx, sy), cands)
    t_one = time.perf_counter() - t1
    if hit is not None:
        return result("", "", [(sx, sy), hit], "one-step", t_one)
    if not use_ompl:
        return result(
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
    )
    if not motion.found:
        return result(
            "no-path",
            f"no path: no one-step motion to any of {len(cands)} candidates, and {motion.reason}",
            t_one=t_one,
            t_motion=time.perf_counter() - t2,
        )
    points = _improve_end(check, list(motion.points), cands)
    return result("", "", points, "ompl", t_one, time.perf_counter() - t2)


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

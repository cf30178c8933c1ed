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

Phases 1 and 2 live in :mod:`visplan.placement_region`, phase 3's candidates and one-step
search in :mod:`visplan.viewpoint_candidates`; this module runs the phases and builds the plan.

Frames and units: world frame, metres, radians (docs/architecture.md, Conventions).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from shapely.geometry import Point

from visplan.environment import Environment
from visplan.errors import PlanningError, SceneError
from visplan.geometry import as_polygon, as_pose
from visplan.motion import DEFAULT_ITERATIONS, DiscChecker, path_length, plan_motion, poses_along
from visplan.placement_region import _Regions, _regions
from visplan.sensing import SensingModel
from visplan.viewing_plan import FAILURES, PlanTimings, ViewingPlan
from visplan.viewpoint_candidates import (
    _candidates,
    _check_candidate_count,
    _first_one_step,
    _improve_end,
    _positive,
)

__all__ = [
    "FAILURES",
    "PlanTimings",
    "ViewingPlan",
    "plan_viewpoint",
]

Pose = tuple[float, float, float]

#: How a sensing model may shape the viewpoint (see :func:`plan_viewpoint`).
SENSING_RULES = ("required", "fallback")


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

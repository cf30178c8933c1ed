"""Motion of a disc-shaped differential-drive robot: one-step moves and OMPL plans (paper 6.2).

TOMMY is modelled as a disc of radius ``r`` that can turn in place. Its collision geometry is
rotationally symmetric, so whether a pose is free depends only on the position, and a robot
that turns in place can follow any polyline: turn at each waypoint, drive straight to the next.
Geometric planning in the plane (R^2) of a polyline, with the headings filled in afterwards
(:func:`poses_along`), is therefore the exact model of such a robot, not an approximation.

* :class:`DiscChecker` answers the two exact questions: is the disc at ``(x, y)`` inside the
  room and clear of every obstacle, and does the disc stay so while its centre sweeps a straight
  segment (the segment buffered by ``r``, decided exactly by the distance from the segment to the
  walls and obstacles, with shapely's prepared ``dwithin``). Touching is allowed.
* :func:`plan_motion` plans with OMPL when no one-step motion exists: a ``RealVectorStateSpace(2)``
  over the room's bounding box, the disc test as validity checker, a motion-checking step
  (:func:`motion_check_step`) shorter than the thinnest obstacle and the robot's diameter, and
  by default the exact swept-disc test as OMPL's motion validator as well; a seeded RRT-Connect
  towards a set of goal points (a few seeded restarts, the shortest path kept), a time limit,
  path simplification, and then an exact swept-disc check of every segment of the result; a
  path that fails it is rejected and planning is repeated with a finer step.

Frames and units: world frame, metres, radians (docs/architecture.md, Conventions).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import GeometryCollection

from visplan.environment import Environment
from visplan.errors import PlanningError, SceneError
from visplan.geometry import as_point, wrap_angle

__all__ = [
    "DEFAULT_ITERATIONS",
    "MIN_CHECK_STEP",
    "DiscChecker",
    "MotionPlan",
    "motion_check_step",
    "path_length",
    "plan_motion",
    "poses_along",
    "shortcut",
    "thinnest_obstacle",
]

#: The finest motion-checking step used [m]: obstacles thinner than this (slivers) are still
#: caught by the exact final check, which then rejects the path.
MIN_CHECK_STEP = 0.005

#: Rounds of vertex reduction and shortcutting at most.
_SIMPLIFY_ROUNDS = 5

#: State and motion checks one OMPL planning round may make (and as many for simplifying):
#: planning ends by this count, never by the clock.
DEFAULT_ITERATIONS = 20_000


def _radius(value: Any, what: str = "robot_radius") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise PlanningError(f"{what}: expected a number of metres, got {type(value).__name__}")
    r = float(value)
    if not math.isfinite(r) or r <= 0.0:
        raise PlanningError(f"{what}: must be a finite distance > 0 m, got {r}")
    return r


def _planning_point(value: Any, what: str) -> tuple[float, float]:
    try:
        return as_point(value, what)
    except ValueError as exc:
        raise PlanningError(str(exc)) from exc


class DiscChecker:
    """Exact collision tests of a disc robot against a room's walls and obstacles.

    Parameters
    ----------
    env
        The environment.
    radius
        The robot's radius ``r`` [m], > 0.

    Notes
    -----
    A disc at ``c`` lies in free space iff ``c`` lies inside the boundary and its distance to the
    boundary ring and to every obstacle polygon is at least ``r``. A disc swept along the segment
    ``ab`` (the segment buffered by ``r``) stays free iff ``a`` lies inside the boundary and the
    *segment's* distance to the ring and the obstacles is at least ``r``: GEOS computes
    segment-to-segment distances exactly (up to rounding), with no polygonised arcs. Distances
    within ``env.tolerance`` of ``r`` (at most ``r / 2``) count as touching, which is allowed,
    so the disc never passes a point where two obstacles touch (a pinch point,
    :attr:`visplan.environment.Environment.pinch_points`): its centre would have to come within
    ``r`` of both. A query costs about 15 us with the prepared geometry.

    Examples
    --------
    >>> wall = [[1.9, 0], [2.1, 0], [2.1, 2], [1.9, 2]]
    >>> env = Environment([[0, 0], [4, 0], [4, 3], [0, 3]], [wall])
    >>> check = DiscChecker(env, 0.3)
    >>> check.disc_free(1, 1), check.disc_free(1.7, 1)
    (True, False)
    >>> check.segment_free((1, 1), (3, 1)), check.segment_free((1, 2.5), (3, 2.5))
    (False, True)
    """

    def __init__(self, env: Environment, radius: float) -> None:
        if not isinstance(env, Environment):
            raise SceneError(f"env: expected a visplan.Environment, got {type(env).__name__}")
        self.env = env
        self.radius = _radius(radius)
        self._forbidden = GeometryCollection([env.boundary.exterior, *env.obstacles])
        shapely.prepare(self._forbidden)
        self._room = env.boundary
        shapely.prepare(self._room)
        # Touching is allowed up to the tolerance, but never more than half the radius: a disc
        # smaller than the tolerance would otherwise be "touching" everything, even the inside
        # of an obstacle, and slip through a point where two obstacles meet.
        self._reach = self.radius - min(env.tolerance, 0.5 * self.radius)

    # The room covers a point exactly when they intersect (the room is closed): the _xy test
    # takes the coordinates without making a Point, and the point or segment tested against
    # the obstacles is made by the vectorised constructors; half the cost of shapely.Point and
    # LineString in a check that OMPL calls thousands of times a plan.

    def disc_free(self, x: float, y: float) -> bool:
        """Whether the disc at ``(x, y)`` [m] lies in closed free space."""
        return bool(
            shapely.intersects_xy(self._room, x, y)
            and not self._forbidden.dwithin(shapely.points((x, y)), self._reach)
        )

    def segment_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """Whether the disc stays in free space while its centre moves straight from a to b [m]."""
        if a[0] == b[0] and a[1] == b[1]:
            return self.disc_free(a[0], a[1])
        seg = shapely.linestrings(((a[0], a[1]), (b[0], b[1])))
        return bool(
            shapely.intersects_xy(self._room, a[0], a[1])
            and not self._forbidden.dwithin(seg, self._reach)
        )

    def path_free(self, points: Sequence[Sequence[float]]) -> bool:
        """Whether every straight stretch of the polyline ``points`` [m] is :meth:`segment_free`."""
        if len(points) == 1:
            return self.disc_free(points[0][0], points[0][1])
        return all(self.segment_free(points[i], points[i + 1]) for i in range(len(points) - 1))


def thinnest_obstacle(env: Environment) -> float:
    """A lower bound on the thickness of the thinnest obstacle [m] (inf without obstacles).

    The smallest ``shapely.minimum_clearance`` of the merged obstacles: the smallest distance
    from a vertex to an edge it does not belong to, which no straight cut through an obstacle
    can undercut.
    """
    if not env.obstacles:
        return math.inf
    return float(min(shapely.minimum_clearance(o) for o in env.obstacles))


def motion_check_step(env: Environment, robot_radius: float) -> float:
    """The distance [m] between checked states along an OMPL motion.

    ``max(MIN_CHECK_STEP, min(thinnest_obstacle, 2 r) / 2)``: two consecutive checked centres are
    less than half an obstacle's thickness and less than the robot's radius apart, so a motion
    between valid states can never jump over an obstacle (the obstacle would come within ``r``
    of some checked centre). It can still graze a corner between two checks: the exact
    swept-disc check of the final path catches that.
    """
    r = _radius(robot_radius)
    return max(MIN_CHECK_STEP, 0.5 * min(thinnest_obstacle(env), 2.0 * r))


def shortcut(
    points: Sequence[tuple[float, float]], checker: DiscChecker
) -> list[tuple[float, float]]:
    """Greedy exact string pulling: from each kept vertex, jump to the farthest one in view.

    From the current vertex ``p_i`` the next kept vertex is the last ``p_j`` (``j > i``) such
    that the disc sweeps freely from ``p_i`` to ``p_j`` (:meth:`DiscChecker.segment_free`). A
    stretch that is not free is kept as it was, so a free path stays free and never gets
    longer (triangle inequality); it removes the nearly collinear vertices sampling leaves.
    """
    pts = list(points)
    if len(pts) <= 2:
        return pts
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not checker.segment_free(pts[i], pts[j]):
            j -= 1
        out.append(pts[j])
        i = j
    return out


def path_length(points: Sequence[Sequence[float]]) -> float:
    """The length of the polyline through the ``(x, y)`` points [m]."""
    p = np.asarray([(q[0], q[1]) for q in points], dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def poses_along(
    points: Sequence[Sequence[float]], start_theta: float, final_theta: float
) -> tuple[tuple[float, float, float], ...]:
    """The poses of a turn-in-place robot following a polyline.

    Parameters
    ----------
    points
        The waypoints ``(x, y)`` [m], the first being the start.
    start_theta, final_theta
        The heading at the start and the heading to turn to at the end [rad].

    Returns
    -------
    tuple of (x, y, theta)
        The start pose, then one pose per later waypoint with the heading [rad] of the stretch
        that arrives there, except the last, which carries ``final_theta``. To execute: at each
        pose turn towards the next waypoint and drive straight to it; at the end turn to the
        last pose's heading. Repeated waypoints are dropped.

    Examples
    --------
    >>> poses_along([(0, 0), (1, 0), (1, 1)], 0.0, math.pi)
    ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 3.141592653589793))
    """
    pts: list[tuple[float, float]] = []
    for q in points:
        x, y = float(q[0]), float(q[1])
        if not pts or (x, y) != pts[-1]:
            pts.append((x, y))
    if not pts:
        return ()
    poses = [(pts[0][0], pts[0][1], wrap_angle(float(start_theta)))]
    for i in range(1, len(pts)):
        heading = math.atan2(pts[i][1] - pts[i - 1][1], pts[i][0] - pts[i - 1][0])
        poses.append((pts[i][0], pts[i][1], heading))
    last = poses[-1]
    poses[-1] = (last[0], last[1], wrap_angle(float(final_theta)))
    return tuple(poses)


@dataclass(frozen=True)
class MotionPlan:
    """The outcome of :func:`plan_motion`.

    Attributes
    ----------
    found : bool
        Whether a verified collision-free path was found.
    points : tuple of (x, y)
        The simplified path [m] from the start to one of the goal points (empty if not found).
    goal_index : int
        The index in ``goals`` of the goal point reached (-1 if not found).
    reason : str
        Why not found (empty when found).
    attempts : int
        OMPL rounds run, over all restarts (a round that fails the exact check is repeated
        with half the motion-checking step).
    check_step : float
        The motion-checking step of the last round [m].
    planning_time_s, simplify_time_s : float
        Wall time spent in OMPL's solve and in simplification [s] (for reports only: nothing
        depends on them).
    capped : bool
        Whether the wall-clock safety cap (``time_limit``) ended a round before its budget of
        checks did: only then may the result differ from machine to machine.
    """

    found: bool
    points: tuple[tuple[float, float], ...]
    goal_index: int
    reason: str
    attempts: int
    check_step: float
    planning_time_s: float
    simplify_time_s: float
    capped: bool = False

    @property
    def length(self) -> float:
        """The path's length [m]."""
        return path_length(self.points)


def plan_motion(
    env: Environment,
    start: Sequence[float],
    goals: Sequence[Sequence[float]],
    *,
    robot_radius: float,
    seed: int = 0,
    time_limit: float = 5.0,
    max_attempts: int = 3,
    verbose: bool = False,
    checker: DiscChecker | None = None,
    exact_motions: bool = True,
    restarts: int = 3,
    iterations: int = DEFAULT_ITERATIONS,
) -> MotionPlan:
    """Plan a collision-free polyline for a disc robot from ``start`` to any of ``goals``.

    OMPL's RRT-Connect in the plane (see the module notes for why the plane is the right space
    for a disc that turns in place), then shortcutting (``reduceVertices``,
    ``ropeShortcutPath``, ``collapseCloseVertices``; no smoothing, since every vertex is a stop
    and a turn in place) and an exact greedy :func:`shortcut`, then an exact swept-disc check
    of every segment. A path failing that check is rejected and planning is repeated with half
    the step, up to ``max_attempts`` rounds; of ``restarts`` independent runs the shortest
    verified path is kept.

    Parameters
    ----------
    env
        The environment.
    start
        ``(x, y)`` of the robot's centre [m]; a further heading component is ignored.
    goals
        Goal points ``(x, y)`` [m]; the path may end at any of them (those where the disc does
        not fit are dropped). OMPL samples them in the given order.
    robot_radius
        The disc's radius [m], > 0.
    seed
        Seeds OMPL's random number generator (``ompl.util.RNG.setSeed``, reseeded before each
        run): the same seed gives the same path on any machine.
    time_limit
        Wall-clock safety cap of a round [s], > 0: a round ends by ``iterations`` first; if the
        cap fires instead, :attr:`MotionPlan.capped` says so.
    max_attempts
        Planning rounds at most (>= 1).
    verbose
        Let OMPL log at its INFO level (default: warnings only).
    checker
        A :class:`DiscChecker` for ``env`` and ``robot_radius`` to reuse (optional).
    exact_motions
        True (default): OMPL checks every motion with the exact swept-disc test (a Python
        ``MotionValidator``), so planner and simplifier never accept a grazing motion and a
        motion costs one test. False: OMPL's discrete checker at :func:`motion_check_step`
        (the classical set-up; the final exact check may then reject paths and force a retry).
    restarts
        Independent RRT-Connect runs (seeds derived from ``seed``); the shortest verified path
        is returned. Planning stops early when a run finds nothing within its budget.
    iterations
        The deterministic budget of a round: state and motion checks the planner may make
        (and as many again for simplifying its path), >= 1. Planning ends by counting, not by
        the clock, so the same seed gives the same path under any load.

    Returns
    -------
    MotionPlan
        ``found`` False with a ``reason`` when the start is not free, no goal is free, or no path
        was found within the time limit; never a path that fails the exact check.

    Raises
    ------
    PlanningError
        A malformed start, goal, radius, seed or time limit.
    """
    r = _radius(robot_radius)
    if not isinstance(env, Environment):
        raise SceneError(f"env: expected a visplan.Environment, got {type(env).__name__}")
    if isinstance(start, (str, bytes)) or not isinstance(start, (Sequence, np.ndarray)):
        raise PlanningError(f"start: expected [x, y], got {type(start).__name__}")
    sx, sy = _planning_point(tuple(start)[:2], "start")
    goal_pts = [_planning_point(tuple(g)[:2], f"goals[{i}]") for i, g in enumerate(goals)]
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise PlanningError(f"seed: expected an integer >= 0, got {seed!r:.40}")
    if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)):
        raise PlanningError(f"time_limit: expected seconds, got {type(time_limit).__name__}")
    if not (math.isfinite(time_limit) and time_limit > 0.0):
        raise PlanningError(f"time_limit: must be a finite number of seconds > 0, got {time_limit}")
    for name, value in (
        ("max_attempts", max_attempts),
        ("restarts", restarts),
        ("iterations", iterations),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise PlanningError(f"{name}: expected an integer >= 1, got {value!r:.40}")
    check = checker if checker is not None else DiscChecker(env, r)
    if check.env is not env or check.radius != r:
        raise PlanningError("checker: built for another environment or radius")
    step = motion_check_step(env, r)
    if not check.disc_free(sx, sy):
        return MotionPlan(False, (), -1, "start not free", 0, step, 0.0, 0.0)
    usable = [i for i, (x, y) in enumerate(goal_pts) if check.disc_free(x, y)]
    if not usable:
        return MotionPlan(False, (), -1, "no goal point where the robot fits", 0, step, 0.0, 0.0)
    # Each restart is an independent RRT-Connect run with its own seed derived from ``seed``;
    # the shortest verified path wins (RRT-Connect stops at its first solution, far from
    # optimal: a few restarts shorten paths markedly at little cost).
    seeds = [int(v) for v in np.random.SeedSequence(int(seed)).generate_state(restarts)]
    goal_list = [goal_pts[i] for i in usable]
    best: tuple[float, list[tuple[float, float]], int] | None = None
    t_plan = t_simp = 0.0
    rounds = 0
    reason = ""
    capped = False
    for run_seed in seeds:
        for _ in range(max_attempts):
            rounds += 1
            budget = _Budget(iterations, time_limit)
            found, pts, dt_plan, dt_simp, reason = _solve(
                env, check, (sx, sy), goal_list, step, run_seed, budget, verbose, exact_motions
            )
            capped = capped or budget.capped
            t_plan += dt_plan
            t_simp += dt_simp
            if not found:
                break
            end = pts[-1]
            k = min(usable, key=lambda i: math.dist(goal_pts[i], end))
            pts[0], pts[-1] = (sx, sy), goal_pts[k]  # exact end points, not OMPL's copies
            pts = shortcut(pts, check)
            if check.path_free(pts):
                if best is None or path_length(pts) < best[0]:
                    best = (path_length(pts), pts, k)
                break
            reason = "every planned path failed the exact swept-disc check"
            step = max(0.5 * step, 0.5 * MIN_CHECK_STEP)
        if not found and best is None:
            break  # a run that found nothing in time: more runs would only burn time
    if best is None:
        return MotionPlan(False, (), -1, reason, rounds, step, t_plan, t_simp, capped)
    return MotionPlan(True, tuple(best[1]), best[2], "", rounds, step, t_plan, t_simp, capped)


class _Budget:
    """Counts the checks of one planning round; over when ``checks`` are spent, or (a safety
    cap, reported) when ``wall_s`` seconds have passed."""

    def __init__(self, checks: int, wall_s: float) -> None:
        self.left = int(checks)
        self.simplify_left = int(checks)
        self.deadline = time.perf_counter() + float(wall_s)
        self.wall_s = float(wall_s)
        self.capped = False

    def spend(self) -> None:
        self.left -= 1

    def over(self) -> bool:
        if self.left <= 0:
            return True
        if time.perf_counter() > self.deadline:
            self.capped = True
            return True
        return False

    def simplify(self) -> bool:
        """One check of the simplifier; False once its share is spent (or the cap fired)."""
        self.simplify_left -= 1
        if self.simplify_left < 0:
            return False
        if time.perf_counter() > self.deadline:
            self.capped = True
            return False
        return True


def _solve(
    env: Environment,
    check: DiscChecker,
    start: tuple[float, float],
    goals: list[tuple[float, float]],
    step: float,
    seed: int,
    budget: _Budget,
    verbose: bool,
    exact_motions: bool,
) -> tuple[bool, list[tuple[float, float]], float, float, str]:
    """One OMPL round. OMPL objects live only in this frame (nanobind warns about leaks else)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    # OMPL reseeds its seed generator but logs an error when RNGs already exist: silence it.
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed or 1)  # OMPL ignores 0
    ou.setLogLevel(ou.LogLevel.LOG_INFO if verbose else ou.LogLevel.LOG_WARN)
    space = ob.RealVectorStateSpace(2)
    x0, y0, x1, y1 = env.bounds
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, x0)
    bounds.setHigh(0, x1)
    bounds.setLow(1, y0)
    bounds.setHigh(1, y1)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    phase = {"simplifying": False}

    def valid(s: Any) -> bool:
        # Every check counts against the budget; once the planner is done, the simplifier's
        # share is spent by refusing what it has not checked (its path stays valid).
        if phase["simplifying"]:
            if not budget.simplify():
                return False
        else:
            budget.spend()
        return check.disc_free(s[0], s[1])

    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(min(1.0, step / space.getMaximumExtent()))
    if exact_motions:

        class _SweptDisc(ob.MotionValidator):
            def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802 (OMPL API)
                if phase["simplifying"]:
                    if not budget.simplify():
                        return False
                else:
                    budget.spend()
                return check.segment_free((s1[0], s1[1]), (s2[0], s2[1]))

        validator = _SweptDisc(si)
        si.setMotionValidator(validator)
    si.setup()

    def state(x: float, y: float) -> Any:
        s = space.allocState()
        s[0] = x
        s[1] = y
        return s

    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(state(*start))
    goal = ob.GoalStates(si)
    for g in goals:
        goal.addState(state(*g))
    pdef.setGoal(goal)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    try:
        planner.solve(ob.PlannerTerminationCondition(budget.over))
    except RuntimeError as exc:  # OMPL reports a malformed problem as a C++ exception
        return False, [], time.perf_counter() - t0, 0.0, f"OMPL failed: {exc}"
    t_plan = time.perf_counter() - t0
    if not pdef.hasExactSolution():
        why = (
            f"the wall-clock safety cap of {budget.wall_s:g} s"
            if budget.capped
            else "its budget of checks"
        )
        return False, [], t_plan, 0.0, f"OMPL found no path within {why}"
    path = pdef.getSolutionPath()
    phase["simplifying"] = True
    t1 = time.perf_counter()
    # Shortcuts only, no B-spline smoothing: every vertex is a stop and a turn in place.
    simplifier = og.PathSimplifier(si)
    for _ in range(_SIMPLIFY_ROUNDS):
        changed = simplifier.reduceVertices(path)
        changed = simplifier.ropeShortcutPath(path) or changed
        if not changed:
            break
    simplifier.collapseCloseVertices(path)
    t_simp = time.perf_counter() - t1
    pts = [
        (float(path.getState(i)[0]), float(path.getState(i)[1]))
        for i in range(path.getStateCount())
    ]
    return True, pts, t_plan, t_simp, ""

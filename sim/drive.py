"""TOMMY's drives: follow a planned path on odometry; a bump stops, backs off and replans.

Every drive of TOMMY's but the last guarded move is meant to touch nothing. When the bumper
fires anyway (furniture the path grazed because the odometry drifted, a person walking by),
:class:`DriveTo` stops, reverses a little, and plans again *on the map* from where the odometry
says it is (:func:`visplan.motion.plan_motion`, a deterministic budget), up to
``max_replans`` times. It perceives only through its odometry and bumper and knows only the map.

:func:`drive_timeout` is the one rule for how much simulated time a drive may take.

Frames and units: world frame, metres, radians, simulated seconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence as Seq
from dataclasses import dataclass

from shapely.geometry import Point, Polygon

from sim.behaviour import Behaviour, Sequence, Status
from sim.follow_path import FollowPath
from sim.guards import StopOnBump
from sim.motion import RotateTo, Translate
from sim.robots import Robot
from visplan.environment import Environment
from visplan.motion import DEFAULT_ITERATIONS, DiscChecker, path_length, plan_motion

__all__ = ["BumpMap", "DriveSettings", "DriveTo", "drive_timeout"]


@dataclass(frozen=True)
class DriveSettings:
    """How TOMMY drives.

    Attributes
    ----------
    speed : float
        Top speed along a path [m/s].
    turn_rate : float
        Turn rate in place [rad/s].
    tolerance : float
        Arrival at a path's end, by odometry [m].
    backoff : float
        Distance reversed after an unexpected bump [m].
    max_replans : int
        Plans made again after bumps before the drive gives up.
    iterations : int
        OMPL's deterministic budget of checks for one replan.
    time_cap : float
        OMPL's wall-clock safety cap for one replan [s] (reported when it fires).
    seed : int
        Seed of the replans.
    """

    speed: float = 0.3
    turn_rate: float = 1.0
    tolerance: float = 0.01
    backoff: float = 0.15
    max_replans: int = 3
    iterations: int = DEFAULT_ITERATIONS
    time_cap: float = 5.0
    seed: int = 0


def drive_timeout(length: float, turns: float, settings: DriveSettings) -> float:
    """Simulated time allowed for a drive of ``length`` [m] with ``turns`` [rad] of turning in
    place [s]: three times what the speeds need, plus half a minute to settle."""
    return 30.0 + 3.0 * length / settings.speed + 3.0 * turns / settings.turn_rate


class BumpMap:
    """The map, and what the bumper taught: an obstacle where each unexpected bump happened.

    The map does not know what is not on it (a decoy, a bag, a chair moved): a replan on the map
    alone would lead into it again. After a bump, a disc of ``size`` [m] radius is put just
    ahead of the robot's believed front (where a forward drive touches things), clipped to the
    room, and replans keep clear of it.
    """

    def __init__(self, env: Environment, size: float = 0.25) -> None:
        self.base = env
        self.size = float(size)
        self.learned: list[Polygon] = []
        self.env = env

    def add_bump(self, pose: tuple[float, float, float], radius: float) -> None:
        x, y, th = pose
        d = radius + self.size
        disc = Point(x + d * math.cos(th), y + d * math.sin(th)).buffer(self.size, quad_segs=8)
        disc = disc.intersection(self.base.boundary)
        if disc.is_empty or disc.area < 1e-4 or disc.geom_type != "Polygon":
            return
        try:
            env = self.base.with_obstacles([*self.learned, disc])
        except ValueError:  # it overlaps the map's own obstacles badly: keep the map as it is
            return
        self.learned.append(disc)
        self.env = env


class DriveTo(Behaviour):
    """Drive ``path`` (turn, follow, turn to ``heading``), recovering from bumps.

    Parameters
    ----------
    robot : Robot
    env : Environment
        The map the replans are made on (with what the bumps taught, :class:`BumpMap`).
    path : sequence of (x, y)
        Waypoints [m], starting at (or near) the robot.
    heading : float or None
        Final heading [rad]; None: keep the last stretch's.
    radius : float
        The disc the replans keep clear [m].
    settings : DriveSettings
    label : str
        Name of the drive in the log (``drive``, ``approach``).

    Attributes
    ----------
    bumps : list of (float, (x, y, theta))
        When the bumper fired, and where the odometry said the robot was.
    replans : int
    capped : bool
        A replan's wall-clock safety cap fired.
    """

    name = "drive"

    def __init__(
        self,
        robot: Robot,
        env: Environment,
        path: Seq[Seq[float]],
        heading: float | None,
        *,
        radius: float,
        settings: DriveSettings | None = None,
        label: str = "drive",
    ) -> None:
        super().__init__(robot)
        self.map = BumpMap(env)
        self.path = [(float(p[0]), float(p[1])) for p in path]
        self.heading = heading
        self.radius = float(radius)
        self.settings = settings or DriveSettings()
        self.label = label
        self.bumps: list[tuple[float, tuple[float, float, float]]] = []
        self.replans = 0
        self.capped = False
        self._child: Behaviour | None = None
        self._backing = False

    @property
    def _robot(self) -> Robot:
        assert self.robot is not None
        return self.robot

    def _leg(self, points: list[tuple[float, float]]) -> Behaviour:
        """Turn to the first stretch, follow, turn to the final heading; stops on a bump."""
        r = self._robot
        s = self.settings
        steps: list[Behaviour] = []
        x, y, _ = r.odometry.pose
        pts = [p for p in points if math.dist(p, (x, y)) > 1e-6] or [points[-1]]
        first = math.atan2(pts[0][1] - y, pts[0][0] - x)
        if math.dist(pts[0], (x, y)) > s.tolerance:
            steps.append(RotateTo(r, first, rate=s.turn_rate))
            steps.append(FollowPath(r, pts, speed=s.speed, tolerance=s.tolerance))
        if self.heading is not None:
            steps.append(RotateTo(r, self.heading, rate=s.turn_rate))
        return StopOnBump(r, Sequence(*steps, robot=r))

    def on_start(self, now: float) -> None:
        self._child = self._leg(self.path)

    def on_tick(self, now: float) -> Status:
        assert self._child is not None
        status = self._child.tick(now)
        if status is Status.RUNNING:
            return status
        r = self._robot
        if self._backing:
            self._backing = False
            return self._replan(now)
        if status is Status.SUCCEEDED:
            return Status.SUCCEEDED
        if isinstance(self._child, StopOnBump) and self._child.bumped:
            pose = r.odometry.pose
            self.bumps.append((now, pose))
            self.map.add_bump(pose, self.radius)
            r.log(f"{self.label}-bumped", at=[round(v, 3) for v in pose])
            if self.replans >= self.settings.max_replans:
                self.reason = (
                    f"bumped {len(self.bumps)} times; gave up after {self.replans} replans"
                )
                return Status.FAILED
            # Reverse a little (not guarded: backing away from what was hit), then replan.
            self._backing = True
            self._child = Translate(r, -self.settings.backoff, speed=0.15)
            return Status.RUNNING
        self.reason = self._child.reason
        return status

    def _replan(self, now: float) -> Status:
        r = self._robot
        s = self.settings
        self.replans += 1
        x, y, _ = r.odometry.pose
        goal = self.path[-1]
        env = self.map.env
        check = DiscChecker(env, self.radius)
        origin = (x, y)
        head: list[tuple[float, float]] = []
        if not check.disc_free(x, y):
            # Still touching after backing off: step to the nearest free point a smaller disc
            # can reach straight (the robot's own disc overlaps the obstacle now).
            tight = DiscChecker(env, 0.8 * self.radius)
            ring = [
                (x + d * math.cos(a), y + d * math.sin(a))
                for d in (0.05, 0.1, 0.15, 0.2, 0.3)
                for a in [2.0 * math.pi * k / 16 for k in range(16)]
            ]
            clear = [q for q in ring if check.disc_free(*q) and tight.segment_free((x, y), q)]
            if not clear:
                self.reason = "bumped, and no free point to step to"
                return Status.FAILED
            origin = clear[0]
            head = [origin]
        if check.segment_free(origin, goal):
            pts = [*head, goal]
        else:
            plan = plan_motion(
                env,
                origin,
                [goal],
                robot_radius=self.radius,
                seed=s.seed + self.replans,
                time_limit=s.time_cap,
                iterations=s.iterations,
                checker=check,
            )
            self.capped = self.capped or plan.capped
            if not plan.found:
                self.reason = f"replan after a bump failed: {plan.reason}"
                return Status.FAILED
            pts = [*head, *plan.points[1:]]
        r.log(f"{self.label}-replanned", length=round(path_length([(x, y), *pts]), 3))
        self._child = self._leg(pts)
        return Status.RUNNING

    def halt(self) -> None:
        if self._child is not None:
            self._child.halt()
        super().halt()

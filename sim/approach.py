"""After the match: TOMMY goes to LILY and bumps her (paper 6.4: "a guarded move").

Where she is comes from the vision loop (the footprint rule's floor position, or with the
paper's rule the bearing and the planned distance), which way she faces from the map (she
came in through the door nearest the goal). Her bumper is on her body and her wheels stand out
of it at her sides, so TOMMY meets her from the front: when it stands within
:attr:`ApproachSettings.front_cone` of her front and the straight line to her is free on the
map, the guarded move goes straight (the paper's case); otherwise it first drives
(:class:`sim.drive.DriveTo`: one straight move or an OMPL path, planned on the map with her
footprint added as an obstacle) to a free point in front of her and turns to face her.

A bump counts as LILY's only where she should be touched: the odometry puts TOMMY's centre
within ``contact_tolerance`` of touching her estimated footprint. Any other bump (a chair the
path grazed, a person) backs off and replans, up to ``drive.max_replans`` times. The behaviour
perceives only through odometry, bumper and the map.

Frames and units: world frame, metres, radians, simulated seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shapely.geometry import Point

from sim.behaviour import Behaviour, Status
from sim.drive import BumpMap, DriveSettings, DriveTo
from sim.motion import GuardedMove, RotateTo, Translate
from sim.robots import Robot
from visplan.environment import Environment
from visplan.geometry import wrap_angle
from visplan.motion import DiscChecker, plan_motion

__all__ = ["ApproachLily", "ApproachSettings"]


@dataclass(frozen=True)
class ApproachSettings:
    """The approach's numbers, with their units.

    Attributes
    ----------
    stand_off : float
        Distance from LILY's estimated centre to the end of the approach path [m].
    front_cone : float
        TOMMY meets her within this angle of her front [rad].
    goal_distances : tuple of float
        Distances from her centre of the points the approach path may end at [m], tried in
        order (the closest, ``contact + close_gap``, is added).
    goal_angles : tuple of float
        Angles off her front of those points [rad], tried in order.
    close_gap : float
        Free distance left at the closest end point [m].
    padding : tuple of float
        Extra clearance tried, in order, for the approach path [m]: a path followed on
        odometry strays by a few centimetres, so some room is left when there is some.
    footprint_margin : float
        LILY's footprint is kept clear by this much on the approach path [m].
    overshoot : float
        The guarded move may go this far past where contact is expected [m].
    contact_tolerance : float
        A bump counts as LILY's when TOMMY's centre, by odometry, is within this of where it
        touches her estimated footprint [m].
    guarded_speed : float
        Speed of the guarded move [m/s].
    drive : DriveSettings
    """

    stand_off: float = 0.8
    front_cone: float = math.radians(45.0)
    goal_distances: tuple[float, ...] = (0.8, 0.7, 0.6)
    goal_angles: tuple[float, ...] = tuple(
        math.radians(a) for a in (0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0)
    )
    close_gap: float = 0.08
    padding: tuple[float, ...] = (0.05, 0.0)
    footprint_margin: float = 0.05
    overshoot: float = 0.6
    contact_tolerance: float = 0.3
    guarded_speed: float = 0.3
    drive: DriveSettings = field(default_factory=DriveSettings)


class ApproachLily(Behaviour):
    """Drive to LILY and make the guarded move (module docstring).

    Parameters
    ----------
    robot : Robot
        TOMMY.
    env : Environment
        The map.
    lily : (x, y)
        Where the vision loop put her [m].
    front : float
        The direction she faces [rad] (from the map).
    radius : float
        TOMMY's disc [m] (wheels included).
    lily_radius : float
        Her footprint's radius [m].
    settings : ApproachSettings

    Attributes
    ----------
    bumped_lily : bool
        The guarded move ended on a bump where she should be.
    bumps : int
        Unexpected bumps on the way.
    """

    name = "approach"

    def __init__(
        self,
        robot: Robot,
        env: Environment,
        lily: tuple[float, float],
        front: float,
        *,
        radius: float,
        lily_radius: float,
        settings: ApproachSettings | None = None,
    ) -> None:
        super().__init__(robot)
        self.env = env
        self.lily = (float(lily[0]), float(lily[1]))
        self.front = float(front)
        self.radius = float(radius)
        self.lily_radius = float(lily_radius)
        self.settings = settings or ApproachSettings()
        self.contact = self.radius + self.lily_radius
        self.bumped_lily = False
        self.bumps = 0
        self.replans = 0
        self._child: Behaviour | None = None
        self._state = ""
        self._map = BumpMap(self._map_with_lily())

    @property
    def _robot(self) -> Robot:
        assert self.robot is not None
        return self.robot

    @property
    def _with_lily(self) -> Environment:
        """The map with her footprint and what the bumps taught."""
        return self._map.env

    def _map_with_lily(self) -> Environment:
        """The map with her footprint (and a margin) as one more obstacle, if it fits in."""
        disc = Point(self.lily).buffer(
            self.lily_radius + self.settings.footprint_margin, quad_segs=8
        )
        if not self.env.boundary.contains(disc):
            return self.env
        try:
            return self.env.with_obstacles([disc])
        except ValueError:  # she overlaps an obstacle on the map: plan without her
            return self.env

    # -- the states --

    def on_start(self, now: float) -> None:
        self._plan(now)

    def _plan(self, now: float) -> None:
        r = self._robot
        x, y, _ = r.odometry.pose
        ex, ey = self.lily
        off_front = abs(wrap_angle(math.atan2(y - ey, x - ex) - self.front))
        toward = math.atan2(ey - y, ex - x)
        stop = (
            ex - self.settings.stand_off * math.cos(toward),
            ey - self.settings.stand_off * math.sin(toward),
        )
        straight = off_front <= self.settings.front_cone and DiscChecker(
            self._with_lily, self.radius
        ).segment_free((x, y), stop)
        if straight:
            r.log("approach-straight", lily=[round(ex, 3), round(ey, 3)])
            self._face(now)
            return
        pts = self._path((x, y))
        if pts is None:
            self._state = "failed"
            self.reason = "no free way to a point in front of LILY"
            return
        end = pts[-1]
        r.log("approach-path", waypoints=len(pts), to=[round(end[0], 3), round(end[1], 3)])
        self._state = "drive"
        self._child = DriveTo(
            r,
            self._with_lily,
            pts,
            math.atan2(ey - end[1], ex - end[0]),
            radius=self.radius,
            settings=self.settings.drive,
            label="approach",
        )

    def _path(self, start: tuple[float, float]) -> list[tuple[float, float]] | None:
        """A free polyline from ``start`` to a point in front of her, or None."""
        s = self.settings
        ex, ey = self.lily
        tight = DiscChecker(self._with_lily, self.radius)
        for pad in s.padding:
            check = DiscChecker(self._with_lily, self.radius + pad)
            if not tight.disc_free(*start):
                return None
            goals = [
                (ex + d * math.cos(self.front + a), ey + d * math.sin(self.front + a))
                for d in (*s.goal_distances, self.contact + s.close_gap)
                for a in s.goal_angles
            ]
            goals = [g for g in goals if check.disc_free(*g)]
            if not goals:
                continue
            direct = next((g for g in goals if check.segment_free(start, g)), None)
            if direct is not None:
                return [start, direct]
            if not check.disc_free(*start):
                continue
            motion = plan_motion(
                self._with_lily,
                start,
                goals,
                robot_radius=self.radius + pad,
                seed=s.drive.seed,
                time_limit=s.drive.time_cap,
                iterations=s.drive.iterations,
                checker=check,
            )
            if motion.found:
                return [(float(a), float(b)) for a, b in motion.points]
        return None

    def _face(self, now: float) -> None:
        r = self._robot
        x, y, _ = r.odometry.pose
        self._state = "face"
        self._child = RotateTo(r, math.atan2(self.lily[1] - y, self.lily[0] - x))

    def _guard(self, now: float) -> None:
        r = self._robot
        x, y, _ = r.odometry.pose
        reach = math.dist((x, y), self.lily) - self.contact
        self._state = "guard"
        r.log("guarded-move", max_distance=round(max(reach, 0.0) + self.settings.overshoot, 3))
        self._child = GuardedMove(
            r, max(reach, 0.0) + self.settings.overshoot, speed=self.settings.guarded_speed
        )

    def on_tick(self, now: float) -> Status:
        if self._state == "failed":
            return Status.FAILED
        assert self._child is not None
        status = self._child.tick(now)
        if status is Status.RUNNING:
            return status
        r = self._robot
        if self._state == "drive":
            if status is not Status.SUCCEEDED:
                self.reason = f"approach: {self._child.reason}"
                return Status.FAILED
            self._face(now)
            return Status.RUNNING
        if self._state == "face":
            self._guard(now)
            return Status.RUNNING
        if self._state == "backoff":
            self._plan(now)
            return Status.FAILED if self._state == "failed" else Status.RUNNING
        # The guarded move ended.
        x, y, _ = r.odometry.pose
        gap = math.dist((x, y), self.lily) - self.contact
        if status is Status.SUCCEEDED:  # bumped
            if gap <= self.settings.contact_tolerance:
                self.bumped_lily = True
                r.log("guarded-move-ended", reason="bumped", gap=round(gap, 3))
                return Status.SUCCEEDED
            self.bumps += 1
            self._map.add_bump(r.odometry.pose, self.radius)
            r.log("unexpected-bump", gap=round(gap, 3))
            if self.replans >= self.settings.drive.max_replans:
                self.reason = f"bumped something {gap:.2f} m short of LILY, {self.bumps} times"
                return Status.FAILED
            self.replans += 1
            self._state = "backoff"
            self._child = Translate(r, -self.settings.drive.backoff, speed=0.15)
            return Status.RUNNING
        r.log("guarded-move-ended", reason=self._child.reason)
        self.reason = "the guarded move met nothing where LILY was seen"
        return Status.FAILED

    def halt(self) -> None:
        if self._child is not None:
            self._child.halt()
        super().halt()

"""Path following: pure pursuit along a polyline of waypoints, on odometry (paper 6.3).

:class:`FollowPath` drives a robot along a planned path (the waypoints of a one-step move or
an OMPL plan, world frame [m]): pure pursuit with a look-ahead point; at sharp corners it drives
into the corner and turns on the spot instead of cutting it (a planned path hugs obstacles
there); it turns in place first when the path starts far off the heading; optionally it turns
to a final heading. Like every primitive of :mod:`sim.motion` it ends stopped and settled.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence as Seq
from typing import TYPE_CHECKING

from shapely.geometry import LineString, Point

from sim.behaviour import Status
from sim.motion import Rotate, _profile, _Settling
from visplan.errors import PlanningError
from visplan.geometry import wrap_angle

if TYPE_CHECKING:
    from sim.robots import Robot

__all__ = ["FollowPath"]


class FollowPath(_Settling):
    """Pure pursuit along waypoints, on odometry.

    Parameters
    ----------
    robot : Robot
    waypoints : sequence of (x, y) or (x, y, theta)
        The path in the world frame [m], starting from (or near) the robot; headings of
        intermediate waypoints are ignored.
    speed : float
        Top speed [m/s].
    lookahead : float
        Pure-pursuit look-ahead distance [m].
    tolerance : float
        Success when the odometry is this close to the last waypoint [m].
    final_heading : float, optional
        Turn in place to this world heading [rad] at the end (by default, the third component
        of the last waypoint if it has one).
    turn_in_place : float
        Turn on the spot first when the look-ahead point lies more than this far off the
        heading [rad].
    corner : float
        Waypoints where the path turns by more than this [rad] are *corners*: the look-ahead
        point never passes the next corner, so the robot drives into it (slowing down), turns
        on the spot, and goes on; it does not cut it (planned paths hug obstacles there).
    simplify : float
        The polyline is first simplified (Douglas-Peucker) within this distance [m], so that
        the jitter of a sampled plan does not make a corner of every waypoint; 0 keeps it.
    """

    name = "follow-path"

    def __init__(
        self,
        robot: Robot,
        waypoints: Seq[Seq[float]],
        *,
        speed: float = 0.3,
        lookahead: float = 0.3,
        tolerance: float = 0.02,
        final_heading: float | None = None,
        turn_in_place: float = math.radians(45.0),
        corner: float = math.radians(25.0),
        simplify: float = 0.01,
        accel: float = 0.5,
    ) -> None:
        super().__init__(robot)
        pts = [(float(w[0]), float(w[1])) for w in waypoints]
        if not pts or not all(math.isfinite(c) for q in pts for c in q):
            raise PlanningError("FollowPath: need at least one finite waypoint")
        if final_heading is None and len(waypoints[-1]) >= 3:
            final_heading = float(waypoints[-1][2])
        self.waypoints = pts
        self.speed = float(speed)
        self.lookahead = float(lookahead)
        self.tolerance = float(tolerance)
        self.final_heading = final_heading
        self.turn_in_place = float(turn_in_place)
        self.accel = float(accel)
        self.corner = float(corner)
        self.simplify = float(simplify)
        self._path: list[tuple[float, float]] = []
        self._cum: list[float] = []
        self._corners: list[float] = []
        self._ci = 0
        self._s = 0.0
        self._turn: Rotate | None = None
        self._spinning = False
        self._driving_since: float | None = None

    def on_start(self, now: float) -> None:
        x, y, _ = self._robot.odometry.pose
        path = [(x, y)]
        for q in self.waypoints:
            if math.hypot(q[0] - path[-1][0], q[1] - path[-1][1]) > 1e-6:
                path.append(q)
        if len(path) > 2 and self.simplify > 0:
            line = LineString(path).simplify(self.simplify, preserve_topology=False)
            path = [(float(a), float(b)) for a, b in line.coords]
        self._path = path
        self._cum = [0.0]
        for a, b in itertools.pairwise(path):
            self._cum.append(self._cum[-1] + math.hypot(b[0] - a[0], b[1] - a[1]))
        self._s = 0.0
        # Corners are found on a coarser simplification (within 3 cm), so that a few cm of
        # jitter in a sampled plan do not make corners; they are placed on the path followed.
        self._corners = []
        line = LineString(path) if len(path) > 1 else None
        coarse = path
        if line is not None and len(path) > 2:
            coarse = [(float(a), float(b)) for a, b in line.simplify(0.03).coords]
        for i in range(1, len(coarse) - 1):
            (ax, ay), (bx, by), (cx, cy) = coarse[i - 1], coarse[i], coarse[i + 1]
            turn = wrap_angle(math.atan2(cy - by, cx - bx) - math.atan2(by - ay, bx - ax))
            if abs(turn) > self.corner:
                assert line is not None
                self._corners.append(float(line.project(Point(bx, by))))
        self._corners.sort()
        self._corners.append(self._cum[-1])
        self._ci = 0

    @property
    def length(self) -> float:
        """Length of the polyline followed [m] (after the first tick)."""
        return self._cum[-1] if self._cum else 0.0

    def _point_at(self, s: float) -> tuple[float, float]:
        """The path's point at arc length ``s`` [m] (clamped to the path)."""
        n = len(self._path)
        if n < 2:
            return self._path[-1]
        s = min(max(s, 0.0), self._cum[-1])
        # The first stretch that reaches s (the last one if none does): arc lengths ascend.
        i = bisect.bisect_left(self._cum, s, 1, n - 1)
        seg = self._cum[i] - self._cum[i - 1]
        t = 0.0 if seg <= 0 else (s - self._cum[i - 1]) / seg
        (ax, ay), (bx, by) = self._path[i - 1], self._path[i]
        return ax + t * (bx - ax), ay + t * (by - ay)

    def _project(self, x: float, y: float) -> float:
        """Arc length of the closest path point, searched ahead of the last one (monotone)."""
        best_s, best_d = self._s, math.inf
        window = self._s + 1.0 + self.lookahead
        cum, path = self._cum, self._path
        # Stretches that end behind the last point are skipped: they are a prefix.
        for i in range(bisect.bisect_left(cum, self._s - 1e-9, 1), len(path)):
            if cum[i - 1] > window:
                break
            (ax, ay), (bx, by) = path[i - 1], path[i]
            dx, dy = bx - ax, by - ay
            seg2 = dx * dx + dy * dy
            t = 0.0 if seg2 <= 0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / seg2))
            d = math.hypot(ax + t * dx - x, ay + t * dy - y)
            s = cum[i - 1] + t * math.sqrt(seg2)
            if d < best_d and s >= self._s - 1e-9:
                best_s, best_d = s, d
        return best_s

    def on_tick(self, now: float) -> Status:
        if self._turn is not None:
            status = self._turn.tick(now)
            if status is not Status.RUNNING:
                self.reason = self._turn.reason
            return status
        if self.settling:
            status = self._settle(now)
            if status is Status.SUCCEEDED and self.final_heading is not None:
                theta = self._robot.odometry.pose[2]
                self._turn = Rotate(self._robot, wrap_angle(self.final_heading - theta))
                return Status.RUNNING
            return status
        x, y, th = self._robot.odometry.pose
        gx, gy = self._path[-1]
        to_goal = math.hypot(gx - x, gy - y)
        limit = self._corners[self._ci]
        self._s = min(self._project(x, y), limit)
        if self._ci < len(self._corners) - 1:
            kx, ky = self._point_at(limit)
            if math.hypot(kx - x, ky - y) <= max(self.tolerance, 0.03):
                self._ci += 1  # corner reached: turn on the spot, go on along the next stretch
                self._s = limit
                self._spinning = True
                limit = self._corners[self._ci]
        kx, ky = self._point_at(limit)
        remaining = max(limit - self._s, math.hypot(kx - x, ky - y))
        behind = abs(wrap_angle(math.atan2(gy - y, gx - x) - th)) > math.pi / 2
        at_end = self._ci == len(self._corners) - 1 and self._s >= self._cum[-1] - 1e-9
        if to_goal <= self.tolerance or (at_end and behind and to_goal < 0.1):
            self._begin_settle(now)
            return Status.RUNNING
        tx, ty = self._point_at(min(self._s + self.lookahead, limit))
        if math.hypot(tx - x, ty - y) < 1e-6:
            tx, ty = kx, ky
        alpha = wrap_angle(math.atan2(ty - y, tx - x) - th)
        # Hysteresis: once turning on the spot, turn until aligned (within 3 degrees).
        aligned = math.radians(3.0) if self._spinning else self.turn_in_place
        if abs(alpha) > aligned:
            self._spinning = True
            w = max(0.1, min(1.0, 2.0 * abs(alpha)))
            self._robot.command(0.0, math.copysign(w, alpha))
            return Status.RUNNING
        if self._spinning or self._driving_since is None:
            self._spinning = False
            self._driving_since = now
        ld = max(math.hypot(tx - x, ty - y), 1e-3)
        v = _profile(remaining, now - self._driving_since, self.speed, self.accel, 0.03)
        self._robot.command(v, v * 2.0 * math.sin(alpha) / ld)
        return Status.RUNNING

"""Motion primitives and the behaviour protocol, on odometry only (paper 6.2-6.4).

A *behaviour* is an object with ``tick(now) -> Status``; the world calls it once per control
period (:attr:`sim.world.World.control_period`) until it returns something other than
``Status.RUNNING``, and ``halt()`` when it is abandoned (timeout, reset). Behaviours perceive
the world only through a robot's sensors (:attr:`~sim.robots.Robot.odometry`,
:attr:`~sim.robots.Robot.bumper`, :attr:`~sim.robots.Robot.camera`) and the map; they act
through :meth:`~sim.robots.Robot.command`. None of them reads the ground truth.

The primitives:

- :class:`Translate`: drive a signed distance along the current heading (reverse if negative),
  holding the line with a heading and cross-track correction, with a trapezoidal speed profile.
- :class:`Rotate`: turn in place by a signed angle; :class:`RotateTo`: to a world heading.
- :class:`FollowPath`: pure pursuit along a polyline of waypoints; at sharp corners it drives
  into the corner and turns on the spot instead of cutting it (a planned path hugs obstacles
  there); turns in place first when the path starts far off the heading; optionally a final
  heading.
- :class:`GuardedMove`: drive straight until the bumper fires (success) or a range limit is
  reached (failure, reason ``"range limit"``).
- :class:`Wait`, :class:`WaitForBump`, :class:`WaitUntil`, :class:`Sequence`: for scripts.

Every primitive ends stopped: it commands zero speed and waits until the odometry stops
changing (the robot has settled) before it reports success.
"""

from __future__ import annotations

import bisect
import enum
import itertools
import math
from collections.abc import Callable
from collections.abc import Sequence as Seq
from typing import TYPE_CHECKING

from shapely.geometry import LineString, Point

from visplan.errors import PlanningError
from visplan.geometry import wrap_angle

if TYPE_CHECKING:
    from sim.robots import Robot

__all__ = [
    "Behaviour",
    "FollowPath",
    "GuardedMove",
    "Periodic",
    "Rotate",
    "RotateTo",
    "Sequence",
    "Status",
    "Translate",
    "Wait",
    "WaitForBump",
    "WaitUntil",
]


class Status(str, enum.Enum):
    """The state of a behaviour (a ``str``, so ``status == "succeeded"`` works)."""

    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    TIMEOUT = "timeout"


class Behaviour:
    """Base class: subclasses implement :meth:`on_start` and :meth:`on_tick`.

    Attributes
    ----------
    robot : Robot or None
        The robot it drives (None for pure waits).
    status : Status
    reason : str
        Why it ended (empty while running).
    started_at, finished_at : float or None
        Simulated times [s].
    """

    name = "behaviour"

    def __init__(self, robot: Robot | None = None) -> None:
        self.robot = robot
        self.status = Status.RUNNING
        self.reason = ""
        self.started_at: float | None = None
        self.finished_at: float | None = None

    def on_start(self, now: float) -> None:
        """Called on the first tick, at simulated time ``now`` [s]."""

    def on_tick(self, now: float) -> Status:
        """One control step; return RUNNING to continue."""
        return Status.SUCCEEDED

    def tick(self, now: float) -> Status:
        """Advance the behaviour by one control step at simulated time ``now`` [s]."""
        if self.status is not Status.RUNNING:
            return self.status
        if self.started_at is None:
            self.started_at = now
            self.on_start(now)
        status = self.on_tick(now)
        if status is not Status.RUNNING:
            self.finish(now, status)
        return status

    def finish(self, now: float, status: Status, reason: str | None = None) -> None:
        """Mark the behaviour ended."""
        self.status = status
        self.finished_at = now
        if reason is not None:
            self.reason = reason
        elif not self.reason:
            self.reason = status.value

    def halt(self) -> None:
        """Abandon the behaviour: stop the robot."""
        if self.robot is not None:
            self.robot.stop()


class Periodic(Behaviour):
    """A background behaviour with nothing to do before :attr:`due` [s] of simulated time.

    Until then its :meth:`tick` returns RUNNING without calling :meth:`on_tick`, which must
    itself do nothing and return RUNNING before ``due`` (the skip is only a shortcut, for the
    recorders and stage hands ticked on every control tick of a run); subclasses move ``due``
    on when they act. The first tick always runs.
    """

    due = -math.inf

    def tick(self, now: float) -> Status:
        if now < self.due and self.started_at is not None and self.status is Status.RUNNING:
            return Status.RUNNING
        return super().tick(now)


class _Settling(Behaviour):
    """Shared machinery: stop, then succeed once the odometry no longer changes."""

    settle_timeout = 1.0  # [s] give up waiting for a perfect standstill after this long

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self._settling_since: float | None = None
        self._last_pose: tuple[float, float, float] | None = None
        self._final = Status.SUCCEEDED

    @property
    def _robot(self) -> Robot:
        assert self.robot is not None
        return self.robot

    def _begin_settle(self, now: float, final: Status = Status.SUCCEEDED, reason: str = "") -> None:
        self._robot.stop()
        self._settling_since = now
        self._last_pose = None
        self._final = final
        if reason:
            self.reason = reason

    def _settle(self, now: float) -> Status:
        pose = self._robot.odometry.pose
        last, self._last_pose = self._last_pose, pose
        assert self._settling_since is not None
        still = last is not None and (
            math.hypot(pose[0] - last[0], pose[1] - last[1]) < 1e-5
            and abs(pose[2] - last[2]) < 1e-5
        )
        if still or now - self._settling_since > self.settle_timeout:
            return self._final
        return Status.RUNNING

    @property
    def settling(self) -> bool:
        """Whether the motion is over and the robot is coming to rest."""
        return self._settling_since is not None


def _profile(remaining: float, elapsed: float, top: float, accel: float, floor: float) -> float:
    """Trapezoidal speed [m/s or rad/s] for ``remaining`` distance and ``elapsed`` time."""
    return max(
        min(top, math.sqrt(2.0 * accel * max(remaining, 0.0)), floor + accel * elapsed), floor
    )


class Translate(_Settling):
    """Drive ``distance`` [m] along the heading at the start (negative: in reverse).

    Parameters
    ----------
    robot : Robot
    distance : float
        Signed distance [m].
    speed : float
        Top speed [m/s].
    accel : float
        Acceleration and braking used by the profile [m/s^2].
    tolerance : float
        Stop when the odometry says at most this much remains [m].
    """

    name = "translate"

    def __init__(
        self,
        robot: Robot,
        distance: float,
        *,
        speed: float = 0.3,
        accel: float = 0.5,
        tolerance: float = 0.002,
    ) -> None:
        super().__init__(robot)
        if not math.isfinite(distance):
            raise PlanningError(f"Translate: distance {distance} is not finite")
        self.distance = float(distance)
        self.speed = float(speed)
        self.accel = float(accel)
        self.tolerance = float(tolerance)
        self._origin = (0.0, 0.0, 0.0)

    def on_start(self, now: float) -> None:
        self._origin = self._robot.odometry.pose

    def _along(self) -> tuple[float, float, float]:
        """(progress along the line [m], cross-track offset [m], heading error [rad])."""
        x0, y0, h = self._origin
        x, y, th = self._robot.odometry.pose
        c, s = math.cos(h), math.sin(h)
        return (x - x0) * c + (y - y0) * s, -(x - x0) * s + (y - y0) * c, wrap_angle(th - h)

    def _drive(self, now: float, remaining: float, top: float) -> None:
        assert self.started_at is not None
        _, lateral, herr = self._along()
        sign = 1.0 if self.distance >= 0 else -1.0
        v = sign * _profile(remaining, now - self.started_at, top, self.accel, 0.02)
        omega = -2.5 * herr - 4.0 * lateral * sign
        self._robot.command(v, omega)

    def on_tick(self, now: float) -> Status:
        if self.settling:
            return self._settle(now)
        progress, _, _ = self._along()
        remaining = abs(self.distance) - progress * (1.0 if self.distance >= 0 else -1.0)
        if remaining <= self.tolerance:
            self._begin_settle(now)
            return self._settle(now)
        self._drive(now, remaining, self.speed)
        return Status.RUNNING


class GuardedMove(Translate):
    """Drive straight ahead until the bumper fires or ``max_distance`` [m] is covered.

    Succeeds with reason ``"bumped"``; fails with reason ``"range limit"`` when the distance is
    covered without a bump (paper 6.4: TOMMY's guarded move to LILY).
    """

    name = "guarded-move"

    def __init__(
        self,
        robot: Robot,
        max_distance: float,
        *,
        speed: float = 0.2,
        accel: float = 0.5,
    ) -> None:
        if not (math.isfinite(max_distance) and max_distance > 0):
            raise PlanningError(f"GuardedMove: max_distance {max_distance} must be positive")
        super().__init__(robot, max_distance, speed=speed, accel=accel, tolerance=0.002)
        self._presses = 0

    def on_start(self, now: float) -> None:
        super().on_start(now)
        self._presses = self._robot.bumper.presses

    def on_tick(self, now: float) -> Status:
        if self.settling:
            return self._settle(now)
        bumper = self._robot.bumper
        if bumper.pressed or bumper.presses > self._presses:
            self._begin_settle(now, Status.SUCCEEDED, "bumped")
            return self._settle(now)
        progress, _, _ = self._along()
        remaining = self.distance - progress
        if remaining <= self.tolerance:
            self._begin_settle(now, Status.FAILED, "range limit")
            return self._settle(now)
        self._drive(now, remaining, self.speed)
        return Status.RUNNING


class Rotate(_Settling):
    """Turn in place by ``angle`` [rad] (counter-clockwise positive), measured by odometry.

    Parameters
    ----------
    robot : Robot
    angle : float
        Signed angle [rad]; may exceed pi.
    rate : float
        Top turn rate [rad/s].
    accel : float
        Angular acceleration of the profile [rad/s^2].
    tolerance : float
        [rad].
    """

    name = "rotate"

    def __init__(
        self,
        robot: Robot,
        angle: float,
        *,
        rate: float = 1.0,
        accel: float = 2.0,
        tolerance: float = 0.002,
    ) -> None:
        super().__init__(robot)
        if not math.isfinite(angle):
            raise PlanningError(f"Rotate: angle {angle} is not finite")
        self.angle = float(angle)
        self.rate = float(rate)
        self.accel = float(accel)
        self.tolerance = float(tolerance)
        self._theta0 = 0.0

    def on_start(self, now: float) -> None:
        self._theta0 = self._robot.odometry.pose[2]

    def on_tick(self, now: float) -> Status:
        if self.settling:
            return self._settle(now)
        assert self.started_at is not None
        remaining = self.angle - (self._robot.odometry.pose[2] - self._theta0)
        if abs(remaining) <= self.tolerance:
            self._begin_settle(now)
            return self._settle(now)
        w = _profile(abs(remaining), now - self.started_at, self.rate, self.accel, 0.05)
        self._robot.command(0.0, math.copysign(w, remaining))
        return Status.RUNNING


class RotateTo(Rotate):
    """Turn in place to the world heading ``heading`` [rad], as the odometry measures it.

    The angle (the shorter way round) is worked out when the behaviour starts, from the
    odometry heading then.
    """

    name = "rotate-to"

    def __init__(self, robot: Robot, heading: float, **kwargs: float) -> None:
        if not math.isfinite(heading):
            raise PlanningError(f"RotateTo: heading {heading} is not finite")
        super().__init__(robot, 0.0, **kwargs)
        self.heading = float(heading)

    def on_start(self, now: float) -> None:
        super().on_start(now)
        self.angle = wrap_angle(self.heading - self._theta0)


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


class Wait(Behaviour):
    """Do nothing for ``duration`` [s] of simulated time."""

    name = "wait"

    def __init__(self, duration: float, robot: Robot | None = None) -> None:
        super().__init__(robot)
        self.duration = float(duration)

    def on_tick(self, now: float) -> Status:
        assert self.started_at is not None
        return (
            Status.SUCCEEDED if now - self.started_at >= self.duration - 1e-12 else Status.RUNNING
        )


class WaitUntil(Behaviour):
    """Succeed once ``predicate()`` is true (checked every control period)."""

    name = "wait-until"

    def __init__(self, predicate: Callable[[], bool], robot: Robot | None = None) -> None:
        super().__init__(robot)
        self.predicate = predicate

    def on_tick(self, now: float) -> Status:
        return Status.SUCCEEDED if self.predicate() else Status.RUNNING


class WaitForBump(Behaviour):
    """Stand still until the robot's bumper is pressed (a new press after the start)."""

    name = "wait-for-bump"

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self._presses = 0

    def on_start(self, now: float) -> None:
        assert self.robot is not None
        self.robot.stop()
        self._presses = self.robot.bumper.presses

    def on_tick(self, now: float) -> Status:
        assert self.robot is not None
        if self.robot.bumper.presses > self._presses:
            self.reason = f"bumped by {self.robot.bumper.last_contact}"
            return Status.SUCCEEDED
        return Status.RUNNING


class Sequence(Behaviour):
    """Run behaviours one after the other; fail as soon as one fails.

    ``on_step(index, behaviour, now)`` (optional) is called when each one ends.
    """

    name = "sequence"

    def __init__(
        self,
        *steps: Behaviour,
        robot: Robot | None = None,
        on_step: Callable[[int, Behaviour, float], None] | None = None,
    ) -> None:
        super().__init__(robot)
        self.steps = list(steps)
        self.index = 0
        self.on_step = on_step

    @property
    def current(self) -> Behaviour | None:
        """The behaviour running now (None when all are done)."""
        return self.steps[self.index] if self.index < len(self.steps) else None

    def on_tick(self, now: float) -> Status:
        while self.index < len(self.steps):
            step = self.steps[self.index]
            status = step.tick(now)
            if status is Status.RUNNING:
                return status
            if self.on_step is not None:
                self.on_step(self.index, step, now)
            if status is not Status.SUCCEEDED:
                self.reason = f"{step.name}: {step.reason}"
                return status
            self.index += 1
            # Start the next step on the next control tick: the previous one has settled.
            return Status.RUNNING if self.index < len(self.steps) else Status.SUCCEEDED
        return Status.SUCCEEDED

    def halt(self) -> None:
        step = self.current
        if step is not None:
            step.halt()
        super().halt()

"""Motion primitives on odometry only: straight moves and turns in place (paper 6.2-6.4).

Behaviours (:mod:`sim.behaviour`) that drive a robot, perceiving it only through its odometry
and bumper:

- :class:`Translate`: drive a signed distance along the current heading (reverse if negative),
  holding the line with a heading and cross-track correction, with a trapezoidal speed profile.
- :class:`Rotate`: turn in place by a signed angle; :class:`RotateTo`: to a world heading.
- :class:`GuardedMove`: drive straight until the bumper fires (success) or a range limit is
  reached (failure, reason ``"range limit"``).

Pure pursuit along a polyline is :class:`sim.follow_path.FollowPath`. Every primitive ends
stopped: it commands zero speed and waits until the odometry stops changing (the robot has
settled) before it reports success.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from sim.behaviour import Behaviour, Status
from visplan.errors import PlanningError
from visplan.geometry import wrap_angle

if TYPE_CHECKING:
    from sim.robots import Robot

__all__ = ["GuardedMove", "Rotate", "RotateTo", "Translate"]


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

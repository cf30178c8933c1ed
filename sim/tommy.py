"""TOMMY executes a viewing plan: turn, follow the path on odometry, turn (paper 6.2-6.4).

A :class:`visplan.placement.ViewingPlan` is a polyline of poses: the start, the waypoints, the
viewpoint with its heading towards the goal's centroid. TOMMY drives it with the testbed's
primitives (:mod:`sim.motion`), perceiving only its odometry:

1. :class:`sim.motion.RotateTo` the direction of the first stretch (a turn in place);
2. :class:`sim.follow_path.FollowPath` along the waypoints (pure pursuit; it stops and turns on the
   spot at the path's corners rather than cutting them, since planned paths hug obstacles);
3. :class:`sim.motion.RotateTo` the planned heading.

:func:`viewing_behaviour` builds that sequence for a robot (for scripts that go on watching);
:func:`execute_plan` runs it in a world and reports what happened, including the *true* final
pose from the simulator's ground truth (for tests and reports: the behaviours never read it),
the errors against the planned pose, the bumper presses on the way, and the times.

Frames and units: world frame, metres, radians, simulated seconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sim.behaviour import Behaviour, Periodic, Sequence, Status
from sim.follow_path import FollowPath
from sim.motion import RotateTo
from visplan.errors import PlanningError
from visplan.geometry import wrap_angle
from visplan.placement import ViewingPlan

if TYPE_CHECKING:
    from sim.robots import Robot, RobotSpec
    from sim.world import World

__all__ = [
    "Execution",
    "TrackRecorder",
    "collision_radius",
    "execute_plan",
    "viewing_behaviour",
]

Pose = tuple[float, float, float]


def collision_radius(spec: RobotSpec) -> float:
    """The radius [m] of the smallest disc about the axle centre covering every collision shape.

    ``RobotSpec.footprint_radius`` covers the base and the parts on it, but the driven wheels
    collide as spheres of ``wheel_radius`` at ``track / 2`` to either side, which reach beyond
    a thin base (TOMMY: 0.215 m against a 0.20 m base). A plan must keep this disc clear of
    obstacles; the bumper, on the base only, does not feel a wheel touching a table leg.
    """
    return max(spec.footprint_radius, 0.5 * spec.track + spec.wheel_radius)


class TrackRecorder(Periodic):
    """A background recorder of a robot's *true* pose every ``period`` [s], for reports.

    It commands nothing (its ``robot`` is None, so cancelling it does not stop anyone); it reads
    the ground truth, which is why it is a recorder and never part of a controller.
    """

    name = "track"

    def __init__(self, robot: Robot, period: float = 0.1) -> None:
        super().__init__(None)
        self.target = robot
        self.period = float(period)
        self.poses: list[tuple[float, float, float, float]] = []  # (t, x, y, theta)
        self._next = 0.0

    def on_tick(self, now: float) -> Status:
        if now >= self._next - 1e-12:
            with self.target.ground_truth():
                self.poses.append((now, *self.target.true_pose()))
            self._next = now + self.period
            self.due = self._next - 1e-12
        return Status.RUNNING


def viewing_behaviour(
    robot: Robot,
    plan: ViewingPlan,
    *,
    speed: float = 0.3,
    turn_rate: float = 1.0,
    tolerance: float = 0.01,
) -> Behaviour:
    """The behaviour that takes ``robot`` along ``plan`` to its viewing pose.

    Parameters
    ----------
    robot
        The robot (TOMMY), standing at the plan's start.
    plan
        A reachable :class:`~visplan.placement.ViewingPlan`.
    speed, turn_rate
        Top speed [m/s] and turn rate [rad/s].
    tolerance
        How close to the viewpoint FollowPath must get, by odometry [m].

    Raises
    ------
    PlanningError
        The plan is unreachable, or was made for a disc smaller than the robot's
        :func:`collision_radius`.
    """
    if not plan.reachable or plan.viewpoint is None:
        raise PlanningError(f"plan: unreachable ({plan.failure}): {plan.reason}")
    reach = collision_radius(robot.spec)
    if plan.robot_radius < reach - 1e-9:
        raise PlanningError(
            f"plan: made for a disc of {plan.robot_radius:g} m, smaller than {robot.name}'s "
            f"collision radius of {reach:g} m (wheels included)"
        )
    path = plan.path
    xy = [(p[0], p[1]) for p in path]
    steps: list[Behaviour] = []
    if len(xy) >= 2 and math.dist(xy[0], xy[1]) > 0.0:
        first = math.atan2(xy[1][1] - xy[0][1], xy[1][0] - xy[0][0])
        steps.append(RotateTo(robot, first, rate=turn_rate))
        steps.append(
            FollowPath(robot, xy[1:], speed=speed, tolerance=tolerance, final_heading=None)
        )
    steps.append(RotateTo(robot, plan.viewpoint[2], rate=turn_rate))
    return Sequence(*steps, robot=robot)


@dataclass(frozen=True)
class Execution:
    """What happened when a robot executed a viewing plan.

    Attributes
    ----------
    status : str
        ``"arrived"`` (every primitive succeeded), ``"failed"`` (one failed), ``"timeout"``,
        or ``"unreachable"`` (the plan had no motion; nothing was done).
    reason : str
        The failing primitive and its reason, or the plan's reason (empty when arrived).
    planned_pose : (x, y, theta) or None
        The plan's viewpoint [m, m, rad].
    final_pose : (x, y, theta)
        The robot's true pose at the end (simulator ground truth) [m, m, rad].
    odometry_pose : (x, y, theta)
        Where the robot believes it is at the end [m, m, rad].
    position_error : float or None
        True distance from the planned position [m].
    heading_error : float or None
        True heading minus planned heading, wrapped to (-pi, pi] [rad].
    bumps : int
        Bumper presses during the motion (0 for a collision-free execution).
    sim_time_s, wall_time_s : float
        Simulated and wall-clock time taken [s].
    track : tuple of (t, x, y, theta)
        The true pose every 0.1 s of simulated time.
    """

    status: str
    reason: str
    planned_pose: Pose | None
    final_pose: Pose
    odometry_pose: Pose
    position_error: float | None
    heading_error: float | None
    bumps: int
    sim_time_s: float
    wall_time_s: float
    track: tuple[tuple[float, float, float, float], ...]

    @property
    def arrived(self) -> bool:
        """Whether every primitive succeeded."""
        return self.status == "arrived"


def execute_plan(
    world: World,
    robot: Robot,
    plan: ViewingPlan,
    *,
    timeout_s: float | None = None,
    speed: float = 0.3,
    turn_rate: float = 1.0,
) -> Execution:
    """Drive ``robot`` along ``plan`` in ``world`` and report the outcome.

    Parameters
    ----------
    world
        The simulated world the robot lives in.
    robot
        The robot, standing at (or near) the plan's start pose.
    plan
        The viewing plan. An unreachable plan gives ``status == "unreachable"`` without motion.
    timeout_s
        Simulated seconds allowed; by default generous for the path's length and turns.
    speed, turn_rate
        Top speed [m/s] and turn rate [rad/s].

    Returns
    -------
    Execution
    """
    wall0 = time.perf_counter()
    t0 = world.time
    if not plan.reachable or plan.viewpoint is None:
        with robot.ground_truth():
            pose = robot.true_pose()
        return Execution(
            "unreachable",
            f"{plan.failure}: {plan.reason}",
            None,
            pose,
            robot.odometry.pose,
            None,
            None,
            0,
            0.0,
            time.perf_counter() - wall0,
            ((world.time, *pose),),
        )
    behaviour = viewing_behaviour(robot, plan, speed=speed, turn_rate=turn_rate)
    if timeout_s is None:
        # At most half a turn before each stretch and at the end.
        from sim.drive import DriveSettings, drive_timeout

        turns = math.pi * len(plan.path)
        timeout_s = drive_timeout(
            plan.path_length, turns, DriveSettings(speed=speed, turn_rate=turn_rate)
        )
    presses0 = robot.bumper.presses
    recorder = TrackRecorder(robot)
    world.spawn(recorder)
    try:
        result = world.run(behaviour, timeout_s=timeout_s)
    finally:
        world.cancel(recorder)
    with robot.ground_truth():  # for the report: the behaviour itself never read it
        final = robot.true_pose()
    px, py, pt = plan.viewpoint
    if result.status is Status.SUCCEEDED:
        status, reason = "arrived", ""
    elif result.status is Status.TIMEOUT:
        status, reason = "timeout", result.reason
    else:
        status, reason = "failed", result.reason
    return Execution(
        status=status,
        reason=reason,
        planned_pose=plan.viewpoint,
        final_pose=final,
        odometry_pose=robot.odometry.pose,
        position_error=math.hypot(final[0] - px, final[1] - py),
        heading_error=wrap_angle(final[2] - pt),
        bumps=robot.bumper.presses - presses0,
        sim_time_s=world.time - t0,
        wall_time_s=time.perf_counter() - wall0,
        track=(*recorder.poses, (world.time, *final)),
    )

"""The paper's pipeline as a policy for the viewpoint environments (paper 6.2-6.3).

:class:`ViewpointExpert` is the classical bar a learned policy is measured against. On the
first observation of an episode it plans with :func:`visplan.plan_viewpoint`, from the pose the
observation reports (the odometry) on the map the environment was built from: the complete
visibility region of the goal, shrunk for uncertainty, a one-step move or an OMPL path to its
boundary, the heading to the goal's centroid. It then drives the path with
:class:`WaypointFollower`, a turn-then-drive controller that acts once per control period, and
at the end turns to face the goal, reading its bearing from the observation's ``"goal"``.

It perceives exactly what a learned policy perceives: the observation (odometry and the goal in
the robot frame) and the environment's configuration (scene, goal region, tolerances). It never
reads the simulator's ground truth.

Two margins make the plan robust to the follower's own errors, in the paper's own terms
(section 4, uncertainty): the viewpoint is chosen in the region shrunk by ``margin`` [m] more
than the environment's ``position_uncertainty`` (so it lies at least ``margin`` inside the
region the environment checks), and the path keeps the robot's disc ``clearance`` [m] away from
every obstacle. When no plan exists with them, smaller margins are tried (see
:data:`FALLBACKS`).

Frames and units: world frame, metres, radians; actions are ``(v [m/s], omega [rad/s])``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from sim.envs.viewpoint import env_config
from sim.robots import TOMMY
from sim.tommy import collision_radius
from visplan.errors import PlanningError
from visplan.geometry import wrap_angle
from visplan.placement import ViewingPlan, plan_viewpoint
from visplan.scene import Scene, load_scene

__all__ = ["FALLBACKS", "ViewpointExpert", "WaypointFollower"]

Pose = tuple[float, float, float]

#: Fractions of ``(margin, clearance)`` tried in turn until a plan is found: full margins,
#: then no clearance, then a thin margin only (a start in a tight spot, a narrow region).
FALLBACKS: tuple[tuple[float, float], ...] = ((1.0, 1.0), (1.0, 0.0), (0.25, 0.0))


class WaypointFollower:
    """Drive a polyline on odometry, one command per control period.

    At each call the robot either turns in place towards the next waypoint (when it is more
    than ``turn_in_place`` off the heading; it then turns until within ``aligned``), or drives
    towards it at up to ``speed``, slowing so as not to overshoot it in one period, and steering
    out the remaining heading error. A waypoint closer than ``reach`` is passed. When all are
    passed the follower is :attr:`done`.

    Parameters
    ----------
    waypoints : sequence of (x, y)
        World frame [m].
    control_period : float
        How long each command is held [s].
    speed : float
        Top forward speed [m/s].
    turn_rate : float
        Top turn rate [rad/s].
    reach : float
        Distance at which a waypoint counts as reached [m].
    turn_in_place, aligned : float
        Heading errors [rad] that start and end a turn on the spot.
    gain : float
        Fraction of the remaining error (distance or angle) removed per period, in (0, 1]:
        below 1 so that the lag of the wheels does not make it overshoot.
    """

    def __init__(
        self,
        waypoints: Any,
        control_period: float,
        *,
        speed: float = 0.6,
        turn_rate: float = 2.0,
        reach: float = 0.04,
        turn_in_place: float = 0.3,
        aligned: float = 0.05,
        gain: float = 0.6,
    ) -> None:
        self.waypoints = [(float(p[0]), float(p[1])) for p in waypoints]
        self.period = float(control_period)
        self.speed = float(speed)
        self.turn_rate = float(turn_rate)
        self.reach = float(reach)
        self.turn_in_place = float(turn_in_place)
        self.aligned = float(aligned)
        self.gain = float(gain)
        self.index = 0
        self._spinning = False

    @property
    def done(self) -> bool:
        """Whether every waypoint has been reached."""
        return self.index >= len(self.waypoints)

    def turn(self, error: float) -> float:
        """The turn rate [rad/s] that removes ``gain`` of a heading ``error`` [rad] in a period."""
        w = self.gain * error / self.period
        return max(-self.turn_rate, min(self.turn_rate, w))

    def __call__(self, pose: Pose) -> tuple[float, float]:
        """The command ``(v, omega)`` for the odometry ``pose`` ``(x, y, theta)``."""
        x, y, th = pose
        while not self.done and math.dist(self.waypoints[self.index], (x, y)) < self.reach:
            self.index += 1
            self._spinning = True  # a new stretch starts with a turn on the spot if needed
        if self.done:
            return 0.0, 0.0
        tx, ty = self.waypoints[self.index]
        d = math.hypot(tx - x, ty - y)
        alpha = wrap_angle(math.atan2(ty - y, tx - x) - th)
        limit = self.aligned if self._spinning else self.turn_in_place
        if abs(alpha) > limit:
            self._spinning = True
            return 0.0, self.turn(alpha)
        self._spinning = False
        v = min(self.speed, self.gain * d / self.period) * math.cos(alpha)
        return v, self.turn(alpha)


class ViewpointExpert:
    """Plan a viewpoint on the map from the observed pose, drive there, face the goal.

    A callable policy: ``action = expert(observation)``. It plans on the first observation,
    and again whenever the observed pose jumps farther than one control period of motion allows
    (a new episode of an auto-resetting vector environment), or after :meth:`reset`.

    Parameters
    ----------
    config : mapping
        The environment's configuration (:func:`sim.envs.viewpoint.env_config`, or
        ``env.unwrapped.config``): ``scene``, ``goal``, ``position_uncertainty``,
        ``facing_tolerance``, ``control_period`` are read.
    margin : float
        Extra shrinking of the region for the viewpoint [m] (see the module notes).
    clearance : float
        Extra radius of the robot's disc for the path [m].
    speed, turn_rate : float
        Top speed [m/s] and turn rate [rad/s] of the follower (at most TOMMY's).
    seed : int
        Seed of the motion planner.
    time_limit : float
        Planning time allowed to OMPL [s] (a cap; the lab and office plans take under 0.1 s).

    Attributes
    ----------
    plan : ViewingPlan or None
        The plan of the current episode.
    plans : int
        How many plans were made (episodes started).
    failures : list of str
        The failure codes (:data:`visplan.placement.FAILURES`) of episodes with no plan.
    """

    def __init__(
        self,
        config: Mapping[str, Any],
        *,
        margin: float = 0.1,
        clearance: float = 0.05,
        speed: float = 0.6,
        turn_rate: float = 2.0,
        seed: int = 0,
        time_limit: float = 5.0,
    ) -> None:
        scene = config["scene"]
        self.scene: Scene = scene if isinstance(scene, Scene) else load_scene(scene)
        self.goal = self.scene.region(config["goal"])
        c = self.goal.centroid
        self.goal_centroid = (float(c.x), float(c.y))
        self.position_uncertainty = float(config["position_uncertainty"])
        self.facing_tolerance = float(config["facing_tolerance"])
        self.control_period = float(config["control_period"])
        for name, value in (("margin", margin), ("clearance", clearance)):
            if not (math.isfinite(value) and value >= 0.0):
                raise PlanningError(f"ViewpointExpert: {name} must be finite and >= 0, got {value}")
        self.margin = float(margin)
        self.clearance = float(clearance)
        self.speed = min(float(speed), TOMMY.max_speed)
        self.turn_rate = min(float(turn_rate), TOMMY.max_turn_rate)
        self.seed = int(seed)
        self.time_limit = float(time_limit)
        self.radius = collision_radius(TOMMY)
        self.plan: ViewingPlan | None = None
        self.plans = 0
        self.failures: list[str] = []
        self._follower: WaypointFollower | None = None
        self._last: Pose | None = None

    @classmethod
    def for_id(cls, env_id: str, **overrides: Any) -> ViewpointExpert:
        """The expert for a registered id (its registered arguments, then ``overrides``).

        Keyword arguments of :class:`ViewpointExpert` itself (``margin`` ...) are taken out of
        ``overrides``; the rest override the environment's arguments.
        """
        own = {k: overrides.pop(k) for k in _EXPERT_ARGS if k in overrides}
        return cls(env_config(env_id, **overrides), **own)

    def reset(self) -> None:
        """Forget the plan: the next call plans afresh (call it at every ``env.reset``)."""
        self.plan = None
        self._follower = None
        self._last = None

    def _jumped(self, pose: Pose) -> bool:
        """Whether ``pose`` cannot follow the last one within a control period."""
        if self._last is None:
            return True
        reach = 2.0 * TOMMY.max_speed * self.control_period + 0.05
        return math.dist(pose[:2], self._last[:2]) > reach

    def _plan(self, pose: Pose) -> None:
        self.plans += 1
        self.plan = None
        self._follower = None
        plan = None
        for fm, fc in FALLBACKS:
            plan = plan_viewpoint(
                self.scene.environment,
                self.goal,
                pose,
                robot_radius=self.radius + fc * self.clearance,
                position_uncertainty=self.position_uncertainty + fm * self.margin,
                seed=self.seed,
                time_limit=self.time_limit,
            )
            if plan.reachable:
                break
        assert plan is not None
        if not plan.reachable:
            self.failures.append(plan.failure)
            return
        self.plan = plan
        self._follower = WaypointFollower(
            [p[:2] for p in plan.path[1:]],
            self.control_period,
            speed=self.speed,
            turn_rate=self.turn_rate,
        )

    def __call__(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """The action ``(v [m/s], omega [rad/s])`` float32 for one observation."""
        odo = observation["odometry"]
        pose = (float(odo[0]), float(odo[1]), float(odo[2]))
        if self._jumped(pose):
            self._plan(pose)
        self._last = pose
        follower = self._follower
        if follower is None:  # no plan: stand still (the episode will be truncated)
            return np.zeros(2, dtype=np.float32)
        v, w = follower(pose)
        if follower.done:
            gx, gy = (float(g) for g in observation["goal"])
            bearing = math.atan2(gy, gx)  # the goal's centroid in the robot frame
            v, w = 0.0, follower.turn(bearing)
        return np.array([v, w], dtype=np.float32)


_EXPERT_ARGS = ("margin", "clearance", "speed", "turn_rate", "seed", "time_limit")

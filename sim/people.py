"""Distractors: people of human size walking scripted paths (paper 6.5).

In the paper's runs, people entered and left through the doorway while TOMMY watched it, and
TOMMY never reported a false match. A :class:`Person` here is a kinematic body (a torso
cylinder 0.22 m in radius, legs and torso in the colours of an :class:`Outfit`, and a head;
1.69 m tall by default) whose pose is a pure function of the
simulated time, set after every physics step: deterministic, and solid to the robots (a robot
that runs into a person is bumped). People pass through furniture if a path says so: paths are
the scenario's responsibility.

Path makers for the common scripts: :func:`through_door` (in through a door and back out),
:func:`stop_in_door` (walk into the doorway, stand there, walk away) and :func:`walk` (any
polyline, e.g. passing the room).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from visplan.conditions import door_normal
from visplan.errors import SceneError

if TYPE_CHECKING:
    from sim.bullet import BulletClient
    from visplan.scene import Door, Scene

__all__ = ["Outfit", "Person", "PersonPath", "stop_in_door", "through_door", "walk"]

TORSO_RADIUS = 0.22  # [m]
TORSO_HEIGHT = 1.45  # [m] legs and torso of a person of the default height
HEAD_RADIUS = 0.12  # [m] at the default height


#: A stretch of a walk: ``(t0, t1, from, to)`` [s, s, m, m]; a pause has from == to.
_Segment = tuple[float, float, tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class PersonPath:
    """A scripted walk.

    Attributes
    ----------
    waypoints : tuple of (x, y)
        The polyline walked, world frame [m]; the person stands at the first until
        ``start_delay`` and stays at the last at the end.
    speed : float
        Walking speed [m/s].
    pauses : tuple of (int, float)
        ``(waypoint index, seconds)``: stand still at that waypoint for that long [s].
    start_delay : float
        Time before the walk starts [s].
    """

    waypoints: tuple[tuple[float, float], ...]
    speed: float = 1.2
    pauses: tuple[tuple[int, float], ...] = ()
    start_delay: float = 0.0

    def __post_init__(self) -> None:
        if len(self.waypoints) < 1:
            raise SceneError("PersonPath: need at least one waypoint")
        if not (self.speed > 0 and math.isfinite(self.speed)):
            raise SceneError(f"PersonPath: speed {self.speed} must be positive")

    @functools.cached_property
    def _timeline(self) -> tuple[_Segment, ...]:
        """Segments ``(t0, t1, from, to)``; pauses are segments with from == to. Laid out once
        per walk (a person's pose is looked up every physics step); the dataclass is frozen,
        so the walk cannot change under it."""
        pause = dict(self.pauses)
        t = self.start_delay
        out = []
        pts = self.waypoints
        for i, a in enumerate(pts):
            if pause.get(i, 0.0) > 0:
                out.append((t, t + pause[i], a, a))
                t += pause[i]
            if i + 1 < len(pts):
                b = pts[i + 1]
                d = math.dist(a, b)
                out.append((t, t + d / self.speed, a, b))
                t += d / self.speed
        return tuple(out)

    @property
    def duration(self) -> float:
        """Time at which the walk ends [s]."""
        tl = self._timeline
        return tl[-1][1] if tl else self.start_delay

    def pose_at(self, t: float) -> tuple[float, float, float]:
        """``(x, y, heading)`` at simulated time ``t`` [s] (heading of the current stretch)."""
        heading = 0.0
        pts = self.waypoints
        if len(pts) > 1:
            heading = math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0])
        pos = pts[0]
        for t0, t1, a, b in self._timeline:
            if a != b:
                heading = math.atan2(b[1] - a[1], b[0] - a[0])
            if t < t0:
                break
            if t <= t1 and t1 > t0:
                u = (t - t0) / (t1 - t0)
                return a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), heading
            pos = b
        return pos[0], pos[1], heading


@dataclass(frozen=True)
class Outfit:
    """What a person looks like: shirt and trousers colours (r, g, b in 0-1) and height [m]."""

    shirt: tuple[float, float, float] = (0.30, 0.42, 0.32)
    trousers: tuple[float, float, float] = (0.30, 0.42, 0.32)
    height: float = TORSO_HEIGHT + 2 * HEAD_RADIUS

    def __post_init__(self) -> None:
        if not (1.0 <= self.height <= 2.5):
            raise SceneError(f"Outfit: height {self.height} m is not in [1, 2.5]")


class Person:
    """A kinematic person in a world (created by :meth:`sim.world.World.add_person`): legs in
    the trousers' colour up to 52 % of the height, a torso in the shirt's, and a head."""

    def __init__(self, name: str, path: PersonPath, outfit: Outfit | None = None) -> None:
        self.name = name
        self.path = path
        self.outfit = outfit or Outfit()
        self._client: BulletClient | None = None
        scale = self.outfit.height / (TORSO_HEIGHT + 2 * HEAD_RADIUS)
        self._head = HEAD_RADIUS * scale
        body = self.outfit.height - 2 * self._head
        self._legs = 0.52 * self.outfit.height
        self._torso = body - self._legs
        self._placed: tuple[float, float, float] | None = None  # the pose _move last set

    def _build(self, client: BulletClient, now: float) -> None:
        from sim.bodies import Shape

        self._client = client
        self._placed = None  # a new body: the first move teleports it, as every move used to
        x, y, h = self.path.pose_at(now)
        o = self.outfit
        client.add_compound(
            self.name,
            [
                Shape(
                    "cylinder",
                    (TORSO_RADIUS, self._legs),
                    (0, 0, self._legs / 2),
                    (*o.trousers, 1.0),
                ),
                Shape(
                    "cylinder",
                    (TORSO_RADIUS, self._torso),
                    (0, 0, self._legs + self._torso / 2),
                    (*o.shirt, 1.0),
                ),
                Shape(
                    "sphere",
                    (self._head,),
                    (0, 0, self._legs + self._torso + self._head),
                    (0.85, 0.68, 0.55, 1.0),
                ),
            ],
            position=(x, y, 0.0),
            yaw=h,
        )

    def _move(self, now: float) -> None:
        assert self._client is not None
        pose = self.path.pose_at(now)
        if pose == self._placed:
            # Standing still: the body is where the last move put it, at rest (it is
            # kinematic: nothing else moves it), so teleporting it there again changes nothing.
            return
        self._placed = pose
        x, y, h = pose
        # The body's origin is its first shape's centre (sim.bullet.BulletClient.add_compound).
        self._client.reset_pose(self.name, (x, y, self._legs / 2), h)

    def true_pose(self) -> tuple[float, float, float]:
        """Where the person is ``(x, y, heading)`` [m, m, rad] (ground truth)."""
        assert self._client is not None
        return self._client.pose2d(self.name)


def _door(scene: Scene, door: str | None) -> Door:
    if not scene.doors:
        raise SceneError(f"scene {scene.name!r} has no doors")
    if door is None:
        return scene.doors[0]
    for d in scene.doors:
        if d.name == door:
            return d
    raise SceneError(f"scene {scene.name!r} has no door {door!r}")


def _along(scene: Scene, d: Door, depth: float) -> tuple[float, float]:
    n = door_normal(scene, d)
    mx, my = d.midpoint
    return mx + n[0] * depth, my + n[1] * depth


def through_door(
    scene: Scene,
    door: str | None = None,
    *,
    inside: float = 1.5,
    outside: float = 1.6,
    pause: float = 1.0,
    speed: float = 1.0,
    start_delay: float = 0.0,
) -> PersonPath:
    """From the corridor (``outside`` [m] beyond the door) ``inside`` [m] into the room and out."""
    d = _door(scene, door)
    out_pt, in_pt = _along(scene, d, outside), _along(scene, d, -inside)
    return PersonPath((out_pt, in_pt, out_pt), speed, ((1, pause),), start_delay)


def stop_in_door(
    scene: Scene,
    door: str | None = None,
    *,
    wait: float = 5.0,
    depth: float = -0.5,
    outside: float = 1.6,
    speed: float = 1.0,
    start_delay: float = 0.0,
) -> PersonPath:
    """Walk from the corridor to ``depth`` [m] beyond the door (negative: inside), stand there
    ``wait`` [s], and walk back out."""
    d = _door(scene, door)
    out_pt, stop = _along(scene, d, outside), _along(scene, d, depth)
    return PersonPath((out_pt, stop, out_pt), speed, ((1, wait),), start_delay)


def walk(
    waypoints: Sequence[Sequence[float]], *, speed: float = 1.2, start_delay: float = 0.0
) -> PersonPath:
    """A walk along any polyline (e.g. passing the room)."""
    pts = tuple((float(p[0]), float(p[1])) for p in waypoints)
    return PersonPath(pts, speed, (), start_delay)

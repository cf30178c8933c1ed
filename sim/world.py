"""A PyBullet world built from any :class:`visplan.Scene` (paper section 6: the lab).

Building
--------
``World(scene, seed=0, time_step=1/240)`` creates its own PyBullet client (``p.DIRECT``) and
builds, from the scene alone, the static world of :mod:`sim.static_world`: a plain floor, the
walls split at the doors, a corridor beyond every door and every obstacle in convex pieces.

Then ``world.add_robot(TOMMY, pose)`` returns a :class:`sim.robots.Robot` and
``world.add_person(path)`` a kinematic :class:`sim.people.Person`.

Time and behaviours
-------------------
``world.time`` is the simulated clock [s]; ``world.step()`` advances one physics step of
``time_step``. Every ``control_every``-th step is a *control tick* (``control_period`` =
``control_every * time_step``, 1/60 s by default): the odometry of every robot is updated from
its wheel angles, then every active behaviour is ticked (in the order they were started; a
:class:`sim.behaviour.Periodic` one asleep until its ``due`` time is not called, see
:mod:`sim.schedule`), then the physics steps. After every physics step the people move (a
person standing still is not teleported again) and each robot's bumper is updated from its
contacts, so a bump is sensed on the first step of contact.

Behaviours (:mod:`sim.behaviour`, :mod:`sim.motion`) run in two ways:

- ``result = world.run(behaviour, timeout_s=60.0)`` runs one behaviour in the foreground until
  it ends or the timeout passes (then it is halted and the status is ``"timeout"``); background
  behaviours keep being ticked meanwhile. The :class:`RunResult` has ``status``, ``reason``,
  ``start``, ``end`` and ``duration`` [s].
- ``world.spawn(behaviour)`` starts a background behaviour (LILY's script, say) and returns it;
  read its ``status`` later. ``world.run_until(predicate, timeout_s)`` steps until
  ``predicate()`` is true.

Events (``world.events``: a list of :class:`Event` ``(t, robot, kind, data)``) are logged by
behaviours through ``robot.log(kind, ...)`` and by the sensors (``"bumper"``, with ``by``: the
body touched).

Determinism and reset
---------------------
Everything is seeded by ``seed`` (odometry slip noise; people follow scripted paths) and
Bullet's overlapping pairs are deterministic: the same seed and the same calls give the same
trajectories and images bit for bit. ``world.reset(seed=None)`` calls ``resetSimulation`` and
rebuilds everything (static world, robots at their start poses, people) - never
``restoreState``, which is not reproducible once bodies are moved.

Lifetime: ``close()`` (idempotent) disconnects the client; a world is a context manager. Many
worlds can be alive at once in one process.

Example
-------
>>> from visplan import load_scene
>>> from sim.world import World
>>> from sim.robots import TOMMY
>>> from sim.follow_path import FollowPath
>>> from sim.motion import Rotate
>>> with World(load_scene("cornell_lab"), seed=1) as w:
...     tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
...     r = w.run(FollowPath(tommy, [(5.5, 6.2), (7.5, 5.0)]), timeout_s=30)
...     r = w.run(Rotate(tommy, 1.0), timeout_s=10)
...     x, y, theta = tommy.true_pose()  # ground truth: for tests and reports only
>>> r.status, round(x, 1), round(y, 1), tommy.bumper.presses
(<Status.SUCCEEDED: 'succeeded'>, 7.5, 5.0, 0)
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from sim.behaviour import Behaviour, Status
from sim.bodies import Shape
from sim.bullet import BulletClient
from sim.people import Outfit, Person, PersonPath
from sim.robots import Robot, RobotSpec
from sim.schedule import TickSchedule
from sim.sensors import FloorPaint, OdometryNoise
from sim.static_world import build_static, static_pieces
from sim.walls import wall_footprint, wall_rectangles
from visplan.conditions import CameraValues, LightingValues
from visplan.errors import SceneError
from visplan.scene import Scene

__all__ = ["Event", "RunResult", "World"]


@dataclass(frozen=True)
class Event:
    """One entry of the timeline: at time ``t`` [s], ``robot`` did or sensed ``kind``."""

    t: float
    robot: str
    kind: str
    data: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class RunResult:
    """How a :meth:`World.run` or :meth:`World.run_until` ended.

    Attributes
    ----------
    status : Status
        ``succeeded``, ``failed`` or ``timeout``.
    reason : str
        The behaviour's reason (``"bumped"``, ``"range limit"``, ...).
    start, end : float
        Simulated times [s].
    """

    status: Status
    reason: str
    start: float
    end: float

    @property
    def duration(self) -> float:
        """Simulated time taken [s]."""
        return self.end - self.start

    @property
    def time(self) -> float:
        """Simulated time at the end [s] (the same as ``end``)."""
        return self.end

    @property
    def ok(self) -> bool:
        """Whether the run succeeded."""
        return self.status is Status.SUCCEEDED


# -- the world -------------------------------------------------------------------------------


class World:
    """A simulated lab built from a scene: walls, doors, corridors, furniture, robots, people.

    Parameters
    ----------
    scene : visplan.Scene
        The map.
    seed : int
        Seed of every random choice (odometry slip noise).
    time_step : float
        Physics step [s].
    control_every : int
        Physics steps per control tick (odometry update and behaviour tick).
    wall_thickness : float
        [m].
    corridor_length : float
        Inner length of the corridor beyond each door [m].
    paint_floor : bool
        Let cameras paint the plain floor in rather than have the tiny renderer draw it (the
        same image, about 1.5 times faster; see :class:`sim.sensors.FloorPaint`).
    lighting : visplan.conditions.LightingValues, optional
        The light every camera renders with; the default light by default.

    See the module docstring for the stepping order, behaviours and reset.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        seed: int = 0,
        time_step: float = 1.0 / 240.0,
        control_every: int = 4,
        wall_thickness: float = 0.1,
        corridor_length: float = 2.0,
        paint_floor: bool = True,
        lighting: LightingValues | None = None,
    ) -> None:
        if not isinstance(scene, Scene):
            raise SceneError(f"World: expected a visplan.Scene, got {type(scene).__name__}")
        if not (math.isfinite(time_step) and 0 < time_step <= 0.05):
            raise SceneError(f"World: time_step {time_step} s must be in (0, 0.05]")
        if int(control_every) < 1:
            raise SceneError(f"World: control_every {control_every} must be >= 1")
        self.scene = scene
        self.seed = int(seed)
        self.time_step = float(time_step)
        self.control_every = int(control_every)
        self.wall_thickness = float(wall_thickness)
        self.corridor_length = float(corridor_length)
        self.paint_floor = bool(paint_floor)
        self.floor_paint: FloorPaint | None = None
        self.robots: dict[str, Robot] = {}
        self.people: dict[str, Person] = {}
        self.events: list[Event] = []
        self.time = 0.0
        self.steps = 0
        self._schedule = TickSchedule()
        self._wall_rects = wall_rectangles(scene, self.wall_thickness, self.corridor_length)
        self._walls = wall_footprint(scene, self.wall_thickness, self.corridor_length)
        self._pieces = static_pieces(scene, self._wall_rects)
        self.lighting = lighting or LightingValues()
        self.bullet = BulletClient(time_step=self.time_step)
        light = self.lighting
        a = light.direction
        # Every camera renders with the world's light (the floor's colour is measured with it).
        self.render = functools.partial(
            self.bullet.render,
            light_direction=(0.5 * math.cos(a), 0.5 * math.sin(a), 1.0),
            ambient=light.ambient,
            diffuse=light.diffuse,
        )
        try:
            self._build_static()
        except BaseException:
            self.bullet.close()
            raise

    # -- building ----------------------------------------------------------------------------

    def _build_static(self) -> None:
        paint = build_static(
            self.bullet, self.scene, self._pieces, self.floor_bounds, self.render, self.paint_floor
        )
        if paint is not None:
            self.floor_paint = paint

    @property
    def walls(self) -> Polygon | MultiPolygon:
        """The footprint of the walls and corridors [m]."""
        return self._walls

    @property
    def control_period(self) -> float:
        """Simulated time between control ticks [s]."""
        return self.control_every * self.time_step

    @property
    def floor_bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the floor [m]."""
        x0, y0, x1, y1 = shapely.union(self.scene.environment.boundary, self._walls).bounds
        return x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0

    def add_robot(
        self,
        spec: RobotSpec,
        pose: Iterable[float],
        *,
        name: str | None = None,
        noise: OdometryNoise | None = None,
        camera_noise: CameraValues | None = None,
    ) -> Robot:
        """Place a robot at ``pose`` ``(x, y, theta)`` [m, m, rad]; its odometry starts there.

        Parameters
        ----------
        spec : RobotSpec
            TOMMY, LILY or another.
        pose : (x, y, theta)
            Start pose in the world [m, m, rad] (may lie in a corridor).
        name : str, optional
            Body name; ``spec.name`` by default.
        noise : OdometryNoise, optional
            Odometry errors; none by default.
        camera_noise : visplan.conditions.CameraValues, optional
            The camera's imperfections (its random stream comes from the world's seed).
        """
        x, y, th = (float(v) for v in pose)
        if not all(math.isfinite(v) for v in (x, y, th)):
            raise SceneError(f"add_robot: pose {(x, y, th)} is not finite")
        name = name or spec.name
        if name in self.robots or name in self.bullet.bodies:
            raise SceneError(f"add_robot: a body called {name!r} exists already")
        robot = Robot(name, spec, (x, y, th), noise or OdometryNoise(), self._log)
        index = len(self.robots)
        robot._build(
            self.bullet,
            self._rng_for(index),
            self.floor_paint,
            render=self.render,
            camera_noise=camera_noise,
            camera_rng=np.random.default_rng([self.seed, index, 0xCA]),
        )
        self.robots[name] = robot
        return robot

    def add_person(
        self, path: PersonPath, *, name: str | None = None, outfit: Outfit | None = None
    ) -> Person:
        """Add a kinematic person walking ``path`` dressed in ``outfit`` (:mod:`sim.people`)."""
        name = name or f"person-{len(self.people)}"
        if name in self.people or name in self.bullet.bodies:
            raise SceneError(f"add_person: a body called {name!r} exists already")
        person = Person(name, path, outfit)
        person._build(self.bullet, self.time)
        self.people[name] = person
        return person

    def add_decoy(self, kind: str, pose: Iterable[float], *, name: str) -> str:
        """Place something that looks like LILY and stands still (a distractor, never the target).

        Parameters
        ----------
        kind : str
            ``"lily"``: a motionless copy of LILY (her body, her colours; a robot that is never
            driven). ``"block"``: a yellow drum of her base's size under a red lid of her
            disc's size, static.
        pose : (x, y, theta)
            [m, m, rad].
        name : str
            Body name.

        Returns
        -------
        str
            The body name.
        """
        from sim.robots import LILY

        x, y, th = (float(v) for v in pose)
        if name in self.robots or name in self.bullet.bodies:
            raise SceneError(f"add_decoy: a body called {name!r} exists already")
        if kind == "lily":
            self.add_robot(LILY, (x, y, th), name=name)
            return name
        if kind != "block":
            raise SceneError(f"add_decoy: unknown kind {kind!r} (lily, block)")
        base_h = LILY.clearance + LILY.base_height
        lid = next(p for p in LILY.parts if p.kind == "cylinder")
        lid_r, red = lid.size[0], lid.rgba
        self.bullet.add_compound(
            name,
            [
                Shape("cylinder", (LILY.radius, base_h), (0, 0, base_h / 2), LILY.colour),
                Shape("cylinder", (lid_r, 0.06), (0, 0, base_h + 0.03), red),
            ],
            position=(x, y, 0.0),
            yaw=th,
        )
        return name

    def _rng_for(self, index: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, index])

    def _log(self, robot: str, kind: str, **data: Any) -> None:
        self.events.append(Event(self.time, robot, kind, dict(data)))

    # -- time --------------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps (ticking behaviours on control ticks)."""
        for _ in range(n):
            if self.steps % self.control_every == 0:
                for robot in self.robots.values():
                    robot._sense_wheels()
                self._schedule.tick(self.time)
            self.bullet.step()
            self.steps += 1
            self.time = self.steps * self.time_step
            for person in self.people.values():
                person._move(self.time)
            for robot in self.robots.values():
                robot._sense_contacts(self.time)

    def spawn(self, behaviour: Behaviour) -> Behaviour:
        """Start a background behaviour (ticked on every control tick until it ends)."""
        self._schedule.add(behaviour)
        return behaviour

    def run(self, behaviour: Behaviour, timeout_s: float = 60.0) -> RunResult:
        """Run ``behaviour`` until it ends or ``timeout_s`` of simulated time pass.

        Returns
        -------
        RunResult
            Status ``succeeded``/``failed`` as the behaviour reported, or ``timeout`` (the
            behaviour is then halted: its robot stops).
        """
        start = self.time
        self.spawn(behaviour)
        deadline = start + float(timeout_s)
        while behaviour.status is Status.RUNNING and self.time < deadline - 1e-12:
            self.step()
        if behaviour.status is Status.RUNNING:
            self.cancel(behaviour)
            behaviour.finish(self.time, Status.TIMEOUT, f"timeout after {timeout_s:g} s")
        return RunResult(behaviour.status, behaviour.reason, start, self.time)

    def run_until(self, predicate: Callable[[], bool], timeout_s: float = 60.0) -> RunResult:
        """Step until ``predicate()`` is true (checked after every step) or the timeout."""
        start = self.time
        deadline = start + float(timeout_s)
        while not predicate():
            if self.time >= deadline - 1e-12:
                return RunResult(Status.TIMEOUT, f"timeout after {timeout_s:g} s", start, self.time)
            self.step()
        return RunResult(Status.SUCCEEDED, "condition met", start, self.time)

    def cancel(self, behaviour: Behaviour) -> None:
        """Stop ticking a behaviour and halt it."""
        self._schedule.remove(behaviour)
        behaviour.halt()

    @property
    def behaviours(self) -> tuple[Behaviour, ...]:
        """The behaviours being ticked."""
        return tuple(self._schedule.behaviours)

    # -- reset and lifetime ------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> None:
        """Rebuild everything from scratch (``resetSimulation``), robots at their start poses.

        Background behaviours are dropped and the event log cleared.
        """
        if seed is not None:
            self.seed = int(seed)
        self._schedule.clear()
        self.events.clear()
        self.time = 0.0
        self.steps = 0
        self.bullet.reset()
        self._build_static()
        for i, robot in enumerate(self.robots.values()):
            robot._build(
                self.bullet,
                self._rng_for(i),
                self.floor_paint,
                render=self.render,
                camera_noise=robot.camera.noise if robot.camera is not None else None,
                camera_rng=np.random.default_rng([self.seed, i, 0xCA]),
            )
        for person in self.people.values():
            person._build(self.bullet, 0.0)

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        self._schedule.clear()
        self.bullet.close()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return not self.bullet.connected

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        bullet = getattr(self, "bullet", None)
        if bullet is not None:
            bullet.close()

    # -- ground truth helpers (tests and reports only) ---------------------------------------

    def body_names(self) -> list[str]:
        """Names of all bodies in the simulation."""
        return list(self.bullet.bodies)

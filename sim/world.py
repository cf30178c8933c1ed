"""A PyBullet world built from any :class:`visplan.Scene` (paper section 6: the lab).

Building
--------
``World(scene, seed=0, time_step=1/240)`` creates its own PyBullet client (``p.DIRECT``) and
builds, from the scene alone:

- a plain grey floor (no checker texture: it floods Canny edge images);
- the walls: the band of width ``wall_thickness`` just outside the boundary, extruded to
  ``scene.wall_height``, with a gap at every door (``scene.doors``);
- a corridor beyond every door, ``corridor_length`` long and as wide as the door, walled on
  both sides and closed at its far end, so that a robot can wait outside;
- every obstacle (``scene.obstacles``, unmerged) extruded to its height and coloured by kind
  (:data:`visplan.drawing.scene.KIND_COLOURS`); non-convex footprints are split into convex
  pieces (constrained Delaunay triangles merged greedily while the union stays convex), one
  static body each, named ``"<obstacle>"`` or ``"<obstacle>#<i>"``.

Then ``world.add_robot(TOMMY, pose)`` returns a :class:`sim.robots.Robot` and
``world.add_person(path)`` a kinematic :class:`sim.people.Person`.

Time and behaviours
-------------------
``world.time`` is the simulated clock [s]; ``world.step()`` advances one physics step of
``time_step``. Every ``control_every``-th step is a *control tick* (``control_period`` =
``control_every * time_step``, 1/60 s by default): the odometry of every robot is updated from
its wheel angles, then every active behaviour is ticked (in the order they were started), then
the physics steps. After every physics step the people move and each robot's bumper is updated
from its contacts, so a bump is sensed on the first step of contact.

Behaviours (:mod:`sim.motion`) run in two ways:

- ``result = world.run(behaviour, timeout_s=60.0)`` runs one behaviour in the foreground until
  it ends or the timeout passes (then it is halted and the status is ``"timeout"``); background
  behaviours keep being ticked meanwhile. The :class:`RunResult` has ``status``, ``reason``,
  ``start``, ``end`` and ``duration`` [s].
- ``world.spawn(behaviour)`` starts a background behaviour (LILY's script, say) and returns it;
  read its ``status`` later. ``world.run_until(predicate, timeout_s)`` steps until
  ``predicate()`` is true.

Events (``world.events``: a list of :class:`Event` ``(t, robot, kind, data)``) are logged by
behaviours through ``robot.log(kind, ...)`` and by the sensors (``"bumped"``).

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
>>> from sim.motion import FollowPath, Rotate
>>> with World(load_scene("cornell_lab"), seed=1) as w:
...     tommy = w.add_robot(TOMMY, (1.8, 4.2, 0.0))
...     r = w.run(FollowPath(tommy, [(3.5, 4.2)]), timeout_s=30)
...     r = w.run(Rotate(tommy, 1.0), timeout_s=10)
>>> r.status
<Status.SUCCEEDED: 'succeeded'>
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from sim.bullet import BulletClient
from sim.motion import Behaviour, Status
from sim.people import Person, PersonPath
from sim.robots import Robot, RobotSpec
from sim.sensors import OdometryNoise
from visplan.drawing.scene import KIND_COLOURS
from visplan.errors import SceneError
from visplan.scene import Door, Scene

__all__ = ["Event", "RunResult", "World", "convex_pieces", "door_normal"]

FLOOR_RGBA = (0.78, 0.78, 0.76, 1.0)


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
    def ok(self) -> bool:
        """Whether the run succeeded."""
        return self.status is Status.SUCCEEDED


# -- geometry of the static world ------------------------------------------------------------


def _is_convex(poly: Polygon, tol: float = 1e-9) -> bool:
    return poly.convex_hull.area - poly.area <= tol * max(poly.area, 1e-12) + 1e-12


def convex_pieces(geom: Polygon | MultiPolygon, min_area: float = 1e-8) -> list[Polygon]:
    """Split a polygon (holes allowed) into convex polygons whose union is ``geom``.

    Constrained Delaunay triangulation, then a greedy merge of neighbours sharing an edge
    while their union stays convex (a Hertel-Mehlhorn style decomposition; not minimal, but
    few pieces for furniture footprints).
    """
    out: list[Polygon] = []
    polys = list(geom.geoms) if isinstance(geom, MultiPolygon) else [geom]
    for poly in polys:
        if poly.is_empty or poly.area <= min_area:
            continue
        poly = orient(poly.simplify(0.0), 1.0)
        if not poly.interiors and _is_convex(poly):
            out.append(poly)
            continue
        tris = [
            orient(t, 1.0)
            for t in shapely.constrained_delaunay_triangles(poly).geoms
            if t.area > min_area
        ]
        merged = True
        while merged:
            merged = False
            for i in range(len(tris)):
                for j in range(i + 1, len(tris)):
                    shared = tris[i].boundary.intersection(tris[j].boundary)
                    if shared.length <= 1e-9:
                        continue
                    union = shapely.union(tris[i], tris[j]).simplify(0.0)
                    if isinstance(union, Polygon) and _is_convex(union):
                        tris[i] = orient(union, 1.0)
                        del tris[j]
                        merged = True
                        break
                if merged:
                    break
        out.extend(tris)
    return out


def door_normal(scene: Scene, door: Door) -> tuple[float, float]:
    """Unit normal of a door pointing out of the room (into its corridor)."""
    (ax, ay), (bx, by) = door.a, door.b
    length = math.hypot(bx - ax, by - ay)
    n = ((by - ay) / length, -(bx - ax) / length)
    mx, my = door.midpoint
    probe = shapely.Point(
        mx + 1e-3 * scene.environment.scale * n[0], my + 1e-3 * scene.environment.scale * n[1]
    )
    if scene.environment.boundary.contains(probe):
        n = (-n[0], -n[1])
    return n


def _door_frame_rect(
    door: Door, n: tuple[float, float], depth0: float, depth1: float, half_width: float
) -> Polygon:
    """Rectangle across a door: from ``depth0`` to ``depth1`` along the outward normal."""
    mx, my = door.midpoint
    tx, ty = -n[1], n[0]
    pts = [
        (mx + n[0] * d + tx * w, my + n[1] * d + ty * w)
        for d, w in (
            (depth0, -half_width),
            (depth1, -half_width),
            (depth1, half_width),
            (depth0, half_width),
        )
    ]
    return orient(Polygon(pts), 1.0)


def wall_footprint(
    scene: Scene, wall_thickness: float, corridor_length: float
) -> Polygon | MultiPolygon:
    """The walls seen from above: the band outside the boundary, door gaps and corridors [m]."""
    boundary = scene.environment.boundary
    t = wall_thickness
    ring = boundary.buffer(t, join_style="mitre", mitre_limit=10.0)
    outer = [ring]
    inner = []
    for door in scene.doors:
        n = door_normal(scene, door)
        half = door.width / 2.0
        outer.append(_door_frame_rect(door, n, 0.0, t + corridor_length + t, half + t))
        inner.append(_door_frame_rect(door, n, -t, t + corridor_length, half))
    walls = shapely.union_all(outer).difference(shapely.union_all(inner) if inner else Polygon())
    walls = walls.difference(boundary)
    return walls.buffer(0)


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
        self.robots: dict[str, Robot] = {}
        self.people: dict[str, Person] = {}
        self.events: list[Event] = []
        self.time = 0.0
        self.steps = 0
        self._behaviours: list[Behaviour] = []
        self._walls = wall_footprint(scene, self.wall_thickness, self.corridor_length)
        self._pieces = self._static_pieces()
        self.bullet = BulletClient(time_step=self.time_step)
        try:
            self._build_static()
        except BaseException:
            self.bullet.close()
            raise

    # -- building ----------------------------------------------------------------------------

    def _static_pieces(self) -> list[tuple[str, list[Polygon], float, tuple[float, ...]]]:
        out: list[tuple[str, list[Polygon], float, tuple[float, ...]]] = []
        out.append(
            (
                "wall",
                convex_pieces(self._walls),
                self.scene.wall_height,
                (*KIND_COLOURS["wall"], 1.0),
            )
        )
        for ob in self.scene.obstacles:
            rgba = (*KIND_COLOURS.get(ob.kind, KIND_COLOURS["other"]), 1.0)
            out.append((ob.name, convex_pieces(ob.polygon), ob.height, rgba))
        return out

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

    def _build_static(self) -> None:
        b = self.bullet
        x0, y0, x1, y1 = self.floor_bounds
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        b.add_static_prism("floor", corners, -0.1, 0.0, lateral_friction=1.0)
        b.add_visual_prisms("visual:floor", [(corners, 0.0, 0.0)], FLOOR_RGBA, sides=False)
        by_colour: dict[tuple[float, ...], list[tuple[Any, float, float]]] = {}
        for name, pieces, height, rgba in self._pieces:
            for i, piece in enumerate(pieces):
                label = name if len(pieces) == 1 else f"{name}#{i}"
                coords = [(float(x), float(y)) for x, y in list(piece.exterior.coords)[:-1]]
                b.add_static_prism(label, coords, 0.0, height)
                by_colour.setdefault(rgba, []).append((coords, 0.0, height))
        for k, (rgba, prisms) in enumerate(by_colour.items()):
            b.add_visual_prisms(f"visual:{k}", prisms, rgba)  # type: ignore[arg-type]

    def add_robot(
        self,
        spec: RobotSpec,
        pose: Iterable[float],
        *,
        name: str | None = None,
        noise: OdometryNoise | None = None,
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
        """
        x, y, th = (float(v) for v in pose)
        if not all(math.isfinite(v) for v in (x, y, th)):
            raise SceneError(f"add_robot: pose {(x, y, th)} is not finite")
        name = name or spec.name
        if name in self.robots or name in self.bullet.bodies:
            raise SceneError(f"add_robot: a body called {name!r} exists already")
        robot = Robot(name, spec, (x, y, th), noise or OdometryNoise(), self._log)
        robot._build(self.bullet, self._rng_for(len(self.robots)))
        self.robots[name] = robot
        return robot

    def add_person(self, path: PersonPath, *, name: str | None = None) -> Person:
        """Add a kinematic person walking ``path`` (see :mod:`sim.people`)."""
        name = name or f"person-{len(self.people)}"
        if name in self.people or name in self.bullet.bodies:
            raise SceneError(f"add_person: a body called {name!r} exists already")
        person = Person(name, path)
        person._build(self.bullet, self.time)
        self.people[name] = person
        return person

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
                for behaviour in list(self._behaviours):
                    if behaviour.tick(self.time) is not Status.RUNNING:
                        self._behaviours.remove(behaviour)
            self.bullet.step()
            self.steps += 1
            self.time = self.steps * self.time_step
            for person in self.people.values():
                person._move(self.time)
            for robot in self.robots.values():
                robot._sense_contacts(self.time)

    def spawn(self, behaviour: Behaviour) -> Behaviour:
        """Start a background behaviour (ticked on every control tick until it ends)."""
        self._behaviours.append(behaviour)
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
        if behaviour in self._behaviours:
            self._behaviours.remove(behaviour)
        behaviour.halt()

    @property
    def behaviours(self) -> tuple[Behaviour, ...]:
        """The behaviours being ticked."""
        return tuple(self._behaviours)

    # -- reset and lifetime ------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> None:
        """Rebuild everything from scratch (``resetSimulation``), robots at their start poses.

        Background behaviours are dropped and the event log cleared.
        """
        if seed is not None:
            self.seed = int(seed)
        self._behaviours.clear()
        self.events.clear()
        self.time = 0.0
        self.steps = 0
        self.bullet.reset()
        self._build_static()
        for i, robot in enumerate(self.robots.values()):
            robot._build(self.bullet, self._rng_for(i))
        for person in self.people.values():
            person._build(self.bullet, 0.0)

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        self._behaviours.clear()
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

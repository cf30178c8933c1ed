"""The conditions of one run, drawn from its seed within the ranges its scenario sets.

A scenario file may give a range ``[low, high]`` wherever a value may vary (LILY's start time
and speed, people's start times and heights, the camera's noise and the light) and spreads
around TOMMY's start and LILY's start and stop. :func:`draw_conditions` turns a scenario and a
seed into one concrete :class:`RunConditions`: the same scenario and seed always give the
same conditions, on any machine, and each value has its own random stream (keyed by what it
is, e.g. ``"people/visitor/start_time"``), so adding a person to a file does not change what
the others draw.

Pure: no simulator. The simulator builds the world from these values; the run report records
them (:meth:`RunConditions.to_dict`).

Frames and units: world frame, metres, radians, seconds.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from shapely.geometry import Point

from visplan.scenario import COLOURS, Scenario
from visplan.scene import Door, Scene
from visplan.schema import Span

__all__ = [
    "CameraValues",
    "LightingValues",
    "PersonValues",
    "RunConditions",
    "door_normal",
    "draw_conditions",
    "nearest_door",
]

Pose = tuple[float, float, float]
RGB = tuple[float, float, float]

#: The distance [m] LILY starts beyond the door when the scenario does not say.
DEFAULT_LILY_DEPTH = 1.0

#: Colours a ``random`` outfit is drawn from: every named colour, LILY's own included.
OUTFIT_COLOURS = tuple(COLOURS)


@dataclass(frozen=True)
class PersonValues:
    """One person's drawn values: start time [s], shirt and trousers colours, height [m]."""

    name: str
    start_time: float
    shirt: RGB
    trousers: RGB
    height: float


@dataclass(frozen=True)
class CameraValues:
    """The camera's imperfections for this run (see :class:`visplan.scenario.CameraNoise`)."""

    sigma: float = 0.0
    gain: float = 1.0
    bias: float = 0.0
    blur: float = 0.0
    flicker: float = 0.0

    @property
    def clean(self) -> bool:
        """No imperfection at all (the camera's image is the renderer's)."""
        return (self.sigma, self.gain, self.bias, self.blur, self.flicker) == (0, 1, 0, 0, 0)


@dataclass(frozen=True)
class LightingValues:
    """The light for this run: ambient and diffuse coefficients, azimuth [rad]."""

    ambient: float = 0.6
    diffuse: float = 0.4
    direction: float = -0.6435


@dataclass(frozen=True)
class RunConditions:
    """Everything a seed decides about one run.

    Attributes
    ----------
    seed : int
    tommy_start : (x, y, theta)
        TOMMY's start pose [m, m, rad].
    lily_start : (x, y, theta) or None
        LILY's start pose (None: she never comes).
    lily_start_time, lily_speed : float or None
        When she sets off [s] and her speed [m/s].
    lily_enter : float or None
        The distance she drives in [m] (to her stop point).
    lily_stop : (x, y) or None
        Her stop point [m].
    people : tuple of PersonValues
    camera : CameraValues
    lighting : LightingValues
    """

    seed: int
    tommy_start: Pose
    lily_start: Pose | None
    lily_start_time: float | None
    lily_speed: float | None
    lily_enter: float | None
    lily_stop: tuple[float, float] | None
    people: tuple[PersonValues, ...]
    camera: CameraValues
    lighting: LightingValues

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready values (for the run report)."""
        return asdict(self)


def _stream(seed: int, label: str) -> np.random.Generator:
    """The random stream of one drawn value: independent of every other label's."""
    return np.random.default_rng([int(seed), 0x5CE7, zlib.crc32(label.encode("utf-8"))])


def _draw(value: float | Span, seed: int, label: str) -> float:
    if isinstance(value, Span):
        return value.draw(_stream(seed, label))
    return float(value)


def door_normal(scene: Scene, door: Door) -> tuple[float, float]:
    """Unit normal of a door pointing out of the room (into its corridor)."""
    (ax, ay), (bx, by) = door.a, door.b
    length = math.hypot(bx - ax, by - ay)
    n = ((by - ay) / length, -(bx - ax) / length)
    mx, my = door.midpoint
    step = 1e-3 * scene.environment.scale
    if scene.environment.boundary.contains(Point(mx + step * n[0], my + step * n[1])):
        n = (-n[0], -n[1])
    return n


def nearest_door(scene: Scene, goal: str) -> Door:
    """The door nearest the goal region's centroid."""
    c = scene.region(goal).centroid
    return min(scene.doors, key=lambda d: math.dist(d.midpoint, (c.x, c.y)))


def _tommy_start(scenario: Scenario, seed: int, radius: float) -> Pose:
    from visplan.motion import DiscChecker

    x, y, th = scenario.tommy_start
    spread = scenario.tommy.start_spread
    turn = scenario.tommy.heading_spread
    rng = _stream(seed, "tommy/start")
    if turn > 0:
        th = math.remainder(th + turn * (2.0 * rng.random() - 1.0), 2.0 * math.pi)
    if spread <= 0:
        return (x, y, th)
    check = DiscChecker(scenario.scene.environment, radius)
    for _ in range(200):  # a drawn start whose disc is not free is drawn again
        r = spread * math.sqrt(rng.random())
        a = 2.0 * math.pi * rng.random()
        px, py = x + r * math.cos(a), y + r * math.sin(a)
        if check.disc_free(px, py):
            return (px, py, th)
    return (x, y, th)


def _lily(scenario: Scenario, seed: int) -> tuple[Any, ...]:
    lily = scenario.lily
    if lily is None:
        return (None, None, None, None, None)
    scene = scenario.scene
    goal = scene.region(scenario.goal).centroid
    door = nearest_door(scene, scenario.goal) if scene.doors else None
    if lily.start is not None:
        sx, sy, th = lily.start
    else:
        assert door is not None
        n = door_normal(scene, door)
        mx, my = door.midpoint
        sx, sy = mx + DEFAULT_LILY_DEPTH * n[0], my + DEFAULT_LILY_DEPTH * n[1]
        th = math.atan2(-n[1], -n[0])
    if lily.lateral_spread > 0:
        side = (-math.sin(th), math.cos(th))
        room = lily.lateral_spread
        if door is not None:  # she must still fit through the door: keep 0.25 m to its posts
            room = min(room, max(0.0, 0.5 * door.width - 0.25))
        u = room * (2.0 * _stream(seed, "lily/lateral").random() - 1.0)
        sx, sy = sx + u * side[0], sy + u * side[1]
    if lily.enter is not None:
        enter = float(lily.enter)
    else:
        enter = (goal.x - sx) * math.cos(th) + (goal.y - sy) * math.sin(th)
    if lily.stop_spread > 0:
        enter += lily.stop_spread * (2.0 * _stream(seed, "lily/stop").random() - 1.0)
    enter = max(enter, 0.05)
    stop = (sx + enter * math.cos(th), sy + enter * math.sin(th))
    start_time = _draw(lily.start_time, seed, "lily/start_time")
    speed = _draw(lily.speed, seed, "lily/speed")
    return ((sx, sy, th), start_time, speed, enter, stop)


def _outfit(clothing: Any, seed: int, label: str) -> tuple[RGB, RGB]:
    if clothing == "default":
        c = COLOURS["grey-green"]
        return c, c
    if clothing == "lily":
        return COLOURS["lily-red"], COLOURS["lily-yellow"]
    if clothing == "random":
        rng = _stream(seed, label)
        shirt = OUTFIT_COLOURS[int(rng.integers(len(OUTFIT_COLOURS)))]
        trousers = OUTFIT_COLOURS[int(rng.integers(len(OUTFIT_COLOURS)))]
        return COLOURS[shirt], COLOURS[trousers]
    shirt_rgb, trousers_rgb = clothing
    return tuple(shirt_rgb), tuple(trousers_rgb)


def draw_conditions(
    scenario: Scenario, seed: int | None = None, *, robot_radius: float = 0.23
) -> RunConditions:
    """The conditions of one run of ``scenario`` with ``seed`` (the scenario's by default).

    Parameters
    ----------
    scenario : Scenario
    seed : int, optional
    robot_radius : float
        TOMMY's disc [m]: a start drawn from the spread must leave it free.

    Examples
    --------
    >>> from visplan.scenario import load_scenario
    >>> s = load_scenario("lab_west")
    >>> a, b = draw_conditions(s, 3), draw_conditions(s, 3)
    >>> a == b, a.tommy_start == s.tommy_start or s.tommy.start_spread > 0
    (True, True)
    """
    seed = scenario.seed if seed is None else int(seed)
    start, t0, speed, enter, stop = _lily(scenario, seed)
    people = []
    for p in scenario.people:
        label = f"people/{p.name}"
        shirt, trousers = _outfit(p.clothing, seed, f"{label}/clothing")
        people.append(
            PersonValues(
                name=p.name,
                start_time=_draw(p.start_time, seed, f"{label}/start_time"),
                shirt=shirt,
                trousers=trousers,
                height=_draw(p.height, seed, f"{label}/height"),
            )
        )
    cam = scenario.noise.camera
    light = scenario.noise.lighting
    return RunConditions(
        seed=seed,
        tommy_start=_tommy_start(scenario, seed, robot_radius),
        lily_start=start,
        lily_start_time=t0,
        lily_speed=speed,
        lily_enter=enter,
        lily_stop=stop,
        people=tuple(people),
        camera=CameraValues(
            sigma=_draw(cam.sigma, seed, "camera/sigma"),
            gain=_draw(cam.gain, seed, "camera/gain"),
            bias=_draw(cam.bias, seed, "camera/bias"),
            blur=_draw(cam.blur, seed, "camera/blur"),
            flicker=float(cam.flicker),
        ),
        lighting=LightingValues(
            ambient=_draw(light.ambient, seed, "lighting/ambient"),
            diffuse=_draw(light.diffuse, seed, "lighting/diffuse"),
            direction=_draw(light.direction, seed, "lighting/direction"),
        ),
    )

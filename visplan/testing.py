"""Helpers for tests and benchmarks: seeded random environments, geometry comparison, and the
synthetic camera images the vision tests and benchmarks draw.

These generate the random scenes the test oracles and the benchmarks run on: rectangular and
L-shaped rooms, convex and non-convex obstacles, a target that lies in free space; and LILY and a
person drawn into an RGB image (:func:`draw_lily`, :func:`draw_person`).
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from visplan.environment import Environment

__all__ = [
    "LILY_RED",
    "LILY_YELLOW",
    "PERSON_GREEN",
    "assert_geometries_close",
    "draw_lily",
    "draw_person",
    "random_environment",
    "random_polygon",
    "random_target",
    "scattered_scene",
]


def random_polygon(
    rng: np.random.Generator,
    centre: tuple[float, float],
    radius: float,
    n_vertices: int,
    *,
    convex: bool = True,
) -> Polygon:
    """A random simple polygon around ``centre`` [m] that fits in a disc of ``radius`` [m].

    Convex: ``n_vertices`` points on a circle at random angles. Non-convex: a star-shaped polygon
    with random radii in ``[0.35, 1] * radius`` (simple by construction: angles are sorted).
    """
    n = max(3, int(n_vertices))
    angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    # Keep the angular gaps from collapsing so that vertices stay distinct.
    gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * math.pi]]))
    # A star-shaped polygon around its centre is simple only while every angular gap is below
    # pi; a convex one needs that for the centre to stay inside too.
    if gaps.min() < 1e-3 or gaps.max() > math.pi * 0.95:
        angles = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False) + rng.uniform(0, 2 * math.pi)
    if convex:
        radii = np.full(n, radius)
    else:
        radii = radius * rng.uniform(0.35, 1.0, n)
        radii[::2] = radius  # alternate so that reflex vertices really occur
    xs = centre[0] + radii * np.cos(angles)
    ys = centre[1] + radii * np.sin(angles)
    return Polygon(np.column_stack([xs, ys]))


def _room(rng: np.random.Generator, shape: str, width: float, height: float) -> Polygon:
    if shape == "rect":
        return box(0.0, 0.0, width, height)
    if shape == "L":
        cx = width * rng.uniform(0.45, 0.7)
        cy = height * rng.uniform(0.45, 0.7)
        return Polygon([(0, 0), (width, 0), (width, cy), (cx, cy), (cx, height), (0, height)])
    raise ValueError(f"room shape {shape!r} is not recognized (valid: 'rect', 'L')")


def random_environment(
    seed: int | np.random.Generator,
    *,
    n_obstacles: int = 20,
    vertices_per_obstacle: int = 5,
    room: str = "rect",
    size: tuple[float, float] = (20.0, 15.0),
    nonconvex_fraction: float = 0.3,
    keep_clear: BaseGeometry | None = None,
) -> Environment:
    """A seeded random environment.

    Parameters
    ----------
    seed
        Seed or generator; the same seed gives the same environment.
    n_obstacles
        How many obstacles to try to place (overlapping ones merge, so ``len(env.obstacles)`` can
        be smaller).
    vertices_per_obstacle
        Vertices of each obstacle (at least 3); total n is about ``n_obstacles * this + 4``.
    room
        ``"rect"`` or ``"L"`` (an L-shaped, non-convex room).
    size
        Room width and height [m].
    nonconvex_fraction
        Fraction of the obstacles that are star-shaped non-convex polygons.
    keep_clear
        A geometry that no obstacle may come within 0.05 m of (for example the target).
    """
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    w, h = size
    boundary = _room(rng, room, w, h)
    inner = boundary.buffer(-0.05 * min(w, h) / 10.0)
    clear = keep_clear.buffer(0.05) if keep_clear is not None else None
    # Obstacle size scales so that the free area stays comparable as the count grows.
    r_max = 0.35 * math.sqrt(w * h / max(n_obstacles, 1)) / 1.2
    obstacles: list[Polygon] = []
    attempts = 0
    while len(obstacles) < n_obstacles and attempts < 50 * n_obstacles + 100:
        attempts += 1
        x0, y0, x1, y1 = inner.bounds
        c = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        r = rng.uniform(0.3, 1.0) * r_max
        poly = random_polygon(
            rng, c, r, vertices_per_obstacle, convex=rng.random() >= nonconvex_fraction
        )
        if not inner.contains(poly) or (clear is not None and poly.intersects(clear)):
            continue
        obstacles.append(poly)
    return Environment(boundary, obstacles)


def random_target(
    rng: np.random.Generator, env: Environment, radius: float = 0.5, n_vertices: int = 5
) -> Polygon | None:
    """A random convex target polygon in the free space of ``env``, or None if none was found."""
    x0, y0, x1, y1 = env.bounds
    for _ in range(500):
        c = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        poly = random_polygon(rng, c, radius, n_vertices, convex=True)
        if env.free_space.buffer(-1e-6).contains(poly):
            return poly
    return None


def assert_geometries_close(a: BaseGeometry, b: BaseGeometry, tolerance: float = 1e-7) -> None:
    """Assert that two polygonal geometries cover the same area up to ``tolerance`` [m^2].

    The symmetric difference's area is compared, so vertex order and orientation do not matter.
    """
    sym = unary_union([a.difference(b), b.difference(a)])
    if sym.area > tolerance:
        raise AssertionError(
            f"geometries differ by {sym.area:.3g} m^2 (areas {a.area:.6g} and {b.area:.6g})"
        )


def scattered_scene(
    n_vertices: int, seed: int = 0, *, vertices_per_obstacle: int = 10
) -> tuple[list[list[float]], list[list[list[float]]], Polygon]:
    """A large random map as raw input: ``(boundary, obstacles, target)`` for benchmarks.

    About ``n_vertices`` obstacle vertices in convex obstacles scattered uniformly over a room
    that grows with their number (the density of a 20 x 15 m room with 10 obstacles); they may
    overlap (the environment merges them). The target, a 0.6 m square at the centre, is kept
    clear. Unlike :func:`random_environment` nothing is rejected, so 100k vertices take about
    a second to draw.
    """
    rng = np.random.default_rng(seed)
    n_obstacles = max(1, round(n_vertices / vertices_per_obstacle))
    side = 20.0 * math.sqrt(n_obstacles / 10.0)
    w, h = side, 0.75 * side
    target = box(w / 2 - 0.3, h / 2 - 0.3, w / 2 + 0.3, h / 2 + 0.3)
    r_max = 0.35 * math.sqrt(w * h / n_obstacles) / 1.2
    cx = rng.uniform(r_max + 0.1, w - r_max - 0.1, n_obstacles)
    cy = rng.uniform(r_max + 0.1, h - r_max - 0.1, n_obstacles)
    radius = rng.uniform(0.3, 1.0, n_obstacles) * r_max
    far = np.hypot(cx - w / 2, cy - h / 2) > radius + 0.6
    ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, (n_obstacles, vertices_per_obstacle)), axis=1)
    gaps = np.diff(np.concatenate([ang, ang[:, :1] + 2.0 * math.pi], axis=1), axis=1)
    even = (gaps.min(axis=1) < 1e-3) | (gaps.max(axis=1) > 0.95 * math.pi)
    ang[even] = np.linspace(0.0, 2.0 * math.pi, vertices_per_obstacle, endpoint=False)
    xs = cx[:, None] + radius[:, None] * np.cos(ang)
    ys = cy[:, None] + radius[:, None] * np.sin(ang)
    obstacles = np.stack([xs, ys], axis=-1)[far].tolist()
    boundary = [[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]]
    return boundary, obstacles, target


#: LILY's colours as the synthetic frames draw them (RGB): her base, and her mast and disc.
LILY_YELLOW = (242, 199, 25)
LILY_RED = (204, 20, 20)
#: A person's clothes in the synthetic frames (RGB).
PERSON_GREEN = (70, 110, 80)


def draw_lily(img: np.ndarray, ref: tuple[int, int], scale: float = 1.0) -> None:
    """Draw LILY seen from the side into the RGB image ``img`` (in place): a yellow base, a red
    mast, a red disc. ``ref`` is where the mast meets the base [px]; ``scale`` 1.0 is her size
    at 4 m from a 320x240 camera (about 30 x 40 px)."""
    import cv2

    cx, cy = ref

    def p(x: float, y: float) -> tuple[int, int]:
        return (round(cx + x * scale), round(cy + y * scale))

    cv2.rectangle(img, p(-12, 0), p(12, 17), LILY_YELLOW, -1)
    cv2.ellipse(img, p(0, 17), (round(12 * scale), round(3 * scale)), 0, 0, 180, LILY_YELLOW, -1)
    cv2.rectangle(img, p(-1.5, -16), p(1.5, 0), LILY_RED, -1)
    cv2.rectangle(img, p(-15, -20), p(15, -16), LILY_RED, -1)


def draw_person(img: np.ndarray, ref: tuple[int, int], scale: float = 1.0) -> None:
    """Draw a person into ``img`` (in place): a tall green column standing on ``ref`` [px] and
    a head, at the same scale as :func:`draw_lily`."""
    import cv2

    cx, cy = ref
    s = scale
    top, bottom = (round(cx - 15 * s), round(cy - 60 * s)), (round(cx + 15 * s), round(cy + 20 * s))
    cv2.rectangle(img, top, bottom, PERSON_GREEN, -1)
    cv2.circle(img, (round(cx), round(cy - 68 * s)), round(8 * s), (220, 175, 140), -1)

"""Seeded random scenes with goals that are not convex, and obstacles in their notches.

Shared by the tests of complete visibility over such goals and its benchmark: a rectangular or
L-shaped room, a goal shaped as an L, a U, a zigzag or a random star (turned at random), a
small target body (convex or not) in its body frame, obstacles scattered around and, in most
scenes, a few inside the hull of the swept area, in the goal's notches.
"""

from __future__ import annotations

import math

import numpy as np
from oracles_notch import swept_outline
from shapely import affinity
from shapely.geometry import Polygon, box

import visplan
from visplan.convex_pieces import is_convex
from visplan.testing import random_polygon

KINDS = ("L", "U", "zigzag", "star")


def notched_goal(rng: np.random.Generator, kind: str, size: float) -> Polygon:
    """A goal that is not convex, about ``size`` [m] across, centred near the origin."""
    a = size
    t = rng.uniform(0.2, 0.45) * a  # arm width
    if kind == "L":
        pts = [(0, 0), (a, 0), (a, t), (t, t), (t, a * rng.uniform(0.6, 1.2)), (0, a * 0.9)]
    elif kind == "U":
        h = a * rng.uniform(0.6, 1.1)
        pts = [(0, 0), (a, 0), (a, h), (a - t, h), (a - t, t), (t, t), (t, h), (0, h)]
    elif kind == "zigzag":
        pts = [(0, 0), (a, 0), (a, t), (0.6 * a, t), (0.6 * a, 2 * t), (0.2 * a, 2 * t)]
        pts += [(0.2 * a, 3 * t), (0, 3 * t)]
    else:
        while True:
            g = random_polygon(rng, (a / 2, a / 2), a / 2, int(rng.integers(5, 11)), convex=False)
            if g.is_valid and not is_convex(g):
                break
        pts = list(g.exterior.coords)[:-1]
    g = Polygon(pts)
    g = affinity.rotate(g, float(rng.uniform(0, 360)), origin="centroid")
    c = g.centroid
    return affinity.translate(g, -c.x, -c.y)


def notch_scene(seed: int) -> tuple[visplan.Environment, Polygon, Polygon, Polygon]:
    """``(env, body, goal, sweep)``: ``sweep = CH(body) (+) goal``, in free space."""
    rng = np.random.default_rng(seed)
    kind = KINDS[seed % len(KINDS)]
    w, h = rng.uniform(10.0, 18.0), rng.uniform(8.0, 13.0)
    room: Polygon = box(0, 0, w, h)
    if seed % 3 == 1:
        cx, cy = w * rng.uniform(0.55, 0.75), h * rng.uniform(0.55, 0.75)
        room = Polygon([(0, 0), (w, 0), (w, cy), (cx, cy), (cx, h), (0, h)])
    body = random_polygon(
        rng, (0.0, 0.0), rng.uniform(0.1, 0.35), int(rng.integers(3, 7)), convex=seed % 5 != 0
    )
    if not body.is_valid:
        body = body.convex_hull
    for _ in range(200):
        goal0 = notched_goal(rng, kind, rng.uniform(1.5, 4.0))
        x0, y0, x1, y1 = room.bounds
        goal = affinity.translate(goal0, rng.uniform(x0 + 2, x1 - 2), rng.uniform(y0 + 2, y1 - 2))
        sweep = swept_outline(body, goal)
        if room.buffer(-0.3).contains(sweep):
            break
    else:
        raise AssertionError(f"no goal fits in the room for seed {seed}")
    clear = sweep.buffer(0.05)
    obstacles: list[Polygon] = []
    # Obstacles in the notches: inside the hull of the sweep, away from the sweep itself.
    notch = sweep.convex_hull.difference(sweep.buffer(0.08))
    n_notch = int(rng.integers(0, 4)) if seed % 4 else 0
    for _ in range(200):
        if len(obstacles) >= n_notch or notch.area < 1e-3:
            break
        bx0, by0, bx1, by1 = notch.bounds
        c = (rng.uniform(bx0, bx1), rng.uniform(by0, by1))
        ob = random_polygon(rng, c, rng.uniform(0.05, 0.3), int(rng.integers(3, 7)), convex=True)
        if notch.contains(ob) and not any(ob.intersects(o) for o in obstacles):
            obstacles.append(ob)
    n_more = int(rng.integers(3, 25))
    inner = room.buffer(-0.05)
    for _ in range(50 * n_more):
        if len(obstacles) >= n_notch + n_more:
            break
        x0, y0, x1, y1 = inner.bounds
        c = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        r = rng.uniform(0.15, 1.0) * 0.4 * math.sqrt(w * h / n_more)
        ob = random_polygon(rng, c, r, int(rng.integers(3, 8)), convex=rng.random() > 0.35)
        if ob.is_valid and inner.contains(ob) and not ob.intersects(clear):
            obstacles.append(ob)
    return visplan.Environment(room, obstacles), body, goal, sweep

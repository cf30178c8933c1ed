"""Seeded random scenes in which obstacles touch at points (pinch points), and a target.

Shared by the pinch-point tests and the benchmark. Each scene has one to three contacts of
these kinds, built with the contact point's coordinates shared exactly:

* ``corner``: two convex obstacles touching vertex to vertex, their wedges roughly opposite, so
  lines pass from one free wedge to the other through the point;
* ``edge``: a vertex of one obstacle on an edge of another;
* ``wall``: an obstacle's vertex at the reflex corner of an L-shaped room;
* ``pocket``: four walls around a pocket of free space that meets the outside at one corner.

Then random obstacles elsewhere (clear of the contacts), and a target in a free wedge of the
first contact, so that the placements behind the point, in the other wedge, are the ones a
sight line through the point would wrongly reach. Every seventh scene's target touches the
contact with a vertex.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.testing import random_polygon

KINDS = ("corner", "edge", "wall", "pocket")


def wedge_polygon(
    rng: np.random.Generator, c: tuple[float, float], lo: float, hi: float, size: float
) -> Polygon:
    """A convex polygon with a vertex exactly at ``c`` whose wedge there is ``[lo, hi]``."""
    r1, r2 = rng.uniform(0.5, 1.0, 2) * size
    p1 = (c[0] + r1 * math.cos(lo), c[1] + r1 * math.sin(lo))
    p2 = (c[0] + r2 * math.cos(hi), c[1] + r2 * math.sin(hi))
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    # A far vertex between the two sides keeps the polygon convex while it stays inside the
    # lines through p1 and p2 at right angles to the sides.
    tri = Polygon([c, p1, p2])
    rm = max(r1, r2) * rng.uniform(1.05, 1.4)
    pm = (c[0] + rm * math.cos(mid), c[1] + rm * math.sin(mid))
    quad = Polygon([c, p1, pm, p2])
    if rng.random() < 0.4 or half > 1.3 or quad.convex_hull.area - quad.area > 1e-12:
        return tri
    return quad


def _contact(rng, kind, c, size):
    """Obstacles touching at ``c`` and the free wedges ``[(lo, hi), ...]`` around it."""
    a = float(rng.uniform(0, 2 * math.pi))
    if kind == "corner":
        wa = float(rng.uniform(0.5, 2.2))
        wb = float(rng.uniform(0.5, 2.2))
        # B's wedge near the opposite of A's, with room on both sides.
        room = 2 * math.pi - wa - wb
        s1 = float(rng.uniform(0.25, 0.75)) * room
        b = a + wa + s1
        obs = [wedge_polygon(rng, c, a, a + wa, size), wedge_polygon(rng, c, b, b + wb, size)]
        return obs, [(a + wa, b), (b + wb, a + 2 * math.pi)]
    if kind == "edge":
        # The edge runs along an axis, so that the contact lies on it exactly.
        a = float(rng.integers(0, 4)) * math.pi / 2
        d = (round(math.cos(a)), round(math.sin(a)))
        n = (-d[1], d[0])
        L = size * float(rng.uniform(0.8, 1.5))
        t = float(rng.uniform(0.3, 0.7))
        p0 = (c[0] - t * L * d[0], c[1] - t * L * d[1])
        p1 = (c[0] + (1 - t) * L * d[0], c[1] + (1 - t) * L * d[1])
        depth = size * float(rng.uniform(0.3, 0.8))
        flat = Polygon([p0, p1, (p1[0] - depth * n[0], p1[1] - depth * n[1]),
                        (p0[0] - depth * n[0], p0[1] - depth * n[1])])  # fmt: skip
        lo = a + float(rng.uniform(0.3, 1.2))
        hi = lo + float(rng.uniform(0.4, math.pi - (lo - a) - 0.3))
        return [flat, wedge_polygon(rng, c, lo, hi, size)], [(a, lo), (hi, a + math.pi)]
    raise ValueError(kind)


def pinch_scene(seed: int) -> tuple[visplan.Environment, Polygon, list[tuple[float, float]]]:
    """``(env, target, contacts)``: ``contacts`` are the points where obstacles touch."""
    rng = np.random.default_rng(seed)
    kind = KINDS[seed % len(KINDS)]
    w, h = float(rng.uniform(10.0, 16.0)), float(rng.uniform(8.0, 12.0))
    room: Polygon = box(0, 0, w, h)
    obstacles: list[Polygon] = []
    contacts: list[tuple[float, float]] = []
    wedges: list[tuple[float, float]] = []
    if kind == "wall":
        cx, cy = w * float(rng.uniform(0.5, 0.7)), h * float(rng.uniform(0.5, 0.7))
        room = Polygon([(0, 0), (w, 0), (w, cy), (cx, cy), (cx, h), (0, h)])
        c = (cx, cy)
        # The free directions at the reflex corner run from pi/2 (up the inner wall) round
        # to 2 pi (along the other one); the obstacle takes a wedge in the middle.
        lo = math.pi / 2 + float(rng.uniform(0.4, 1.6))
        # A convex obstacle: its wedge at the corner narrower than pi.
        hi = lo + float(rng.uniform(0.4, min(2 * math.pi - lo - 0.4, math.pi - 0.3)))
        for _ in range(200):
            ob = wedge_polygon(rng, c, lo, hi, float(rng.uniform(0.8, 2.0)))
            if room.covers(ob):
                break
        assert room.covers(ob), seed
        obstacles.append(ob)
        contacts.append(c)
        wedges = [(math.pi / 2, lo), (hi, 2 * math.pi)]
    elif kind == "pocket":
        x0, y0 = float(rng.uniform(2, w - 7)), float(rng.uniform(2, h - 6))
        s, t = float(rng.uniform(3, 4.5)), float(rng.uniform(0.3, 0.6))
        # Bottom, left, top, and a right wall that starts where the bottom's corner is.
        obstacles += [
            box(x0, y0, x0 + s - t, y0 + 2 * t),
            box(x0, y0, x0 + t, y0 + s),
            box(x0, y0 + s - t, x0 + s, y0 + s),
            box(x0 + s - t, y0 + 2 * t, x0 + s, y0 + s - t),
        ]
        c = (x0 + s - t, y0 + 2 * t)
        contacts.append(c)
        wedges = [(-math.pi / 2, 0.0), (math.pi / 2, math.pi)]  # outside (below-right), pocket
    n_contacts = 1 if kind in ("wall", "pocket") else int(rng.integers(1, 4))
    for _ in range(200):
        if len(contacts) >= n_contacts:
            break
        size = float(rng.uniform(0.6, 2.0))
        m = size + 0.5
        c = (float(rng.uniform(m, w - m)), float(rng.uniform(m, h - m)))
        obs, free = _contact(rng, kind, c, size)
        if not all(room.buffer(-0.1).contains(o) and o.is_valid for o in obs):
            continue
        if any(o.distance(q) < 0.3 for o in obs for q in obstacles):
            continue
        obstacles += obs
        contacts.append(c)
        if not wedges:
            wedges = free
    assert contacts, seed
    # The target, in one free wedge of the first contact.
    c0 = contacts[0]
    target = None
    for _ in range(500):
        lo, hi = wedges[int(rng.integers(0, len(wedges)))]
        if hi - lo < 0.3:
            continue
        phi = float(rng.uniform(lo + 0.1, hi - 0.1))
        if seed % 7 == 0:
            # A vertex at the contact: the target lies in the wedge, touching the point.
            r = float(rng.uniform(0.2, 0.6))
            half = min(0.5 * (hi - lo) - 0.05, 0.6)
            t0, t1 = phi - half * 0.8, phi + half * 0.8
            cand = Polygon([c0, (c0[0] + r * math.cos(t0), c0[1] + r * math.sin(t0)),
                            (c0[0] + r * math.cos(t1), c0[1] + r * math.sin(t1))])  # fmt: skip
        else:
            dist = float(rng.uniform(0.6, 3.0))
            centre = (c0[0] + dist * math.cos(phi), c0[1] + dist * math.sin(phi))
            rad = float(rng.uniform(0.1, 0.5)) * min(1.0, dist * math.sin(min(phi - lo, hi - phi)))
            cand = random_polygon(rng, centre, max(rad, 0.05), int(rng.integers(3, 7)),
                                  convex=rng.random() < 0.6)  # fmt: skip
        inside = room.covers(cand) if seed % 7 == 0 else room.buffer(-0.05).contains(cand)
        if not cand.is_valid or not inside:
            continue
        if any(cand.intersection(o).area > 1e-12 for o in obstacles):
            continue
        if seed % 7 != 0 and any(cand.distance(o) < 0.02 for o in obstacles):
            continue
        target = cand
        break
    assert target is not None, seed
    # Random obstacles elsewhere, clear of the contacts and of the target.
    keep = [Point(q).buffer(0.6) for q in contacts] + [target.buffer(0.3)]
    n_more = int(rng.integers(2, 15))
    placed = 0
    for _ in range(50 * n_more):
        if placed >= n_more:
            break
        cc = (float(rng.uniform(0, w)), float(rng.uniform(0, h)))
        ob = random_polygon(rng, cc, float(rng.uniform(0.2, 0.9)), int(rng.integers(3, 8)),
                            convex=rng.random() > 0.3)  # fmt: skip
        if not ob.is_valid or not room.buffer(-0.1).contains(ob):
            continue
        if any(ob.intersects(k) for k in keep) or any(ob.distance(o) < 0.05 for o in obstacles):
            continue
        obstacles.append(ob)
        placed += 1
    return visplan.Environment(room, obstacles), target, contacts

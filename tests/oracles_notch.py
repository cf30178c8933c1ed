"""Oracles for complete visibility over a goal of any shape, written without convex pieces.

A sensor at ``p`` sees a target ``A`` (its hull ``K = CH(A)``, as for a stationary target)
wherever its reference point is in the goal ``G`` iff every segment from ``p`` to a point of
``S = K (+) G`` (the area the hull sweeps) meets no obstacle interior and stays in the room.
Those segments cover ``S`` and the triangles ``conv(p, e)`` over the edges ``e`` of ``S`` (a
segment from ``p`` to a point of ``S`` leaves ``S`` last through its boundary), so:

    p sees throughout  <=>  S is free, p is not in S, and every conv(p, e) is free.

No decomposition of the goal, no shadows: the sum ``S`` is built from the goal's edges, and the
triangles are tested with shapely predicates (:func:`sees_throughout`), or, where floating point
cannot decide, with exact rational areas (:func:`sees_throughout_exact`: the area of a triangle
clipped by an obstacle, by Sutherland-Hodgman in :class:`fractions.Fraction`).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import MultiPoint, Polygon

from visplan.environment import Environment


def swept_outline(body: Polygon, goal: Polygon) -> Polygon:
    """``CH(body) (+) goal``: the hull of the body swept along every goal edge, with the goal
    shifted by one hull vertex (which fills the inside), unioned [m]."""
    kv = np.asarray(body.convex_hull.exterior.coords)[:-1]
    gv = np.asarray(goal.exterior.coords)
    parts = [
        MultiPoint(np.concatenate([kv + gv[i], kv + gv[i + 1]])).convex_hull
        for i in range(len(gv) - 1)
    ]
    parts.append(affinity.translate(goal, float(kv[0, 0]), float(kv[0, 1])))
    out = shapely.union_all(parts)
    assert isinstance(out, Polygon), out.geom_type
    return out


def outline_edges(s: Polygon) -> np.ndarray:
    """Every edge of ``s`` (exterior and holes), ``(N, 2, 2)``."""
    out = []
    for ring in (s.exterior, *s.interiors):
        c = np.asarray(ring.coords)
        out.append(np.stack([c[:-1], c[1:]], axis=1))
    return np.concatenate(out)


def sweep_is_free(env: Environment, s: Polygon) -> bool:
    """Whether ``s`` lies in the room and shares no interior point with an obstacle."""
    if not env.boundary.buffer(1e-9).covers(s):
        return False
    return not any(shapely.relate_pattern(s, ob, "T********") for ob in env.obstacles)


def sees_throughout(env: Environment, s: Polygon, points: np.ndarray) -> np.ndarray:
    """For each point: does every segment from it to ``s`` stay clear (floating point)?"""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not sweep_is_free(env, s):
        return np.zeros(len(pts), dtype=bool)
    e = outline_edges(s)
    n, m = len(pts), len(e)
    tri = np.empty((n, m, 4, 2))
    tri[:, :, 0] = pts[:, None, :]
    tri[:, :, 1] = e[None, :, 0]
    tri[:, :, 2] = e[None, :, 1]
    tri[:, :, 3] = pts[:, None, :]
    flat = tri.reshape(-1, 4, 2)
    # Degenerate triangles (p on an edge's line) are segments: test them as such.
    tris = shapely.convex_hull(shapely.multipoints(flat[:, :3]))
    owner = np.repeat(np.arange(n), m)
    ok = np.ones(n, dtype=bool)
    shapely.prepare(env.boundary)
    inside = shapely.covers(env.boundary, tris)
    ok[owner[~inside]] = False
    if env.obstacles:
        obs = np.asarray(env.obstacles, dtype=object)
        tree = shapely.STRtree(obs)
        i, j = tree.query(tris, predicate="intersects")
        hit = shapely.relate_pattern(tris[i], obs[j], "T********")
        ok[owner[i[hit]]] = False
    ok &= ~shapely.covers(s, shapely.points(pts))
    return ok


# -- exact arithmetic ------------------------------------------------------------------------

Q = Fraction


def _cross(o: tuple[Q, Q], a: tuple[Q, Q], b: tuple[Q, Q]) -> Q:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _area(poly: list[tuple[Q, Q]]) -> Q:
    total = Q(0)
    for i in range(len(poly)):
        x0, y0 = poly[i]
        x1, y1 = poly[(i + 1) % len(poly)]
        total += x0 * y1 - x1 * y0
    return total / 2


def _clip(subject: list[tuple[Q, Q]], convex_ccw: list[tuple[Q, Q]]) -> list[tuple[Q, Q]]:
    """Sutherland-Hodgman: ``subject`` (any simple ring) clipped by a convex CCW polygon. The
    result may have degenerate bridges but its signed area is that of the intersection."""
    out = subject
    for k in range(len(convex_ccw)):
        a, b = convex_ccw[k], convex_ccw[(k + 1) % len(convex_ccw)]
        src, out = out, []
        if not src:
            break
        for i in range(len(src)):
            cur, prev = src[i], src[i - 1]
            c_in, p_in = _cross(a, b, cur) >= 0, _cross(a, b, prev) >= 0
            if c_in != p_in:
                dc, dp = _cross(a, b, cur), _cross(a, b, prev)
                t = dp / (dp - dc)
                out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
            if c_in:
                out.append(cur)
    return out


def _ring(coords: object) -> list[tuple[Q, Q]]:
    c = np.asarray(coords, dtype=float)[:-1]
    return [(Q(float(x)), Q(float(y))) for x, y in c]


def _area_in(poly: Polygon, tri: list[tuple[Q, Q]]) -> Q:
    """The exact area of ``poly`` (holes allowed) inside the CCW triangle ``tri``."""
    total = abs(_area(_clip(_ring(poly.exterior.coords), tri)))
    for hole in poly.interiors:
        total -= abs(_area(_clip(_ring(hole.coords), tri)))
    return total


def sees_throughout_exact(env: Environment, s: Polygon, p: tuple[float, float]) -> bool:
    """:func:`sees_throughout` for one point, in exact rational arithmetic (given the float
    coordinates of the scene and of ``s``): a triangle is blocked iff it shares positive area
    with an obstacle or with the outside of the room."""
    if not sweep_is_free(env, s) or s.covers(shapely.Point(p)):
        return False
    pq = (Q(float(p[0])), Q(float(p[1])))
    for a, b in outline_edges(s):
        tri = [pq, (Q(float(a[0])), Q(float(a[1]))), (Q(float(b[0])), Q(float(b[1])))]
        area = _area(tri)
        if area == 0:
            continue  # a segment: no area to share (its own neighbours decide)
        if area < 0:
            tri = [tri[0], tri[2], tri[1]]
            area = -area
        if _area_in(env.boundary, tri) != area:
            return False
        box = Polygon([(float(x), float(y)) for x, y in tri])
        for ob in env.obstacles:
            if ob.intersects(box) and _area_in(ob, tri) > 0:
                return False
    return True

"""Brute-force oracles for partial visibility, written independently of visplan's algorithm.

A point light at ``p``: every obstacle and wall edge casts a shadow (the part of the plane behind
the edge as seen from ``p``). ``p`` sees the target partially iff some length of the target's
boundary is left after the shadows are removed (paper 3.2.1: at least one point of the target's
closure is visible; a sight line that enters the target meets its boundary first, so the target
itself need not occlude). No sweep, no visibility graph, no triangles.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from visplan.environment import Environment


def wall_segments(env: Environment) -> np.ndarray:
    """Every edge of the room and of the obstacles (holes too), ``(N, 2, 2)``, read from the
    shapely rings here rather than with visplan's own edge helpers."""
    segs = []
    for poly in (env.boundary, *env.obstacles):
        for ring in (poly.exterior, *poly.interiors):
            xy = list(ring.coords)
            segs.extend((xy[k], xy[k + 1]) for k in range(len(xy) - 1))
    return np.asarray(segs, dtype=float).reshape(-1, 2, 2)


def shadows_from(env: Environment, p: tuple[float, float]) -> BaseGeometry:
    """The union of the shadows that every edge of ``env`` casts from the point light ``p``."""
    e = wall_segments(env)
    pv = np.asarray(p, dtype=float)
    a, b = e[:, 0], e[:, 1]
    da, db = a - pv, b - pv
    cross = da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0]
    na = np.hypot(da[:, 0], da[:, 1])
    nb = np.hypot(db[:, 0], db[:, 1])
    ok = (np.abs(cross) > 1e-14 * na * nb) & (na > 0) & (nb > 0)
    a, b, da, db, na, nb = a[ok], b[ok], da[ok], db[ok], na[ok], nb[ok]
    far = 20.0 * env.scale
    a2 = a + da / na[:, None] * far
    b2 = b + db / nb[:, None] * far
    quads = np.stack([a, b, b2, a2, a], axis=1)
    return shapely.union_all(shapely.polygons(quads))


def sees_partially(env: Environment, target: Polygon, p: tuple[float, float]) -> bool:
    """Whether the point light ``p`` (in free space, outside the target) lights some of it."""
    pt = Point(p)
    if not env.free_space.covers(pt) or target.covers(pt):
        return False
    lit = target.exterior.difference(shadows_from(env, p))
    return bool(lit.length > 1e-9 * env.scale)

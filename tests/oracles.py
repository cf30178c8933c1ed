"""Brute-force oracles shared by the tests, written independently of the algorithms they check.

Complete visibility (paper 3.1): a sensor at ``p`` sees the convex target ``K`` completely iff
the convex hull of ``p`` and ``K`` stays inside the room boundary and meets no obstacle
interior. This is checked point by point with shapely predicates on that hull; it knows nothing
of tangents, rays or shadows.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from visplan.environment import Environment


def sees_completely(env: Environment, hull: Polygon, points: np.ndarray) -> np.ndarray:
    """For each point ``(x, y)`` [m]: does a sensor there see all of ``hull``?

    ``True`` iff ``conv({p} u hull)`` is covered by the boundary, shares no interior point with
    any obstacle, and ``p`` is not inside ``hull`` itself (a placement region never contains the
    target).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    kv = np.asarray(hull.exterior.coords, dtype=float)[:-1]
    clouds = np.concatenate([np.broadcast_to(kv, (len(pts), *kv.shape)), pts[:, None, :]], axis=1)
    hulls = shapely.convex_hull(shapely.multipoints(clouds))
    shapely.prepare(env.boundary)
    ok = shapely.covers(env.boundary, hulls)
    if env.obstacles:
        obstacles = np.asarray(env.obstacles, dtype=object)
        tree = shapely.STRtree(obstacles)
        i, j = tree.query(hulls, predicate="intersects")
        # Touching is allowed: only a shared interior point blocks the view.
        meets_interior = shapely.relate_pattern(hulls[i], obstacles[j], "T********")
        ok[i[meets_interior]] = False
    ok &= ~shapely.covers(hull, shapely.points(pts))
    return ok


def grid_complete_visibility(env: Environment, hull: Polygon, step: float) -> np.ndarray:
    """The oracle on a grid of spacing ``step`` [m] over the room's bounding box.

    Returns the ``(n, 2)`` grid points that see ``hull`` completely: the brute-force region a user
    would otherwise compute (the benchmark's baseline).
    """
    x0, y0, x1, y1 = env.bounds
    xs = np.arange(x0 + step / 2, x1, step)
    ys = np.arange(y0 + step / 2, y1, step)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    return pts[sees_completely(env, hull, pts)]

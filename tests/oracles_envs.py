"""Oracles for the gymnasium environments' tests, written independently of sim.envs.

- :func:`sees_goal`: complete visibility by its definition (paper 3.1): the convex hull of the
  sensor position and the goal polygon stays in the room and meets no obstacle interior.
- :func:`heading_error`: the angle between a pose's heading and the direction to a point.
- :func:`grid_path_distance`: shortest path lengths on a grid graph (16 neighbours a node, each
  step a straight segment inside the free space), Dijkstra from the target; every grid path is
  a real path, so it can only be longer than the true shortest one, and by at most the
  16-neighbourhood's angular error (under 3 %) plus a step or two.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon

from visplan import load_scene

# The 16-neighbourhood: every direction within 13.3 degrees of a grid step.
_STEPS = [
    (dx, dy)
    for dx in range(-2, 3)
    for dy in range(-2, 3)
    if (dx, dy) != (0, 0) and math.gcd(abs(dx), abs(dy)) == 1
]


def sees_goal(scene_name: str, goal: str, x: float, y: float) -> bool:
    """Complete visibility by its definition: conv({p} u G) inside the room, clear of obstacles."""
    scene = load_scene(scene_name)
    env = scene.environment
    g = scene.region(goal)
    hull = MultiPoint([(x, y), *list(g.exterior.coords)]).convex_hull
    inside = hull.difference(env.boundary).area < 1e-9
    blocked = any(hull.intersection(ob).area > 1e-9 for ob in env.obstacles)
    return inside and not blocked


def heading_error(pose: tuple[float, float, float], target: tuple[float, float]) -> float:
    """|direction from the pose's position to ``target`` minus its heading|, wrapped [rad]."""
    x, y, t = pose
    d = math.atan2(target[1] - y, target[0] - x) - t
    return abs(math.atan2(math.sin(d), math.cos(d)))


def grid_path_distance(
    free: Polygon, target: Polygon, bounds: tuple[float, float, float, float], h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Shortest grid-path lengths [m] to ``target`` within ``free``, for the grid nodes in it.

    Returns ``(nodes, distance)``: the grid points of spacing ``h`` covered by ``free``, shape
    (N, 2), and for each the length of the shortest path that moves between 16-neighbours along
    segments covered by ``free`` and ends with a straight covered segment to the point of
    ``target`` nearest to it (inf if none).
    """
    x0, y0, x1, y1 = bounds
    xs = np.arange(x0, x1 + 1e-9, h)
    ys = np.arange(y0, y1 + 1e-9, h)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    keep = shapely.covers(free, shapely.points(pts))
    index = -np.ones(len(pts), dtype=int)
    index[keep] = np.arange(int(keep.sum()))
    index = index.reshape(gx.shape)
    nodes = pts[keep]
    n = len(nodes)
    # Start costs: straight to the nearest point of the target, when that segment is free.
    near = shapely.shortest_line(shapely.points(nodes), target)
    start = np.where(shapely.covers(free, near), shapely.length(near), np.inf)
    ij = np.argwhere(index >= 0)
    adjacency: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for dx, dy in _STEPS:
        other = ij + np.array([dx, dy])
        ok = (
            (other[:, 0] >= 0)
            & (other[:, 0] < gx.shape[0])
            & (other[:, 1] >= 0)
            & (other[:, 1] < gx.shape[1])
        )
        a = index[ij[ok, 0], ij[ok, 1]]
        b = index[other[ok, 0], other[ok, 1]]
        good = b >= 0
        a, b = a[good], b[good]
        lines = shapely.linestrings(np.stack([nodes[a], nodes[b]], axis=1))
        free_step = shapely.covers(free, lines)
        w = h * math.hypot(dx, dy)
        for u, v in zip(a[free_step], b[free_step], strict=True):
            adjacency[int(u)].append((int(v), w))
    dist = start.copy()
    heap = [(float(d), k) for k, d in enumerate(dist) if math.isfinite(d)]
    heapq.heapify(heap)
    done = np.zeros(n, dtype=bool)
    while heap:
        d, k = heapq.heappop(heap)
        if done[k]:
            continue
        done[k] = True
        for m, w in adjacency[k]:
            if d + w < dist[m]:
                dist[m] = d + w
                heapq.heappush(heap, (d + w, m))
    return nodes, dist

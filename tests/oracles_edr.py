"""Brute-force oracles for EDR placements (paper section 5), written independently of visplan.

No sweeps, no triangles, no notches, no Minkowski sums from visplan: sight lines are sampled
segments tested with shapely predicates, and overlap is decided point by point with distances.

* :func:`seen_points`: the sample points of a target's edges that a placement ``p`` sees from
  their outward side, with the target itself (placed) opaque and the obstacles opaque.
* :func:`in_overlap`: whether an edge point with a given outward normal could also lie on an
  edge of the same orientation of the target placed anywhere in a region (distance from the
  point to the edge translated over the region, computed as the distance from the region to the
  point minus the edge: ``x in e + Y  iff  x - e meets Y``).
* :func:`sees_nonoverlap`: ``p`` sees some edge point of ``A_q`` outside the overlap with the
  other region (the paper's ``A'(q)``), and :func:`sees_something`: it sees some edge point.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from visplan.environment import Environment


def edge_samples(
    body: Polygon, n_per_edge: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sample points inside each edge of a CCW polygon: points, outward normals, edge ids, t."""
    c = np.asarray(body.exterior.coords, dtype=float)
    if not body.exterior.is_ccw:
        c = c[::-1]
    pts, normals, ids, ts = [], [], [], []
    t = (np.arange(n_per_edge) + 0.5) / n_per_edge
    for k in range(len(c) - 1):
        a, b = c[k], c[k + 1]
        d = b - a
        n = np.array([d[1], -d[0]]) / np.hypot(*d)
        pts.append(a + t[:, None] * d)
        normals.append(np.broadcast_to(n, (n_per_edge, 2)))
        ids.append(np.full(n_per_edge, k))
        ts.append(t)
    return np.concatenate(pts), np.concatenate(normals), np.concatenate(ids), np.concatenate(ts)


def seen_points(
    env: Environment,
    body: Polygon,
    p: tuple[float, float],
    pts: np.ndarray,
    normals: np.ndarray,
) -> np.ndarray:
    """Which of the edge points ``pts`` (outward ``normals``) the placement ``p`` sees."""
    pv = np.asarray(p, dtype=float)
    front = np.einsum("ij,ij->i", pv - pts, normals) > 1e-12
    out = np.zeros(len(pts), dtype=bool)
    if not front.any():
        return out
    eps = 1e-7
    ends = pts[front] + eps * normals[front]
    lines = shapely.linestrings(np.stack([np.broadcast_to(pv, ends.shape), ends], axis=1))
    free = env.free_space
    shapely.prepare(free)
    ok = shapely.covers(free, lines) & ~shapely.intersects(body, lines)
    out[np.flatnonzero(front)[ok]] = True
    return out


def in_overlap(
    x: np.ndarray,
    normal: np.ndarray,
    target: Polygon,
    other: BaseGeometry,
    tol: float,
    angle_tol: float = 1e-9,
) -> bool:
    """Whether world point ``x`` with outward ``normal`` is on a same-oriented edge of ``A + y``.

    ``target`` is the body-frame polygon, ``other`` the region of ``y`` (a Polygon or a Point).
    """
    c = np.asarray(target.exterior.coords, dtype=float)
    if not target.exterior.is_ccw:
        c = c[::-1]
    for k in range(len(c) - 1):
        a, b = c[k], c[k + 1]
        d = b - a
        n = np.array([d[1], -d[0]]) / np.hypot(*d)
        ang = np.arctan2(n[0] * normal[1] - n[1] * normal[0], float(n @ normal))
        if abs(ang) > angle_tol:
            continue
        # x in e + Y  iff  (x - e) meets Y: x - e is the segment from x - a to x - b.
        back = LineString([x - a, x - b])
        if back.distance(other) <= tol:
            return True
    return False


def overlap_mask(
    pts: np.ndarray,
    normals: np.ndarray,
    target: Polygon,
    other: BaseGeometry,
    tol: float,
) -> np.ndarray:
    """:func:`in_overlap` for every sample point."""
    return np.array(
        [in_overlap(x, n, target, other, tol) for x, n in zip(pts, normals, strict=True)]
    )


def placed(target: Polygon, q: tuple[float, float]) -> Polygon:
    return affinity.translate(target, float(q[0]), float(q[1]))


class PlacementOracle:
    """The target at one placement ``q``: its edge samples and which of them are overlap.

    ``classify(p)`` is ``(sees something of A_q, sees something of A'(q))`` for a placement
    ``p``; the overlap of the samples is decided once, against the other region.
    """

    def __init__(
        self,
        env: Environment,
        target: Polygon,
        q: tuple[float, float],
        other: BaseGeometry,
        n_per_edge: int = 200,
    ) -> None:
        self.env = env
        self.body = placed(target, q)
        self.grown = self.body.buffer(1e-9)
        self.pts, self.normals, _, _ = edge_samples(self.body, n_per_edge)
        self.overlap = overlap_mask(self.pts, self.normals, target, other, env.tolerance)

    def classify(self, p: tuple[float, float]) -> tuple[bool, bool]:
        if self.grown.covers(Point(p)):
            return False, False
        seen = seen_points(self.env, self.body, p, self.pts, self.normals)
        return bool(seen.any()), bool((seen & ~self.overlap).any())


def sees_nonoverlap(
    env: Environment,
    target: Polygon,
    q: tuple[float, float],
    other: BaseGeometry,
    p: tuple[float, float],
    n_per_edge: int = 200,
) -> bool:
    """Whether ``p`` sees an edge point of ``A + q`` outside the overlap with ``other``."""
    body = placed(target, q)
    if body.buffer(1e-9).covers(Point(p)):
        return False
    pts, normals, _, _ = edge_samples(body, n_per_edge)
    seen = seen_points(env, body, p, pts, normals)
    if not seen.any():
        return False
    idx = np.flatnonzero(seen)
    over = overlap_mask(pts[idx], normals[idx], target, other, env.tolerance)
    return bool((~over).any())


def sees_something(
    env: Environment,
    target: Polygon,
    q: tuple[float, float],
    p: tuple[float, float],
    n_per_edge: int = 200,
) -> bool:
    """Whether ``p`` sees any edge point of ``A + q``."""
    body = placed(target, q)
    if body.buffer(1e-9).covers(Point(p)):
        return False
    pts, normals, _, _ = edge_samples(body, n_per_edge)
    return bool(seen_points(env, body, p, pts, normals).any())

"""Shortest-path distance to a region for a disc robot, by the visibility graph (shaping potential).

The viewpoint environments reward progress towards the viewpoint region. Straight-line distance
is a poor guide in a furnished room: it pulls the robot into the bookshelf between it and the
region. :class:`PathDistance` is the length of the shortest collision-free path instead, the
potential of the environment's ``shaping="path"`` reward (a potential-based term, so the sum
over an episode is still the start's potential minus the end's, and what is optimal does not
change).

The configuration space is that of a disc of radius ``r``: the room shrunk by ``r`` minus the
obstacles grown by ``r``, both with *mitred* (square) corners rather than round ones. That is a
slightly conservative copy of the true free space (a mitred corner reaches ``r (sqrt(2) - 1)``
farther than the disc does), chosen because its boundary has no arcs, so the visibility graph is
small: a node per reflex corner of the free space (convex corners of grown obstacles, reflex
corners of the room).

In that polygonal free space ``F`` the distance is exact (up to rounding): a shortest path from
``p`` to the target ``T`` (the region within ``F``) is a polyline bending only at reflex corners
of ``F``, whose last stretch ends at the point of some edge of ``T`` nearest to the last bend (if
that point were hidden, the stretch would graze another corner, which is then the last bend).
So the distance is the minimum over the edges of ``T`` of the distance to their nearest point,
when that point is visible, and over the visible corners ``v`` of ``|p v| + D(v)``, ``D``
computed once by Dijkstra's algorithm over the visibility graph. A point outside ``F`` is
charged its distance to ``F`` and then the distance from there.

Frames and units: world frame, metres.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import shapely
from shapely.geometry import Point
from shapely.ops import nearest_points

from visplan.environment import Environment
from visplan.geometry import Region, polygons_of

__all__ = ["PathDistance", "configuration_space"]

_BATCH = 8  # sight lines in the first vectorised test (then 4 times more each time)


def configuration_space(env: Environment, radius: float) -> Region:
    """The positions of a disc of ``radius`` [m] clear of walls and obstacles, mitred corners.

    ``room.buffer(-r)`` minus the union of ``obstacle.buffer(r)``, both with mitred joins: every
    point of the result is at least ``r`` from every wall and obstacle (the disc fits), and the
    result has no arcs.
    """
    r = float(radius)
    room = env.boundary.buffer(-r, join_style="mitre")
    grown = shapely.union_all([ob.buffer(r, join_style="mitre") for ob in env.obstacles])
    free = room.difference(grown) if not grown.is_empty else room
    return shapely.make_valid(free) if not free.is_valid else free


def _edges(region: Region) -> np.ndarray:
    """Every edge of every ring of ``region``, shape (E, 2, 2)."""
    out = []
    for poly in polygons_of(region):
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords, dtype=float)
            out.append(np.stack([c[:-1], c[1:]], axis=1))
    return np.concatenate(out) if out else np.zeros((0, 2, 2))


def _reflex_corners(free: Region) -> np.ndarray:
    """The vertices of ``free`` where its interior angle exceeds pi, shape (N, 2)."""
    out = []
    for poly in polygons_of(shapely.normalize(free)):
        # normalize: exteriors clockwise, holes counter-clockwise, so the interior is on the
        # right of every ring; a left turn along a ring is then a reflex corner.
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords, dtype=float)[:-1]
            if len(c) < 3:
                continue
            a, b = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
            cross = (c[:, 0] - a[:, 0]) * (b[:, 1] - c[:, 1]) - (c[:, 1] - a[:, 1]) * (
                b[:, 0] - c[:, 0]
            )
            out.append(c[cross > 1e-12])
    return np.concatenate(out) if out else np.zeros((0, 2))


def _nearest_on_edges(p: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """For each edge, its point nearest to ``p``, shape (E, 2)."""
    a, b = edges[:, 0], edges[:, 1]
    ab = b - a
    den = np.einsum("ij,ij->i", ab, ab)
    t = np.where(den > 0, np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0, den, 1.0), 0.0)
    return a + np.clip(t, 0.0, 1.0)[:, None] * ab


class PathDistance:
    """Shortest collision-free path length [m] from a point to a region, for a disc robot.

    Parameters
    ----------
    env : visplan.Environment
        The room and its obstacles.
    target : Polygon or MultiPolygon
        The region to reach [m] (the viewpoint region of an environment).
    radius : float
        The robot's disc radius [m], > 0.

    Attributes
    ----------
    free : Polygon or MultiPolygon
        The configuration space (:func:`configuration_space`).
    corners : ndarray, shape (N, 2)
        The visibility graph's nodes: reflex corners of ``free``.
    corner_distance : ndarray, shape (N,)
        ``D(v)`` [m] for each corner (inf when it cannot reach the target).

    Examples
    --------
    A wall with a gap at its top: the way round is longer than the straight line.

    >>> from shapely.geometry import box
    >>> env = Environment([[0, 0], [10, 0], [10, 10], [0, 10]], [[[4, 0], [6, 0], [6, 8], [4, 8]]])
    >>> d = PathDistance(env, box(8, 1, 9, 2), 0.5)
    >>> round(d(2.0, 1.5), 3)  # over (3.5, 8.5) and (6.5, 8.5) to (8, 2): 7.159 + 3 + 6.671
    16.83
    """

    def __init__(self, env: Environment, target: Region, radius: float) -> None:
        self.free = configuration_space(env, radius)
        tol = env.tolerance
        # Sight lines that run along or graze the boundary of F are inside it.
        self._cover = self.free.buffer(tol, join_style="mitre")
        shapely.prepare(self._cover)
        self.target = shapely.intersection(target, self.free)
        self._target_cover = self.target.buffer(tol, join_style="mitre")
        shapely.prepare(self._target_cover)
        shapely.prepare(self.free)
        self._edges = _edges(self.target)
        self.corners = _reflex_corners(self.free)
        self.corner_distance = self._dijkstra()
        finite = np.isfinite(self.corner_distance)
        self._reachable = self.corners[finite]
        self._reachable_distance = self.corner_distance[finite]

    def _visible(self, p: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Whether the segment from ``p`` to each point stays in F (touching allowed)."""
        coords = np.empty((len(points), 2, 2))
        coords[:, 0] = p
        coords[:, 1] = points
        return np.asarray(shapely.covers(self._cover, shapely.linestrings(coords)), dtype=bool)

    def _first_visible(self, p: np.ndarray, ends: np.ndarray, costs: np.ndarray) -> float:
        """The smallest cost whose end point ``p`` sees (inf if none): nearest first, in
        growing batches, so that a clear view costs one vectorised test."""
        order = np.argsort(costs, kind="stable")
        i, batch = 0, _BATCH
        while i < len(order):
            idx = order[i : i + batch]
            seen = self._visible(p, ends[idx])
            if seen.any():
                return float(costs[idx[int(np.argmax(seen))]])
            i, batch = i + batch, 4 * batch
        return math.inf

    def _direct(self, p: np.ndarray) -> float:
        """The distance from ``p`` to the nearest visible edge point of the target, or inf."""
        q = _nearest_on_edges(p, self._edges)
        return self._first_visible(p, q, np.hypot(*(q - p).T))

    def _dijkstra(self) -> np.ndarray:
        n = len(self.corners)
        dist = np.array([self._direct(v) for v in self.corners], dtype=float)
        if n == 0:
            return dist
        c = self.corners
        i, j = np.triu_indices(n, k=1)
        lines = shapely.linestrings(np.stack([c[i], c[j]], axis=1))
        seen = np.asarray(shapely.covers(self._cover, lines), dtype=bool)
        length = np.hypot(*(c[i] - c[j]).T)
        adjacency: list[list[tuple[int, float]]] = [[] for _ in range(n)]
        for a, b, w in zip(i[seen], j[seen], length[seen], strict=True):
            adjacency[int(a)].append((int(b), float(w)))
            adjacency[int(b)].append((int(a), float(w)))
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
        return dist

    def __call__(self, x: float, y: float) -> float:
        """The path length [m] from ``(x, y)`` to the target (0 inside it, inf if cut off)."""
        if self.target.is_empty:
            return math.inf
        if shapely.contains_xy(self._target_cover, x, y):
            return 0.0
        if not shapely.contains_xy(self._cover, x, y):
            # Outside F (the disc overlaps something, or the robot left the room): the way
            # back into F first.
            q, _ = nearest_points(self.free, Point(x, y))
            return math.hypot(q.x - x, q.y - y) + self(q.x, q.y)
        p = np.array([x, y], dtype=float)
        # Every candidate is a path length if its first stretch is clear: straight to the
        # nearest point of an edge of the target, or to a corner and on from there.
        q = _nearest_on_edges(p, self._edges)
        ends = np.concatenate([q, self._reachable])
        costs = np.concatenate(
            [np.hypot(*(q - p).T), np.hypot(*(self._reachable - p).T) + self._reachable_distance]
        )
        return self._first_visible(p, ends, costs)

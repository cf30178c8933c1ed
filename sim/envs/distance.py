"""Exact point-to-region distance and inside test at the cost of a few float operations.

The viewpoint environments need, after every step, whether TOMMY's position is inside the
viewpoint region and how far it is from it. A shapely call does that exactly, but it costs
50-100 us when it follows 60 physics steps (its Python and numpy layers are out of the caches
by then), as much as the rest of the environment's work together. :class:`RegionDistance`
gives the same answer in plain Python arithmetic on a handful of edges:

- For a grid of square cells over the floor, the edges of the region's boundary that can be
  nearest to some point of each cell: every edge whose distance to the cell is at most the
  smallest, over all edges, of the largest distance from the cell to that edge (the distance
  from a point to a segment is convex, so its maximum over a square is at a corner). A cell's
  list is made with shapely the first time a query falls in it, and kept. The grid only
  indexes the edges: the distance itself is computed exactly.
- Per query, the nearest of the cell's candidate edges. The sign comes from that nearest
  feature, on rings oriented with the interior on their left: for an edge, the side of the
  point; for a vertex, whether the vertex is reflex (points nearest to a convex vertex lie
  outside, to a reflex one inside).

A point outside the grid is measured against every edge. Frames and units: world frame [m].
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from visplan.geometry import Region, polygons_of

__all__ = ["RegionDistance"]


def _oriented_rings(region: Region) -> list[np.ndarray]:
    """Every ring as an (n + 1, 2) closed array, interior on the left of each edge."""
    rings = []
    for poly in polygons_of(region):
        p = orient(poly, sign=1.0)  # exterior counter-clockwise, holes clockwise
        rings += [np.asarray(r.coords, dtype=float) for r in (p.exterior, *p.interiors)]
    return rings


class RegionDistance:
    """``(inside, distance)`` of a point and a polygonal region, exact up to rounding.

    Parameters
    ----------
    region : Polygon or MultiPolygon
        The region [m], non-empty.
    bounds : (xmin, ymin, xmax, ymax)
        Where queries are expected [m] (the floor); others are answered too, more slowly.
    cell : float
        Side of the index's cells [m].

    Examples
    --------
    >>> from shapely.geometry import box
    >>> d = RegionDistance(box(0, 0, 2, 1), (-1, -1, 3, 2))
    >>> d(1.0, 0.5), d(3.0, 0.5), d(3.0, 2.0)
    ((True, 0.0), (False, 1.0), (False, 1.4142135623730951))
    """

    def __init__(
        self, region: Region, bounds: tuple[float, float, float, float], cell: float = 0.25
    ) -> None:
        rings = _oriented_rings(region)
        if not rings:
            raise ValueError("RegionDistance: the region is empty")
        edges, reflex_end = [], []
        for ring in rings:
            a, b = ring[:-1], ring[1:]
            nxt = np.roll(b, -1, axis=0)  # the vertex after b
            # Reflex at b: a right turn from a->b to b->next (interior on the left).
            turn = (b[:, 0] - a[:, 0]) * (nxt[:, 1] - b[:, 1]) - (b[:, 1] - a[:, 1]) * (
                nxt[:, 0] - b[:, 0]
            )
            edges.append(np.concatenate([a, b], axis=1))
            reflex_end.append(turn < 0.0)
        e = np.concatenate(edges)
        reflex_b = np.concatenate(reflex_end)
        # Reflex at a is reflex at the end of the previous edge of the same ring.
        reflex_a = np.concatenate([np.roll(r, 1) for r in reflex_end])
        self._edges = [
            (float(ax), float(ay), float(bx) - float(ax), float(by) - float(ay), bool(ra), bool(rb))
            for (ax, ay, bx, by), ra, rb in zip(e, reflex_a, reflex_b, strict=True)
        ]
        self._all = tuple(range(len(self._edges)))
        x0, y0, x1, y1 = (float(v) for v in bounds)
        self._x0, self._y0, self._cell = x0, y0, float(cell)
        self._nx = max(1, math.ceil((x1 - x0) / cell))
        self._ny = max(1, math.ceil((y1 - y0) / cell))
        self._segments = shapely.linestrings(e.reshape(-1, 2, 2))
        self._candidates: dict[int, tuple[int, ...]] = {}

    def _cell_edges(self, i: int, j: int) -> tuple[int, ...]:
        """The edges that can be nearest to a point of cell ``(i, j)`` (computed on first use)."""
        c = self._cell
        x, y = self._x0 + i * c, self._y0 + j * c
        near = shapely.distance(shapely.box(x, y, x + c, y + c), self._segments)
        corners = shapely.points([(x, y), (x + c, y), (x, y + c), (x + c, y + c)])
        far = shapely.distance(corners[:, None], self._segments[None, :]).max(axis=0)
        return tuple(int(k) for k in np.flatnonzero(near <= far.min() + 1e-12))

    def __call__(self, x: float, y: float) -> tuple[bool, float]:
        """Whether ``(x, y)`` [m] is inside the region, and its distance to it [m] (0 inside)."""
        i = math.floor((x - self._x0) / self._cell)
        j = math.floor((y - self._y0) / self._cell)
        if 0 <= i < self._nx and 0 <= j < self._ny:
            key = i * self._ny + j
            candidates = self._candidates.get(key)
            if candidates is None:
                candidates = self._candidates[key] = self._cell_edges(i, j)
        else:
            candidates = self._all
        best = math.inf
        inside = False
        for k in candidates:
            ax, ay, dx, dy, reflex_a, reflex_b = self._edges[k]
            px, py = x - ax, y - ay
            ll = dx * dx + dy * dy
            t = (px * dx + py * dy) / ll if ll > 0.0 else 0.0
            if t <= 0.0:
                ex, ey, side = px, py, reflex_a
            elif t >= 1.0:
                ex, ey, side = px - dx, py - dy, reflex_b
            else:
                ex, ey = px - t * dx, py - t * dy
                side = dx * py - dy * px > 0.0  # on the left of the edge: the interior
            d2 = ex * ex + ey * ey
            if d2 < best:
                best, inside = d2, side
        return (True, 0.0) if inside else (False, math.sqrt(best))

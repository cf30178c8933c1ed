"""A simple polygon as a union of convex pieces (complete visibility over a goal, paper 3.1.2).

Complete visibility of a target translating through a goal ``G`` asks for an unobstructed view
of the target at *every* position in ``G``. For a convex piece ``C`` of the goal that is the
view of one convex set, ``CH(A) (+) C`` (the paper's hull, exact when the goal is convex); for a
goal that is not convex, the region is the intersection of the regions of any convex pieces
that cover it (:func:`visplan.complete_visibility.complete_visibility`). Any cover by convex
subsets of ``G`` gives the same intersection; fewer pieces are only faster.

The pieces come from Hertel and Mehlhorn's method: a triangulation of ``G`` (GEOS's
constrained Delaunay triangulation, whose triangles have ``G``'s own vertices), then every
diagonal whose removal leaves a convex piece is removed, greedily. Each diagonal left is
needed by one of its ends, a reflex vertex that has at most two such diagonals, so a polygon
with ``r`` reflex vertices falls into at most ``2 r + 1`` pieces (and at most four times the
fewest possible).

Frames and units: whatever frame the polygon is in, metres.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from visplan.geometry import as_polygon

__all__ = ["convex_pieces", "is_convex", "reflex_vertices"]


def _turns(c: np.ndarray) -> np.ndarray:
    """The cross product at each vertex of the counter-clockwise ring ``c`` (``(k, 2)``):
    negative at a reflex vertex, zero where the ring goes straight on."""
    u = c - np.roll(c, 1, axis=0)
    w = np.roll(c, -1, axis=0) - c
    return u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]


def _ccw_vertices(poly: Polygon) -> np.ndarray:
    c = np.asarray(poly.exterior.coords, dtype=float)[:-1]
    return c if poly.exterior.is_ccw else c[::-1]


def reflex_vertices(polygon: Any, what: str = "polygon") -> np.ndarray:
    """The vertices [m] where the polygon's interior angle exceeds pi, ``(r, 2)``.

    Examples
    --------
    >>> reflex_vertices([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]).tolist()
    [[1.0, 1.0]]
    """
    c = _ccw_vertices(as_polygon(polygon, what))
    return c[_turns(c) < 0.0]


def is_convex(polygon: Any, what: str = "polygon") -> bool:
    """Whether no interior angle of the polygon exceeds pi (straight angles allowed).

    Examples
    --------
    >>> is_convex([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1]])
    True
    >>> is_convex([[0, 0], [2, 0], [1, 0.5], [1, 2]])
    False
    """
    return len(reflex_vertices(polygon, what)) == 0


def convex_pieces(polygon: Any, what: str = "polygon") -> list[Polygon]:
    """Convex polygons whose union is ``polygon``, with disjoint interiors (Hertel-Mehlhorn).

    Parameters
    ----------
    polygon
        A simple polygon: a shapely ``Polygon`` without holes or ``(x, y)`` vertices [m].
    what
        How an error names it (``"goal"``).

    Returns
    -------
    list of Polygon
        Counter-clockwise convex pieces made of the polygon's own vertices; ``[polygon]`` itself
        when it is convex. At most ``2 r + 1`` of them for ``r`` reflex vertices.

    Raises
    ------
    SceneError
        A malformed polygon (see :func:`visplan.geometry.as_polygon`).

    Examples
    --------
    >>> pieces = convex_pieces([[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3]])
    >>> len(pieces), sum(p.area for p in pieces)
    (2, 6.0)
    """
    poly = as_polygon(polygon, what)
    c = _ccw_vertices(poly)
    if not (_turns(c) < 0.0).any():
        return [poly]
    cycles = _triangles(poly, c)
    if cycles is None:
        # The triangulation did not use the polygon's own vertices: its triangles still cover
        # the polygon by convex sets, which is all the callers need.
        parts = [shapely.orient_polygons(t) for t in shapely.get_parts(_triangulate(poly))]
        return [p for p in parts if p.area > 0.0]
    merged = _merge(c, cycles)
    return [Polygon(c[cycle]) for cycle in merged]


def _triangulate(poly: Polygon) -> Any:
    return shapely.constrained_delaunay_triangles(poly)


def _triangles(poly: Polygon, c: np.ndarray) -> list[list[int]] | None:
    """The triangulation as counter-clockwise cycles of vertex indices, or None if a triangle
    has a vertex that is not one of the polygon's or the triangles miss part of its area."""
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(c)}
    cycles: list[list[int]] = []
    area = 0.0
    for tri in shapely.get_parts(_triangulate(poly)):
        pts = np.asarray(tri.exterior.coords, dtype=float)[:-1]
        ids = [index.get((float(x), float(y))) for x, y in pts]
        if len(ids) != 3 or any(i is None for i in ids):
            return None
        cycle = [int(i) for i in ids if i is not None]
        if not tri.exterior.is_ccw:
            cycle.reverse()
        cycles.append(cycle)
        area += tri.area
    if abs(area - poly.area) > 1e-9 * poly.area:
        return None
    return cycles


def _convex_at(c: np.ndarray, prev: int, here: int, nxt: int) -> bool:
    u = c[here] - c[prev]
    w = c[nxt] - c[here]
    return bool(u[0] * w[1] - u[1] * w[0] >= 0.0)


def _merge(c: np.ndarray, cycles: list[list[int]]) -> list[list[int]]:
    """Remove every diagonal whose removal keeps the piece convex (in a fixed order)."""
    pieces: dict[int, list[int]] = dict(enumerate(cycles))
    owner: dict[tuple[int, int], int] = {}
    for k, cyc in pieces.items():
        for i in range(len(cyc)):
            owner[(cyc[i], cyc[(i + 1) % len(cyc)])] = k
    diagonals = sorted({(min(a, b), max(a, b)) for a, b in owner if (b, a) in owner})
    for a, b in diagonals:
        p, q = owner.get((a, b)), owner.get((b, a))
        if p is None or q is None or p == q:
            continue
        pa, qa = pieces[p], pieces[q]
        # P runs b ... a (then a -> b is the diagonal), Q runs a ... b.
        i = pa.index(b)
        p_rot = pa[i:] + pa[:i]
        j = qa.index(a)
        q_rot = qa[j:] + qa[:j]
        assert p_rot[-1] == a and q_rot[-1] == b
        if not (_convex_at(c, p_rot[-2], a, q_rot[1]) and _convex_at(c, q_rot[-2], b, p_rot[1])):
            continue
        new = p_rot + q_rot[1:-1]
        del pieces[q]
        pieces[p] = new
        del owner[(a, b)], owner[(b, a)]
        for k in range(len(new)):
            owner[(new[k], new[(k + 1) % len(new)])] = p
    return [pieces[k] for k in sorted(pieces)]

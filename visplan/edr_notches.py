"""Certified cells of EDR for polygonal goal and failure regions (paper 5.2).

For an edge ``e_i`` of the target and an interval ``sigma`` of it whose sweep over a convex cell
``C`` of reference-point placements misses the overlap, the translates ``sigma + q`` (``q`` in
``C``) all cross a *notch* rectangle ``N`` aligned with the edge: its width the part of ``sigma``
common to all of them, its depth the cell's extent along the normal. A sight line that enters
``N`` through its top and reaches its bottom crosses every ``sigma + q`` from the outward side
before anything of ``A_q`` can hide it. So the placements that see the notch bottoms of the
opaque body ``(A (+) C) - notches`` see ``A'(q)`` for every ``q`` in the cell; they are computed
exactly by the one-sided sweep of :func:`visplan.visibility_graph.sweep_visibility_triangles`.

Units: metres; the target in its body frame, cells in the world frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from visplan.edr_overlap import Edge, Overlap, good_intervals, line_intervals
from visplan.environment import Environment
from visplan.geometry import exterior_vertices, polygons_of
from visplan.minkowski import convex_sum, minkowski_sum, segment_sum
from visplan.overlay import union_polygons
from visplan.visibility_graph import sweep_visibility_triangles

__all__ = ["Notch", "certified_cell", "seen_flagged"]

#: Notches keep this fraction of an edge's length clear of its ends (room for their walls).
_WALL = 1e-3


def seen_flagged(env: Environment, body: Polygon, flags: np.ndarray) -> BaseGeometry:
    """Exactly the placements that see a flagged edge of the opaque ``body`` (unclipped)."""
    if not flags.any():
        return Polygon()
    tri = sweep_visibility_triangles(env, body, None if flags.all() else flags, region_only=True)
    if not tri.fans:
        return Polygon()
    return union_polygons(tri.region_fans(), env.tolerance)


@dataclass(frozen=True)
class Notch:
    """A rectangle aligned with edge ``e`` that every ``sigma + q`` (q in the cell) crosses."""

    e: Edge
    c0: float  # along ``u`` from ``e.a`` [m]
    c1: float
    h0: float  # along ``n`` from ``e.a`` [m]: the lowest and highest edge positions
    h1: float
    wall: float

    def _rect(self, s0: float, s1: float, t0: float, t1: float) -> Polygon:
        """The rectangle ``a + s u + t n``, ``s`` in ``[s0, s1]``, ``t`` in ``[t0, t1]``. In
        plain floats: the operations of ``e.a + s * e.u + t * e.n`` on each coordinate, in the
        same order, so the same corners, without a numpy call per corner."""
        return Polygon(self._corners(s0, s1, t0, t1))

    def _corners(self, s0: float, s1: float, t0: float, t1: float) -> list[tuple[float, float]]:
        e = self.e
        (ax, ay), (ux, uy), (nx, ny) = e.a.tolist(), e.u.tolist(), e.n.tolist()

        def at(s: float, t: float) -> tuple[float, float]:
            return (ax + s * ux + t * nx, ay + s * uy + t * ny)

        return [at(s0, t0), at(s1, t0), at(s1, t1), at(s0, t1)]

    def _boxes(self) -> list[tuple[float, float, float, float]]:
        """The ``(s0, s1, t0, t1)`` of :attr:`rect` and of the three :attr:`walls`."""
        w = self.wall / 16.0
        return [
            (self.c0, self.c1, self.h0, self.h1 + self.wall),
            (self.c0 - w, self.c0, self.h0, self.h1),
            (self.c1, self.c1 + w, self.h0, self.h1),
            (self.c0, self.c1, self.h0 - w, self.h0),
        ]

    @cached_property
    def rect(self) -> Polygon:
        """The notch to carve, a little taller than the band: its top then lies clearly
        outside the swept body, which rounding would otherwise close over it. Nothing of the
        target is there (:func:`_notches` checks it for non-convex targets). Built once:
        :func:`_carve` asks for it a dozen times per notch."""
        return self._rect(*self._boxes()[0])

    @property
    def bottom(self) -> np.ndarray:
        e = self.e
        return np.array([e.a + self.c0 * e.u + self.h0 * e.n, e.a + self.c1 * e.u + self.h0 * e.n])

    @cached_property
    def walls(self) -> tuple[Polygon, Polygon, Polygon]:
        """Thin strips just outside the two sides and the bottom: they must be opaque. Built
        once: :func:`_carve` tests them after every try."""
        b = self._boxes()
        return (self._rect(*b[1]), self._rect(*b[2]), self._rect(*b[3]))


def _build_shapes(notches: list[Notch]) -> None:
    """Every notch's :attr:`Notch.rect` and :attr:`Notch.walls` in one ``shapely.polygons``
    call: the same corners as one by one (the same plain-float operations), so the same
    polygons, without a polygon constructor per rectangle (four per notch). They are put in
    the notches' caches, where the cached properties would keep them."""
    todo = [n for n in notches if "rect" not in n.__dict__ or "walls" not in n.__dict__]
    if not todo:
        return
    corners = [n._corners(*box) for n in todo for box in n._boxes()]
    polys = shapely.polygons(np.asarray(corners, dtype=float)).reshape(len(todo), 4)
    for n, (rect, *walls) in zip(todo, polys.tolist(), strict=True):
        n.__dict__.setdefault("rect", rect)
        n.__dict__.setdefault("walls", tuple(walls))


def _notches(
    a: Polygon,
    convex: bool,
    edges: list[Edge],
    cell: Polygon,
    overlap_minus_cell: list[BaseGeometry],
    tol: float,
) -> tuple[list[Notch], bool]:
    """The cell's notches, and whether a non-overlap interval was too short for one."""
    cc = np.asarray(cell.exterior.coords, dtype=float)[:-1]
    out = []
    starved = False
    for i, e in enumerate(edges):
        s = cc @ e.u
        h = cc @ e.n
        s_min, s_max, h0, h1 = float(s.min()), float(s.max()), float(h.min()), float(h.max())
        line = LineString([e.a, e.b])
        # s is bad iff a + s u + q meets the overlap for some q in the cell: a + s u in O (+) -C.
        bad = line_intervals(e.a, e.u, line.intersection(overlap_minus_cell[i]))
        wall = _WALL * e.length
        for g0, g1 in good_intervals(bad, e.length, tol):
            s0, s1 = max(g0, wall), min(g1, e.length - wall)
            c0, c1 = s0 + s_max, s1 + s_min
            if c1 - c0 <= wall:
                starved |= g1 - g0 > 4.0 * wall
                continue
            if not convex:
                # Between the crossing and the notch's top the sight line runs just outside
                # e + q; for a non-convex target nothing of it may be there.
                above = Polygon(
                    [
                        e.a + s0 * e.u + tol * e.n,
                        e.a + s1 * e.u + tol * e.n,
                        e.a + s1 * e.u + (h1 - h0 + wall) * e.n,
                        e.a + s0 * e.u + (h1 - h0 + wall) * e.n,
                    ]
                )
                if a.intersection(above).area > tol * e.length:
                    continue
            out.append(Notch(e, c0, c1, h0, h1, wall))
    return out, starved


def _carve(swept: Polygon, notches: list[Notch], tol: float) -> tuple[Polygon, list[Notch]] | None:
    """``swept - notches`` as one polygon whose notches are walled by it (drop the others).

    Kept notches are apart from each other (a sight line then never passes through another
    notch, where the target may be), and the strips just outside their sides and bottom are
    body: a sight line reaches a notch's bottom only through its top.
    """
    _build_shapes(notches)
    apart: list[Notch] = []
    for n in sorted(notches, key=lambda n: -n.rect.area):
        if all(n.rect.distance(m.rect) > (n.wall + m.wall) / 16.0 for m in apart):
            apart.append(n)
    notches = apart
    while notches:
        carved = swept.difference(shapely.union_all([n.rect for n in notches]))
        # Rounding slivers are no parts of the body.
        parts = [p for p in polygons_of(carved) if p.area > 1e-9 * swept.area]
        if not parts:
            return None
        if len(parts) > 1:
            # Two notches meet near a vertex and cut a corner off: drop the smaller of them.
            near = [
                n for n in notches if sum(p.distance(n.rect) <= n.wall for p in parts) > 1
            ] or notches
            drop = min(near, key=lambda n: n.rect.area)
            notches = [n for n in notches if n is not drop]
            continue
        body = parts[0]
        if body.interiors:
            holes = [Polygon(r) for r in body.interiors]
            keep = [n for n in notches if not any(h.covers(n.rect.centroid) for h in holes)]
            if len(keep) < len(notches):
                notches = keep  # enclosed notches cannot be seen
                continue
            body = Polygon(body.exterior)  # other pockets: filled, so opaque (conservative)
        grown = body.buffer(tol, quad_segs=2)
        # All the walls in one vectorised test (the same predicate as one by one).
        walls = np.asarray([w for n in notches for w in n.walls], dtype=object)
        opaque = shapely.covers(grown, walls).reshape(len(notches), 3).all(axis=1)
        keep = [n for n, ok in zip(notches, opaque, strict=True) if ok]
        if len(keep) == len(notches):
            return orient(body, sign=1.0), notches
        notches = keep
    return None


def _bottom_flags(body: Polygon, notches: list[Notch], tol: float) -> np.ndarray:
    """Flags for the body's edges that lie on a notch bottom."""
    c = np.asarray(body.exterior.coords, dtype=float)
    p0, p1 = c[:-1], c[1:]
    flags = np.zeros(len(p0), dtype=bool)
    for n in notches:
        b0, b1 = n.bottom
        d = b1 - b0
        dd = float(d @ d)

        def dist(
            p: np.ndarray, b0: np.ndarray = b0, d: np.ndarray = d, dd: float = dd
        ) -> np.ndarray:
            t = np.clip((p - b0) @ d / dd, 0.0, 1.0)
            return np.hypot(*(p - b0 - t[:, None] * d).T)

        on = (dist(p0) <= 10 * tol) & (dist(p1) <= 10 * tol)
        on &= np.hypot(*(p1 - p0).T) > tol
        flags |= on
    return flags


def certified_cell(
    env: Environment,
    a: Polygon,
    convex: bool,
    edges: list[Edge],
    ov: Overlap,
    cell: Polygon,
    tol: float,
    refine: bool,
    *,
    strictly_convex: bool = False,
) -> tuple[BaseGeometry | None, bool]:
    """Placements that see ``A'(q)`` for every ``q`` in the convex ``cell`` (unclipped).

    ``convex`` says the target is convex up to a relative area of 1e-9 (for :func:`_notches`);
    ``strictly_convex`` that no vertex of it is reflex
    (:func:`visplan.convex_pieces.is_convex`): the target swept over the cell is then the hull
    of the vertex sums (:func:`visplan.minkowski.convex_sum`), the same point set as the general
    sum without the collinear vertices that one keeps, in a fraction of the time. So are the
    overlap sets when the other region is a point or convex (``ov.other_convex``).

    Returns ``(region or None, split)``: with ``refine``, ``split`` asks for the cell to be split
    instead (an interval of ``A'`` was too short for a notch at this cell size).
    """
    if strictly_convex:
        swept = convex_sum(exterior_vertices(a), exterior_vertices(cell))
    else:
        swept = minkowski_sum(a, cell)
    if not isinstance(swept, Polygon):
        return None, False
    if swept.interiors:
        filled = Polygon(swept.exterior)
        if env.obstacles and filled.intersection(env.obstacle_union).area > tol * swept.length:
            return None, False
        swept = filled
    neg = affinity.scale(cell, -1.0, -1.0, origin=(0.0, 0.0))
    other = ov.other
    if other.point is not None:
        z: BaseGeometry = affinity.translate(neg, *other.point)
    else:
        assert other.poly is not None
        if ov.other_convex:
            z = convex_sum(exterior_vertices(other.poly), exterior_vertices(neg))
        else:
            z = minkowski_sum(other.poly, orient(neg, sign=1.0))
    # The cell is convex, so z is when the other region is a point or convex.
    z_ring = exterior_vertices(z) if ov.other_convex and isinstance(z, Polygon) else None
    memo: dict[tuple[int, ...], BaseGeometry] = {}
    grown = []
    for i in range(len(edges)):
        key = ov.parallel[i]
        if key not in memo:
            if z_ring is not None:
                parts = [convex_sum(np.stack([edges[j].a, edges[j].b]), z_ring) for j in key]
            else:
                parts = [segment_sum(edges[j].a, edges[j].b, z) for j in key]
            memo[key] = shapely.union_all(parts).buffer(tol, quad_segs=2)
        grown.append(memo[key])
    notches, starved = _notches(a, convex, edges, cell, grown, tol)
    if starved and refine:
        return None, True
    if not notches:
        return None, False
    carved = _carve(swept, notches, tol)
    if carved is None:
        return None, False
    body, notches = carved
    flags = _bottom_flags(body, notches, tol)
    if not flags.any():
        return None, False
    return seen_flagged(env, body, flags), False

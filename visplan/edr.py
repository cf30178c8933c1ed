"""EDR placements: where goal and failure are both recognizable and never confused (paper 5).

An Error Detection and Recovery plan ends with the target's reference point in the goal ``G`` or
in the failure region ``H`` and must report which (paper 2). The sensor is a range finder that
returns the distance and the surface normal of what it sees. This module computes the sensor
placements ``R(G) & R(H) - C(G, H)`` from which the target is seen wherever it is in
``G u H`` and a reading of ``A`` in ``G`` can never be mistaken for one of ``A`` in ``H``.

Meaning of the inputs
---------------------
* ``target``: the polygon ``A`` in its body frame, reference point at the origin, at the fixed
  orientation given [m]; ``A_q`` is ``A`` translated by ``q``.
* ``goal`` ``G`` and ``failure`` ``H``: world regions of the reference point [m], polygons. A
  point (a shapely Point, an ``(x, y)`` pair, or a polygon no wider than ``1e-6`` times the
  environment's size) is the discrete case of the paper's 5.1. ``G`` and ``H`` must not
  overlap (they may touch), and the target swept through each must lie in free space
  (``SceneError`` otherwise).

Overlap and confusion (5)
-------------------------
The sensor confuses ``A_q`` (``q`` in ``G``) with ``A_q'`` (``q'`` in ``H``) at a point ``x``
that lies on an edge ``e_i`` of ``A_q`` and on an edge ``e_j`` of ``A_q'`` with the same
outward normal (within ``angle_tolerance``, default 1e-9 rad): both give the same reading. For
every such pair the *overlap region* is ``O(e_i, e_j) = (e_i (+) G) & (e_j (+) H)``; ``O_alpha``
is their union for the edges of orientation ``alpha`` (paper Figure 12). For discrete ``G`` and
``H`` the overlap regions are edge segments (Figure 13).

The *non-overlap target* ``A'(q)`` is the part of ``A_q``'s boundary outside the overlap regions
of the matching orientation (for ``q`` in ``G``, the points of edge ``e_i + q`` not on any
``e_j (+) H`` with ``e_j`` parallel to ``e_i``; symmetrically for ``q`` in ``H``). It is a set of
one-sided segments: each is seen only from the side of its outward normal, and the rest of
``A_q`` still occludes.

* ``C(G, H)`` (:func:`confusable_placements`): the placements ``p`` for which some ``q`` in
  ``G u H`` exists such that ``p`` sees part of ``A_q`` and all that it sees of ``A_q`` lies in
  the overlap regions (paper 5's definition, read as its text says: "the only visible portion of
  the target"; placements that see nothing of ``A_q`` are not counted, they are outside
  ``R(G) & R(H)`` anyway, so ``R(G) & R(H) - C(G, H)`` is the same either way).
* ``R(G) & R(H) - C(G, H)`` (:func:`recognizable_placements`): the placements that, for every
  ``q`` in ``G`` and every ``q`` in ``H``, see some point of ``A'(q)``: the partial visibility of
  ``A'`` swept through ``G``, intersected with the same through ``H`` (5.2 steps 1-5).

How it is computed and how exact it is
--------------------------------------
* Discrete ``G`` and ``H`` (5.1): ``A'`` is a fixed set of segments; its visibility is computed
  exactly by the angular sweeps of 3.2.1 on the target with its edges split at the overlap ends
  and only the non-overlap pieces to be seen
  (:func:`visplan.visibility_graph.sweep_visibility_triangles` with ``visible`` flags). Both
  functions are exact (up to floating point and the distance tolerance ``env.tolerance``, by
  which the overlap is grown).
* A polygonal region: :func:`recognizable_placements` returns a **certified inner bound**
  (conservative, as section 4 asks): the region is split into convex cells ``C`` of side at most
  ``resolution``. For an edge ``e_i`` and an interval ``sigma`` of it whose sweep over the cell
  misses the overlap, the translates ``sigma + q`` (``q`` in ``C``) all cross a *notch*
  rectangle ``N`` aligned with the edge (its width the part of ``sigma`` common to all of them,
  its depth the cell's extent along the normal). Any sight line that enters ``N`` through its top
  and reaches its bottom crosses every ``sigma + q``, from the outward side, before anything of
  ``A_q`` can hide it. So the placements that see the notch bottoms of the opaque body
  ``(A (+) C) - notches`` see ``A'(q)`` for every ``q`` in the cell; they are computed exactly by
  the same one-sided sweep, and the bound is their intersection over the cells. A cell where an
  interval of ``A'`` is too short for a notch (near the ends of the overlap) is split in four,
  twice at most; a cell where no notch fits is split in four, and if that fails three times the
  bound is empty (nothing certified).
  The gap to the true region comes from sight lines too grazing to cross a whole notch; it
  shrinks with ``resolution``. :func:`edr_placements` also returns an outer bound: the
  intersection of the exact regions at sampled placements (the cells' grid corners and the
  regions' vertices).
* :func:`confusable_placements` for a polygonal region is an **inner bound** of ``C(G, H)``: the
  union over the same samples ``q`` of the exact placements that see part of ``A_q`` but nothing
  of ``A'(q)``. Every placement in it is confusable; near the sampled placements' confusable
  regions some true confusable placements can be missing. It never meets the recognizable
  region.

* Intersecting many nearly equal regions whose thin shadow wedges cross can multiply their
  vertices; when an intersection gets 20 times the vertices of its largest input it is opened
  (inner bounds: parts thinner than ``SIMPLIFY`` = 1e-4 of the environment's size are removed)
  or closed (the outer bound: gaps that thin are filled), so the bounds stay bounds.

All regions exclude obstacles, the outside of the room and the area the target sweeps through
``G`` and ``H``. Units: metres and radians, world frame; the target in its body frame.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiLineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from visplan.environment import Environment
from visplan.errors import SceneError
from visplan.geometry import Region, as_point, as_polygon, as_region, polygons_of, ring_edges
from visplan.partial_visibility import check_environment
from visplan.swept_partial import minkowski_sum
from visplan.visibility_graph import sweep_visibility_triangles

__all__ = [
    "EDRPlacements",
    "confusable_placements",
    "edr_placements",
    "non_overlap_target",
    "overlap_region",
    "overlap_regions",
    "recognizable_placements",
]

#: A region no wider than this fraction of the environment's size is a point (paper 5.1).
POINT_SIZE = 1e-6
#: Default angular tolerance for "the same orientation" [rad].
ANGLE_TOLERANCE = 1e-9
#: At most about this many cells per region with the default resolution.
_MAX_DEFAULT_CELLS = 256
#: How often a cell where no notch fits is split in four before the bound is given up.
_MAX_SPLITS = 3
#: How often a cell where an interval of A' is too short for a notch is split in four.
_MAX_REFINE = 2
#: Notches keep this fraction of an edge's length clear of its ends (room for their walls).
_WALL = 1e-3


# -- inputs -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Place:
    """A goal or failure region: a polygon, or a point (the discrete case of 5.1)."""

    what: str
    geom: BaseGeometry  # Polygon or Point
    point: np.ndarray | None
    poly: Polygon | None


def _is_pair(value: Any) -> bool:
    if isinstance(value, (str, bytes, dict, BaseGeometry)):
        return False
    try:
        return len(value) == 2 and all(np.ndim(v) == 0 for v in value)
    except TypeError:
        return False


def _as_place(value: Any, what: str, scale: float) -> _Place:
    if isinstance(value, Point) or _is_pair(value):
        x, y = as_point(value, what)
        return _Place(what, Point(x, y), np.array([x, y]), None)
    poly = as_polygon(value, what)
    x0, y0, x1, y1 = poly.bounds
    if math.hypot(x1 - x0, y1 - y0) <= POINT_SIZE * scale:
        c = poly.centroid
        return _Place(what, Point(c.x, c.y), np.array([c.x, c.y]), None)
    return _Place(what, poly, None, poly)


def _check_angle(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SceneError(f"angle_tolerance: expected a number of radians, got {value!r:.60}")
    tol = float(value)
    if not math.isfinite(tol) or tol < 0.0 or tol >= math.pi / 2:
        raise SceneError(f"angle_tolerance: must be an angle in [0, pi/2) rad, got {tol}")
    return tol


def _check_resolution(value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SceneError(f"resolution: expected a cell size in metres, got {value!r:.60}")
    r = float(value)
    if not math.isfinite(r) or r <= 0.0:
        raise SceneError(f"resolution: must be a finite cell size > 0 m, got {r}")
    return r


def _check_disjoint(g: _Place, h: _Place, tol: float) -> None:
    if g.poly is not None and h.poly is not None:
        area = g.poly.intersection(h.poly).area
        if area > tol * max(g.poly.length, h.poly.length, 1.0):
            raise SceneError(
                f"goal and failure: the regions overlap ({area:.3g} m^2); EDR needs them disjoint"
            )
        return
    if g.point is not None and h.point is not None:
        if float(np.hypot(*(g.point - h.point))) <= tol:
            raise SceneError("goal and failure: they are the same point; EDR needs them disjoint")
        return
    poly = g.poly if g.poly is not None else h.poly
    pt = g.geom if g.poly is None else h.geom
    assert poly is not None
    if poly.buffer(-tol).contains(pt):
        raise SceneError("goal and failure: the point lies inside the other region")


def _placed(a: Polygon, q: np.ndarray) -> Polygon:
    return affinity.translate(a, float(q[0]), float(q[1]))


def _swept(env: Environment, a: Polygon, place: _Place) -> Region:
    """``A (+) place``, validated to lie in free space."""
    name = f"target (swept through the {place.what})"
    if place.point is not None:
        return env.validate_target(_placed(a, place.point), f"target (at the {place.what})")
    assert place.poly is not None
    swept = minkowski_sum(a, place.poly)
    tol = env.tolerance * max(swept.length, 1.0)
    outside = swept.difference(env.boundary).area
    if outside > tol:
        raise SceneError(f"{name}: leaves the boundary ({outside:.3g} m^2 outside)")
    if env.obstacles:
        overlap = swept.intersection(env.obstacle_union).area
        if overlap > tol:
            raise SceneError(f"{name}: overlaps an obstacle ({overlap:.3g} m^2)")
    return swept


# -- edges and overlap --------------------------------------------------------------------------


@dataclass(frozen=True)
class _Edge:
    """An edge of the body-frame target, material on its left (CCW)."""

    a: np.ndarray
    b: np.ndarray
    u: np.ndarray  # unit direction a -> b
    n: np.ndarray  # unit outward normal
    length: float
    angle: float  # direction of the outward normal [rad]


def _edges(a: Polygon) -> list[_Edge]:
    c = np.asarray(orient(a, sign=1.0).exterior.coords, dtype=float)
    out = []
    for k in range(len(c) - 1):
        d = c[k + 1] - c[k]
        length = float(np.hypot(*d))
        u = d / length
        n = np.array([u[1], -u[0]])
        out.append(_Edge(c[k], c[k + 1], u, n, length, math.atan2(n[1], n[0])))
    return out


def _parallel(edges: list[_Edge], angle_tol: float) -> list[tuple[int, ...]]:
    """For each edge, the edges with the same outward normal (within ``angle_tol``)."""
    out = []
    for e in edges:
        out.append(
            tuple(
                j
                for j, f in enumerate(edges)
                if abs(math.remainder(e.angle - f.angle, 2.0 * math.pi)) <= angle_tol
            )
        )
    return out


def _classes(edges: list[_Edge], parallel: list[tuple[int, ...]]) -> list[list[int]]:
    """Orientation classes: connected components of the same-orientation relation."""
    label = list(range(len(edges)))

    def find(i: int) -> int:
        while label[i] != i:
            label[i] = label[label[i]]
            i = label[i]
        return i

    for i, js in enumerate(parallel):
        for j in js:
            label[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(len(edges)):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())


def _segment_sum(a: np.ndarray, b: np.ndarray, geom: BaseGeometry) -> BaseGeometry:
    """``segment(a, b) (+) geom`` for a point or a polygon (holes allowed) [m].

    ``x`` is in the sum iff ``x - segment`` meets ``geom``: either ``x - a`` is in ``geom`` or
    the moved segment crosses its boundary, so the sum is ``geom + a`` and the parallelograms
    ``edge (+) segment`` of its boundary edges.
    """
    if isinstance(geom, Point):
        shift = np.array([geom.x, geom.y])
        return LineString([a + shift, b + shift])
    polys = polygons_of(geom)
    e = ring_edges(polys)
    quads = np.stack([e[:, 0] + a, e[:, 1] + a, e[:, 1] + b, e[:, 0] + b], axis=1)
    hulls = shapely.convex_hull(shapely.multipoints(quads))
    pieces = [affinity.translate(p, float(a[0]), float(a[1])) for p in polys]
    pieces.extend(h for h in hulls if isinstance(h, Polygon) and h.area > 0.0)
    return shapely.union_all(pieces)


def _edge_sweep(e: _Edge, place: _Place) -> BaseGeometry:
    """``e (+) place``: where the edge can be with the reference point in the region."""
    return _segment_sum(e.a, e.b, place.geom)


def _intervals(origin: np.ndarray, u: np.ndarray, geom: BaseGeometry) -> list[tuple[float, float]]:
    """The parameter intervals ``[s0, s1]`` (metres along ``u`` from ``origin``) of ``geom``'s
    linear parts, which lie on the line ``origin + s u``."""
    out = []
    for part in shapely.get_parts(geom):
        if isinstance(part, (LineString, MultiLineString)):
            for line in shapely.get_parts(part):
                c = np.asarray(line.coords, dtype=float)
                if len(c) >= 2:
                    s = (c - origin) @ u
                    out.append((float(s.min()), float(s.max())))
        elif hasattr(part, "geoms"):
            out.extend(_intervals(origin, u, part))
    return out


def _good(bad: list[tuple[float, float]], length: float, tol: float) -> list[tuple[float, float]]:
    """``[0, length]`` minus the ``bad`` intervals; pieces shorter than ``tol`` dropped."""
    out = []
    cur = 0.0
    for s0, s1 in sorted(bad):
        if s0 > cur + tol:
            out.append((cur, min(s0, length)))
        cur = max(cur, s1)
        if cur >= length:
            break
    if length - cur > tol:
        out.append((cur, length))
    return [(s0, s1) for s0, s1 in out if s1 - s0 > tol]


class _Overlap:
    """The overlap sets of one side: for edges parallel to ``e_i``, ``union e_j (+) other``."""

    def __init__(
        self, edges: list[_Edge], parallel: list[tuple[int, ...]], other: _Place, tol: float
    ):
        self.edges = edges
        self.parallel = parallel
        self.other = other
        self.tol = tol
        self._memo: dict[tuple[int, ...], BaseGeometry] = {}

    def grown(self, i: int) -> BaseGeometry:
        """The overlap set for edge ``i``, grown by the distance tolerance (a polygon)."""
        key = self.parallel[i]
        if key not in self._memo:
            parts = [_edge_sweep(self.edges[j], self.other) for j in key]
            self._memo[key] = shapely.union_all(parts).buffer(self.tol, quad_segs=2)
        return self._memo[key]

    def pieces(self, q: np.ndarray) -> list[list[tuple[float, float]]]:
        """For each edge of ``A_q``, its non-overlap intervals (metres from its start)."""
        out = []
        for i, e in enumerate(self.edges):
            start = e.a + q
            line = LineString([start, e.b + q])
            bad = _intervals(start, e.u, line.intersection(self.grown(i)))
            out.append(_good(bad, e.length, self.tol))
        return out


def _split_body(
    edges: list[_Edge], q: np.ndarray, goods: list[list[tuple[float, float]]], tol: float
) -> tuple[Polygon, np.ndarray]:
    """``A_q`` with its edges split at the ends of the non-overlap intervals, and flags."""
    verts: list[np.ndarray] = []
    flags: list[bool] = []
    for e, good in zip(edges, goods, strict=True):
        cuts = sorted({0.0, e.length, *(s for iv in good for s in iv)})
        keep = [cuts[0]]
        for s in cuts[1:]:
            if s - keep[-1] > tol:
                keep.append(s)
        keep[-1] = e.length
        for s0, s1 in itertools.pairwise(keep):
            mid = 0.5 * (s0 + s1)
            verts.append(e.a + q + s0 * e.u)
            flags.append(any(g0 - tol <= mid <= g1 + tol for g0, g1 in good))
    return Polygon(np.asarray(verts)), np.asarray(flags, dtype=bool)


def _seen(env: Environment, body: Polygon, flags: np.ndarray) -> BaseGeometry:
    """Exactly the placements that see a flagged edge of the opaque ``body`` (unclipped)."""
    if not flags.any():
        return Polygon()
    tri = sweep_visibility_triangles(env, body, None if flags.all() else flags)
    if not tri.fans:
        return Polygon()
    arr = np.asarray(tri.fans, dtype=object)
    bad = ~shapely.is_valid(arr)
    if bad.any():
        arr[bad] = shapely.make_valid(arr[bad])
    return shapely.union_all(arr)


# -- certified cells (5.2) ----------------------------------------------------------------------


@dataclass(frozen=True)
class _Notch:
    """A rectangle aligned with edge ``e`` that every ``sigma + q`` (q in the cell) crosses."""

    e: _Edge
    c0: float  # along ``u`` from ``e.a`` [m]
    c1: float
    h0: float  # along ``n`` from ``e.a`` [m]: the lowest and highest edge positions
    h1: float
    wall: float

    def _rect(self, s0: float, s1: float, t0: float, t1: float) -> Polygon:
        e = self.e
        pts = [
            e.a + s0 * e.u + t0 * e.n,
            e.a + s1 * e.u + t0 * e.n,
            e.a + s1 * e.u + t1 * e.n,
            e.a + s0 * e.u + t1 * e.n,
        ]
        return Polygon(pts)

    @property
    def rect(self) -> Polygon:
        """The notch to carve, a little taller than the band: its top then lies clearly
        outside the swept body, which rounding would otherwise close over it. Nothing of the
        target is there (:func:`_notches` checks it for non-convex targets)."""
        return self._rect(self.c0, self.c1, self.h0, self.h1 + self.wall)

    @property
    def bottom(self) -> np.ndarray:
        e = self.e
        return np.array([e.a + self.c0 * e.u + self.h0 * e.n, e.a + self.c1 * e.u + self.h0 * e.n])

    def walls(self) -> list[Polygon]:
        """Thin strips just outside the two sides and the bottom: they must be opaque."""
        w = self.wall / 16.0
        return [
            self._rect(self.c0 - w, self.c0, self.h0, self.h1),
            self._rect(self.c1, self.c1 + w, self.h0, self.h1),
            self._rect(self.c0, self.c1, self.h0 - w, self.h0),
        ]


def _notches(
    a: Polygon,
    convex: bool,
    edges: list[_Edge],
    cell: Polygon,
    overlap_minus_cell: list[BaseGeometry],
    tol: float,
) -> tuple[list[_Notch], bool]:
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
        bad = _intervals(e.a, e.u, line.intersection(overlap_minus_cell[i]))
        wall = _WALL * e.length
        for g0, g1 in _good(bad, e.length, tol):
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
            out.append(_Notch(e, c0, c1, h0, h1, wall))
    return out, starved


def _carve(
    swept: Polygon, notches: list[_Notch], tol: float
) -> tuple[Polygon, list[_Notch]] | None:
    """``swept - notches`` as one polygon whose notches are walled by it (drop the others).

    Kept notches are apart from each other (a sight line then never passes through another
    notch, where the target may be), and the strips just outside their sides and bottom are
    body: a sight line reaches a notch's bottom only through its top.
    """
    apart: list[_Notch] = []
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
        keep = [n for n in notches if all(grown.covers(w) for w in n.walls())]
        if len(keep) == len(notches):
            return orient(body, sign=1.0), notches
        notches = keep
    return None


def _bottom_flags(body: Polygon, notches: list[_Notch], tol: float) -> np.ndarray:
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


def _certified_cell(
    env: Environment,
    a: Polygon,
    convex: bool,
    edges: list[_Edge],
    ov: _Overlap,
    cell: Polygon,
    tol: float,
    refine: bool,
) -> tuple[BaseGeometry | None, bool]:
    """Placements that see ``A'(q)`` for every ``q`` in the convex ``cell`` (unclipped).

    Returns ``(region or None, split)``: with ``refine``, ``split`` asks for the cell to be split
    instead (an interval of ``A'`` was too short for a notch at this cell size).
    """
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
        z = minkowski_sum(other.poly, orient(neg, sign=1.0))
    memo: dict[tuple[int, ...], BaseGeometry] = {}
    grown = []
    for i in range(len(edges)):
        key = ov.parallel[i]
        if key not in memo:
            parts = [_segment_sum(edges[j].a, edges[j].b, z) for j in key]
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
    return _seen(env, body, flags), False


def _convex_cells(part: Polygon) -> list[Polygon]:
    """``part`` if convex, else its constrained Delaunay triangles (cells must be convex)."""
    if part.convex_hull.area - part.area <= 1e-9 * part.area:
        return [orient(part.convex_hull, sign=1.0)]
    tris = shapely.constrained_delaunay_triangles(part)
    return [orient(t, sign=1.0) for t in polygons_of(tris) if t.area > 1e-12 * part.area]


def _default_resolution(edges: list[_Edge], region: Polygon) -> float:
    """A third of the median edge (notches need cells shorter than the edges), capped."""
    typical = float(np.median([e.length for e in edges]))
    x0, y0, x1, y1 = region.bounds
    r = min(typical / 3.0, max(x1 - x0, y1 - y0) / 4.0)
    return max(r, math.sqrt(region.area / _MAX_DEFAULT_CELLS), 1e-6)


def _grid(region: Polygon, r: float) -> tuple[list[Polygon], np.ndarray]:
    """Convex cells of side at most ``r`` covering the region, and sample placements."""
    x0, y0, x1, y1 = region.bounds
    nx = max(1, math.ceil((x1 - x0) / r - 1e-9))
    ny = max(1, math.ceil((y1 - y0) / r - 1e-9))
    cells: list[Polygon] = []
    for i in range(nx):
        for j in range(ny):
            sq = box(x0 + i * r, y0 + j * r, x0 + (i + 1) * r, y0 + (j + 1) * r)
            for part in polygons_of(region.intersection(sq)):
                if part.area > 1e-12 * region.area:
                    cells.extend(_convex_cells(part))
    # Clamped to the bounds: x0 + nx * r may overshoot x1 by a rounding error and lose a row.
    gx, gy = np.meshgrid(
        np.minimum(x0 + r * np.arange(nx + 1), x1), np.minimum(y0 + r * np.arange(ny + 1), y1)
    )
    corners = np.column_stack([gx.ravel(), gy.ravel()])
    inside = shapely.covers(region, shapely.points(corners))
    verts = np.asarray(region.exterior.coords, dtype=float)[:-1]
    return cells, np.unique(np.vstack([corners[inside], verts]), axis=0)


def _split(part: Polygon) -> list[Polygon]:
    x0, y0, x1, y1 = part.bounds
    xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    out = []
    for sub in (box(x0, y0, xm, ym), box(xm, y0, x1, ym), box(x0, ym, xm, y1), box(xm, ym, x1, y1)):
        for piece in polygons_of(part.intersection(sub)):
            if piece.area > 1e-12 * part.area:
                out.extend(_convex_cells(piece))
    return out


# -- intersections of many regions --------------------------------------------------------------

#: Parts thinner than this fraction of the environment's size may be opened away (inner bounds)
#: or closed over (outer bounds) when an intersection's complexity explodes.
SIMPLIFY = 1e-4
#: ... which happens when it has this many times the vertices of its largest input.
_BLOWUP = 20


def _budget(parts: list[BaseGeometry]) -> int:
    return _BLOWUP * max(int(shapely.get_num_coordinates(p)) for p in parts) + 1000


def _opened(geom: BaseGeometry, scale: float, budget: int | None = None) -> BaseGeometry:
    """A subset of ``geom`` without parts thinner than ``SIMPLIFY * scale`` (if too complex).

    The opening (erode, then dilate by a little less, so that the buffers' chords stay inside)
    only removes points: inner bounds stay certified.
    """
    if budget is not None and shapely.get_num_coordinates(geom) <= budget:
        return geom
    r = SIMPLIFY * scale
    return as_region(geom.buffer(-r, quad_segs=8).buffer(0.98 * r, quad_segs=8))


def _closed(geom: BaseGeometry, scale: float) -> BaseGeometry:
    """A superset of ``geom`` with gaps thinner than ``SIMPLIFY * scale`` closed (outer bounds)."""
    r = SIMPLIFY * scale
    return as_region(geom.buffer(1.02 * r, quad_segs=8).buffer(-r, quad_segs=8))


def _meet(parts: list[BaseGeometry], scale: float, *, inner: bool) -> BaseGeometry:
    """The intersection of ``parts``, simplified if it blows up: the intersections of many
    nearly equal regions whose thin shadow wedges cross can gain vertices quadratically. An
    inner bound is opened (a subset), an outer bound closed (a superset)."""
    budget = _budget(parts)
    acc = parts[0]
    for part in parts[1:]:
        acc = as_region(acc.intersection(part))
        if shapely.get_num_coordinates(acc) > budget:
            acc = _opened(acc, scale) if inner else _closed(acc, scale)
    return acc


# -- one side (G or H) --------------------------------------------------------------------------


@dataclass
class _Side:
    inner: BaseGeometry | None = None  # None: nothing certified
    outer: BaseGeometry | None = None
    confusable: BaseGeometry = field(default_factory=Polygon)
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    cells: list[Polygon] = field(default_factory=list)
    uncertified_area: float = 0.0


def _at(
    env: Environment, edges: list[_Edge], ov: _Overlap, q: np.ndarray, tol: float
) -> tuple[BaseGeometry, BaseGeometry]:
    """Exact ``(sees A'(q), sees overlap only)`` for one placement (unclipped)."""
    body, flags = _split_body(edges, q, ov.pieces(q), tol)
    good = _seen(env, body, flags)
    if flags.all():
        return good, Polygon()
    return good, _seen(env, body, ~flags).difference(good)


def _side(
    env: Environment,
    a: Polygon,
    edges: list[_Edge],
    ov: _Overlap,
    place: _Place,
    resolution: float | None,
    tol: float,
    *,
    inner: bool,
    samples: bool,
) -> _Side:
    out = _Side()
    if place.point is not None:
        good, conf = _at(env, edges, ov, place.point, tol)
        return _Side(good, good, conf, place.point[None, :].copy(), [], 0.0)
    assert place.poly is not None
    r = resolution if resolution is not None else _default_resolution(edges, place.poly)
    cells, pts = _grid(place.poly, r)
    if inner:
        convex = a.convex_hull.area - a.area <= 1e-9 * a.area
        regions: list[BaseGeometry] = []
        todo = [(c, 0) for c in cells]
        while todo:
            cell, depth = todo.pop()
            seen, split = _certified_cell(
                env, a, convex, edges, ov, cell, tol, refine=depth < _MAX_REFINE
            )
            if split:
                todo.extend((c, depth + 1) for c in _split(cell))
                continue
            if seen is None:
                if depth >= _MAX_SPLITS:
                    out.uncertified_area = float(cell.area)
                    regions = []
                    break
                todo.extend((c, depth + 1) for c in _split(cell))
                continue
            out.cells.append(cell)
            regions.append(seen)
        out.inner = _meet(regions, env.scale, inner=True) if regions else None
    if samples:
        goods, confs = [], []
        for q in pts:
            good, conf = _at(env, edges, ov, q, tol)
            goods.append(good)
            if not conf.is_empty:
                confs.append(conf)
        out.outer = _meet(goods, env.scale, inner=False)
        if confs:
            out.confusable = _opened(shapely.union_all(confs), env.scale, _budget(confs))
        out.samples = pts
    return out


# -- public API ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class EDRPlacements:
    """EDR placements and what they are made of (paper section 5).

    Attributes
    ----------
    recognizable : Polygon or MultiPolygon
        ``R(G) & R(H) - C(G, H)`` [m]: exact for point-sized regions, else a certified inner
        bound (every placement in it sees a non-overlap point of ``A_q`` for every ``q`` in
        ``G`` and in ``H``).
    recognizable_outer : Polygon or MultiPolygon
        An outer bound of it: the intersection of the exact regions at the sampled placements.
    confusable : Polygon or MultiPolygon
        ``C(G, H)`` [m]: exact for point-sized regions, else an inner bound (a union over the
        sampled placements).
    overlap : list of (float, BaseGeometry)
        The overlap regions ``O_alpha`` (paper Figure 12), each with the direction of its edges'
        outward normal ``alpha`` [rad]: polygons, or segments when ``G`` and ``H`` are points.
    swept_goal, swept_failure : Polygon or MultiPolygon
        The area the target sweeps through each region [m].
    goal, failure : Polygon or Point
        The regions as used (a point for the discrete case).
    samples_goal, samples_failure : ndarray, shape (S, 2)
        The sampled placements of the reference point [m].
    cells_goal, cells_failure : list of Polygon
        The convex cells certified for the inner bound [m].
    resolution : float or None
        The cell size asked for [m] (None: automatic per region).
    exact : bool
        Both regions are points: ``recognizable`` and ``confusable`` are exact.
    uncertified_area : float
        Area of a cell given up (no notch fits even after splitting) [m^2]; when positive the
        recognizable region is empty.
    """

    recognizable: Region
    recognizable_outer: Region
    confusable: Region
    overlap: list[tuple[float, BaseGeometry]]
    swept_goal: Region
    swept_failure: Region
    goal: BaseGeometry
    failure: BaseGeometry
    samples_goal: np.ndarray
    samples_failure: np.ndarray
    cells_goal: list[Polygon]
    cells_failure: list[Polygon]
    resolution: float | None
    exact: bool
    uncertified_area: float


@dataclass(frozen=True)
class _Problem:
    env: Environment
    a: Polygon
    edges: list[_Edge]
    parallel: list[tuple[int, ...]]
    g: _Place
    h: _Place
    swept_g: Region
    swept_h: Region
    tol: float
    resolution: float | None


def _problem(
    env: Any, target: Any, goal: Any, failure: Any, resolution: Any, angle_tolerance: Any
) -> _Problem:
    env = check_environment(env)
    a = as_polygon(target, "target")
    r = _check_resolution(resolution)
    angle_tol = _check_angle(angle_tolerance)
    g = _as_place(goal, "goal", env.scale)
    h = _as_place(failure, "failure", env.scale)
    _check_disjoint(g, h, env.tolerance)
    swept_g = _swept(env, a, g)
    swept_h = _swept(env, a, h)
    edges = _edges(a)
    return _Problem(
        env, a, edges, _parallel(edges, angle_tol), g, h, swept_g, swept_h, env.tolerance, r
    )


def _clip(pb: _Problem, geom: BaseGeometry | None) -> Region:
    if geom is None or geom.is_empty:
        return Polygon()
    return as_region(
        geom.intersection(pb.env.free_space).difference(pb.swept_g).difference(pb.swept_h)
    )


def _sides(pb: _Problem, *, inner: bool, samples: bool) -> tuple[_Side, _Side]:
    ov_g = _Overlap(pb.edges, pb.parallel, pb.h, pb.tol)
    ov_h = _Overlap(pb.edges, pb.parallel, pb.g, pb.tol)
    kw = {"inner": inner, "samples": samples}
    sg = _side(pb.env, pb.a, pb.edges, ov_g, pb.g, pb.resolution, pb.tol, **kw)
    sh = _side(pb.env, pb.a, pb.edges, ov_h, pb.h, pb.resolution, pb.tol, **kw)
    return sg, sh


def _recognizable(pb: _Problem, sg: _Side, sh: _Side) -> Region:
    if sg.inner is None or sh.inner is None:
        return Polygon()
    return _clip(pb, sg.inner.intersection(sh.inner))


def _confusable(pb: _Problem, sg: _Side, sh: _Side) -> Region:
    return _clip(pb, shapely.union_all([sg.confusable, sh.confusable]))


def edr_placements(
    env: Environment,
    target: Any,
    goal: Any,
    failure: Any,
    *,
    resolution: float | None = None,
    angle_tolerance: float = ANGLE_TOLERANCE,
) -> EDRPlacements:
    """The EDR placements with their bounds, overlap regions and samples (paper 5.1 and 5.2).

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in its body frame, reference point at the origin [m].
    goal, failure
        World regions of the reference point [m]: polygons, or points (the discrete case).
    resolution
        The largest cell side for polygonal regions [m]; None: a third of the target's median
        edge length (capped so that a region has at most a few hundred cells).
    angle_tolerance
        Edges whose outward normals differ by at most this much have "the same orientation"
        [rad] (the sensor's normal tolerance, paper 5).

    Returns
    -------
    EDRPlacements

    Raises
    ------
    SceneError
        A malformed target, goal, failure, resolution or tolerance; overlapping goal and
        failure; a target that, swept through either region, overlaps an obstacle or leaves
        the room.
    """
    pb = _problem(env, target, goal, failure, resolution, angle_tolerance)
    sg, sh = _sides(pb, inner=True, samples=True)
    outer = _clip(pb, shapely.intersection(sg.outer, sh.outer))
    rec = _recognizable(pb, sg, sh)
    if not rec.is_empty:
        # Certified inside every sampled exact region up to rounding: make it so.
        rec = as_region(rec.intersection(outer))
    conf = as_region(_confusable(pb, sg, sh).difference(rec))
    return EDRPlacements(
        recognizable=rec,
        recognizable_outer=outer,
        confusable=conf,
        overlap=_overlaps(pb.edges, pb.parallel, pb.g, pb.h, pb.tol),
        swept_goal=pb.swept_g,
        swept_failure=pb.swept_h,
        goal=pb.g.geom,
        failure=pb.h.geom,
        samples_goal=sg.samples,
        samples_failure=sh.samples,
        cells_goal=sg.cells,
        cells_failure=sh.cells,
        resolution=pb.resolution,
        exact=pb.g.point is not None and pb.h.point is not None,
        uncertified_area=sg.uncertified_area + sh.uncertified_area,
    )


def recognizable_placements(
    env: Environment,
    target: Any,
    goal: Any,
    failure: Any,
    *,
    resolution: float | None = None,
    angle_tolerance: float = ANGLE_TOLERANCE,
) -> Region:
    """``R(G) & R(H) - C(G, H)``: placements that tell goal from failure (paper 5.1-5.2).

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in its body frame, reference point at the origin [m].
    goal, failure
        World regions of the reference point [m]: polygons, or points (the discrete case 5.1).
    resolution
        The largest cell side for polygonal regions [m] (None: automatic); the bound grows
        towards the true region as it shrinks.
    angle_tolerance
        "The same orientation" within this angle [rad].

    Returns
    -------
    Polygon or MultiPolygon
        The placements [m], world frame, from which for every ``q`` in the goal and every ``q``
        in the failure region some point of the non-overlap target ``A'(q)`` is visible from
        its outward side. Exact for point-sized regions; for polygonal ones a certified inner
        bound (see the module docstring).

    Raises
    ------
    SceneError
        As :func:`edr_placements`.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [8, 0], [8, 5], [0, 5]], [])
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> region = recognizable_placements(env, square, (4.0, 2.0), (4.0, 2.3))
    >>> from shapely.geometry import Point
    >>> region.covers(Point(4.0, 0.5)), region.covers(Point(4.0, 2.0))
    (True, False)
    """
    pb = _problem(env, target, goal, failure, resolution, angle_tolerance)
    sg, sh = _sides(pb, inner=True, samples=False)
    return _recognizable(pb, sg, sh)


def confusable_placements(
    env: Environment,
    target: Any,
    goal: Any,
    failure: Any,
    *,
    resolution: float | None = None,
    angle_tolerance: float = ANGLE_TOLERANCE,
) -> Region:
    """``C(G, H)``: placements from which goal and failure can be confused (paper 5).

    Parameters
    ----------
    env, target, goal, failure, resolution, angle_tolerance
        As :func:`recognizable_placements`; ``resolution`` sets the spacing of the sampled
        placements for polygonal regions.

    Returns
    -------
    Polygon or MultiPolygon
        The placements [m] that, for some placement ``q`` of the target in the goal or the
        failure region, see part of ``A_q`` and nothing of it outside the overlap regions.
        Exact for point-sized regions; for polygonal ones an **inner bound** (the union over
        the sampled placements ``q``: every placement in it is confusable).

    Raises
    ------
    SceneError
        As :func:`edr_placements`.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [8, 0], [8, 5], [0, 5]], [])
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> confusable_placements(env, square, (4.0, 2.0), (4.0, 2.3)).is_empty  # an empty room
    True
    """
    pb = _problem(env, target, goal, failure, resolution, angle_tolerance)
    sg, sh = _sides(pb, inner=False, samples=True)
    return _confusable(pb, sg, sh)


def _default_tol(*geoms: BaseGeometry) -> float:
    x0, y0, x1, y1 = shapely.union_all([g for g in geoms]).bounds
    return 1e-9 * max(math.hypot(x1 - x0, y1 - y0), 1.0)


def _overlaps(
    edges: list[_Edge], parallel: list[tuple[int, ...]], g: _Place, h: _Place, tol: float
) -> list[tuple[float, BaseGeometry]]:
    out = []
    for cls in _classes(edges, parallel):
        in_g = shapely.union_all([_edge_sweep(edges[i], g) for i in cls])
        in_h = shapely.union_all([_edge_sweep(edges[i], h) for i in cls])
        o = in_h.intersection(in_g.buffer(tol, quad_segs=2))
        if not o.is_empty and (o.area > 0.0 or o.length > tol):
            angle = math.atan2(*np.mean([edges[i].n for i in cls], axis=0)[::-1])
            out.append((angle, o))
    return out


def _standalone(
    target: Any, goal: Any, failure: Any, angle_tolerance: Any
) -> tuple[Polygon, list[_Edge], list[tuple[int, ...]], _Place, _Place, float]:
    a = as_polygon(target, "target")
    angle_tol = _check_angle(angle_tolerance)
    probe = [a]
    for value, what in ((goal, "goal"), (failure, "failure")):
        pl = _as_place(value, what, 0.0)
        probe.append(pl.geom)
    tol = _default_tol(*probe)
    scale = tol / 1e-9
    g = _as_place(goal, "goal", scale)
    h = _as_place(failure, "failure", scale)
    _check_disjoint(g, h, tol)
    edges = _edges(a)
    return a, edges, _parallel(edges, angle_tol), g, h, tol


def overlap_regions(
    target: Any, goal: Any, failure: Any, *, angle_tolerance: float = ANGLE_TOLERANCE
) -> list[tuple[float, BaseGeometry]]:
    """The overlap regions ``O_alpha`` per edge orientation (paper 5, Figure 12).

    Parameters
    ----------
    target
        The target polygon in its body frame, reference point at the origin [m].
    goal, failure
        World regions of the reference point [m]: polygons or points.
    angle_tolerance
        "The same orientation" within this angle [rad].

    Returns
    -------
    list of (float, BaseGeometry)
        For each orientation whose overlap is not empty: the direction of the edges' outward
        normal ``alpha`` [rad] and ``O_alpha``, the union of ``(e_i (+) G) & (e_j (+) H)`` over
        the edge pairs of that orientation (grown by a relative tolerance of 1e-9), world frame.
        Polygons for polygonal regions; segments when a region is a point (Figure 13).

    Examples
    --------
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> [round(o.length, 6) for _, o in overlap_regions(square, (4.0, 2.0), (4.0, 2.3))]
    [0.1, 0.1]
    """
    _, edges, parallel, g, h, tol = _standalone(target, goal, failure, angle_tolerance)
    return _overlaps(edges, parallel, g, h, tol)


def overlap_region(
    target: Any, goal: Any, failure: Any, *, angle_tolerance: float = ANGLE_TOLERANCE
) -> BaseGeometry:
    """The union of all overlap regions ``O_alpha`` (paper 5): see :func:`overlap_regions`.

    Returns
    -------
    BaseGeometry
        Polygons [m] for polygonal regions, segments for point-sized ones, empty if no two edges
        of the same orientation can coincide.
    """
    parts = [o for _, o in overlap_regions(target, goal, failure, angle_tolerance=angle_tolerance)]
    return shapely.union_all(parts) if parts else Polygon()


def non_overlap_target(
    target: Any,
    placement: Any,
    goal: Any,
    failure: Any,
    *,
    angle_tolerance: float = ANGLE_TOLERANCE,
) -> MultiLineString:
    """``A'(q)``: the edge segments of ``A_q`` outside the overlap regions (paper 5.1, 5.2).

    Parameters
    ----------
    target
        The target polygon in its body frame, reference point at the origin [m].
    placement
        ``q``, the reference point's position ``(x, y)`` [m], in the goal or the failure region.
    goal, failure
        World regions of the reference point [m]: polygons or points.
    angle_tolerance
        "The same orientation" within this angle [rad].

    Returns
    -------
    MultiLineString
        One-sided segments [m], world frame, each directed with the target's material on its
        left: its outward normal (the side it is seen from) is on its right.

    Raises
    ------
    SceneError
        A malformed input, or a placement in neither region.

    Examples
    --------
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> round(non_overlap_target(square, (4.0, 2.0), (4.0, 2.0), (4.0, 2.3)).length, 6)
    1.4
    """
    _, edges, parallel, g, h, tol = _standalone(target, goal, failure, angle_tolerance)
    q = np.asarray(as_point(placement, "placement"))
    pt = Point(q)
    if g.geom.distance(pt) <= tol:
        other = h
    elif h.geom.distance(pt) <= tol:
        other = g
    else:
        raise SceneError(f"placement: {tuple(q)} is in neither the goal nor the failure region")
    goods = _Overlap(edges, parallel, other, tol).pieces(q)
    lines = [
        LineString([e.a + q + s0 * e.u, e.a + q + s1 * e.u])
        for e, good in zip(edges, goods, strict=True)
        for s0, s1 in good
    ]
    return MultiLineString(lines)

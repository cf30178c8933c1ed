"""Minkowski sums and the common part of a translated polygon (paper 3.1.2, 3.2.2, 5).

The area a target ``A`` sweeps while its reference point moves through a goal ``G`` is the
Minkowski sum ``A (+) G = {a + g}``; the part of ``A`` common to every placement in a cell ``C``
is the erosion ``K(C) = intersection of A + c over c in C``. Complete visibility, the bounds of
swept partial visibility and EDR all need them; this module is their one home.

Both rest on the same fact about connected sets: ``x`` is in ``a (+) b`` iff ``x - b`` meets
``a``, which happens iff one contains a point of the other (then ``x`` is in a translate of one
polygon by a vertex of the other) or their boundaries cross (then ``x`` is in the sum of an
edge of ``a`` with an edge of ``b``, a parallelogram). So a sum is the union of two translates
and the edge-pair parallelograms, each computed exactly as the convex hull of four points.

Frames and units: whatever frame the inputs share, metres.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from visplan.geometry import Region, as_region, polygons_of, ring_edges

__all__ = [
    "common_part",
    "convex_sum",
    "minkowski_sum",
    "segment_sum",
    "without_slivers",
]


def _edge_pair_hulls(ea: np.ndarray, eb: np.ndarray) -> list[Polygon]:
    """``e (+) f`` for every edge ``e`` of ``ea`` and ``f`` of ``eb`` (``(N, 2, 2)`` arrays)."""
    quads = (ea[:, None, :, None, :] + eb[None, :, None, :, :]).reshape(-1, 4, 2)
    hulls = shapely.convex_hull(shapely.multipoints(quads))
    return [h for h in hulls if isinstance(h, Polygon) and h.area > 0.0]


def without_slivers(geom: BaseGeometry, min_area: float) -> Region:
    """``geom`` without pieces or holes smaller than ``min_area`` [m^2] (floating-point noise).

    The parallelograms of a sum share edges that rounding moves apart by a few ulps; their
    union then has hairline holes and slivers that are no part of the answer.
    """
    parts = []
    for p in polygons_of(geom):
        if p.area <= min_area:
            continue
        holes = [h for h in p.interiors if Polygon(h).area > min_area]
        parts.append(p if len(holes) == len(p.interiors) else Polygon(p.exterior, holes))
    if len(parts) == 1:
        return parts[0]
    return as_region(MultiPolygon(parts)) if parts else Polygon()


def _size(*geoms: BaseGeometry) -> float:
    total = 0.0
    for g in geoms:
        x0, y0, x1, y1 = g.bounds
        total += max(x1 - x0, y1 - y0)
    return total


def minkowski_sum(a: Polygon, b: Polygon) -> Region:
    """``a (+) b`` for two simple polygons [m] (holes of ``b`` allowed).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> minkowski_sum(box(-1, -1, 1, 1), box(0, 0, 0.5, 0.5)).area
    6.25
    """
    ea = ring_edges([a])
    eb = ring_edges([b])
    va = np.asarray(a.exterior.coords, dtype=float)[0]
    vb = np.asarray(b.exterior.coords, dtype=float)[0]
    pieces: list[BaseGeometry] = [
        affinity.translate(a, float(vb[0]), float(vb[1])),
        affinity.translate(b, float(va[0]), float(va[1])),
        *_edge_pair_hulls(ea, eb),
    ]
    size = _size(a, b)
    return without_slivers(shapely.union_all(pieces), 1e-12 * size * size)


def segment_sum(p0: np.ndarray, p1: np.ndarray, geom: BaseGeometry) -> BaseGeometry:
    """``segment(p0, p1) (+) geom`` for a point or a polygonal ``geom`` (holes allowed) [m].

    A segment has no interior, so the sum is ``geom + p0`` and the parallelograms of the segment
    with the edges of ``geom``; for a point it is the segment moved there.
    """
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    if isinstance(geom, Point):
        shift = np.array([geom.x, geom.y])
        return LineString([p0 + shift, p1 + shift])
    polys = polygons_of(geom)
    seg = np.stack([p0, p1])[None, :, :]
    pieces: list[BaseGeometry] = [affinity.translate(p, float(p0[0]), float(p0[1])) for p in polys]
    pieces.extend(_edge_pair_hulls(seg, ring_edges(polys)))
    return shapely.union_all(pieces)


def convex_sum(a: np.ndarray, b: np.ndarray) -> BaseGeometry:
    """``conv(a) (+) conv(b)`` for two point sets, shapes ``(N, 2)`` and ``(M, 2)`` [m].

    The sum of two convex sets is convex and each of its vertices is the sum of a vertex of
    each, so it is the convex hull of the ``N * M`` sums: one hull instead of the union of the
    translates and parallelograms that :func:`minkowski_sum` and :func:`segment_sum` build for
    simple polygons. The same point set (its vertices are the same float sums), without the
    collinear vertices the union keeps. A Polygon, or a LineString or Point when the sum is
    degenerate.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> sq = np.array(box(-1, -1, 1, 1).exterior.coords)
    >>> convex_sum(sq, np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])).area
    6.25
    """
    pts = (np.asarray(a, dtype=float)[:, None, :] + np.asarray(b, dtype=float)[None, :, :]).reshape(
        -1, 2
    )
    return shapely.convex_hull(shapely.multipoints(pts))


def common_part(a: Polygon, cell: Polygon) -> Region:
    """``K = intersection of a + c over c in cell``, for a convex ``cell`` [m].

    ``x`` is in ``K`` iff ``x - cell`` lies inside ``a``: iff ``x - c0`` is in ``a`` for one
    corner ``c0`` and ``x - cell`` does not meet ``a``'s boundary, i.e. ``x`` is outside
    ``boundary(a) (+) cell``, the union of the edge-cell sums (``cell`` is convex, so each is
    the hull of the edge moved over the cell's corners).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> common_part(box(-1, -1, 1, 1), box(0, 0, 0.5, 0.5)).bounds
    (-0.5, -0.5, 1.0, 1.0)
    """
    ea = ring_edges([a])
    cc = np.asarray(cell.exterior.coords, dtype=float)[:-1]
    pts = (ea[:, :, None, :] + cc[None, None, :, :]).reshape(len(ea), -1, 2)
    band = shapely.union_all(shapely.convex_hull(shapely.multipoints(pts)))
    return as_region(affinity.translate(a, float(cc[0, 0]), float(cc[0, 1])).difference(band))

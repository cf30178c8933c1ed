"""Convex pieces of a footprint: the bodies a static obstacle is built from (paper section 6).

PyBullet collides convex shapes only, so :mod:`sim.static_world` builds every obstacle of a
scene from convex pieces whose union is its footprint (holes allowed). Unlike
:func:`visplan.convex_pieces.convex_pieces` (the goal's pieces for complete visibility), these
are bodies to build, so rectangles are preferred: :func:`convex_pieces` keeps a convex
polygon whole, cuts a rectilinear one (an L-shaped desk, a U-shaped couch) into rectangles at
any rotation, and otherwise triangulates (constrained Delaunay) and merges neighbours while
their union stays convex. :func:`_as_box` reads a rectangle back as a box's centre, half sizes
and yaw, so that the world builds it as a box (PyBullet keeps memory of every mesh shape after
its client is gone; boxes none). Coordinates are world (x, y) in metres, angles in radians.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

__all__ = ["convex_pieces"]


def _is_convex(poly: Polygon, tol: float = 1e-9) -> bool:
    return poly.convex_hull.area - poly.area <= tol * max(poly.area, 1e-12) + 1e-12


def _rectilinear_pieces(poly: Polygon) -> list[Polygon] | None:
    """Rectangles covering a rectilinear polygon exactly (slabs, then merged), or None.

    The polygon is rotated so that its first edge is horizontal; it is rectilinear when every
    edge is then horizontal or vertical. Vertical slabs between consecutive vertex abscissae
    cut it into rectangles; neighbours in adjacent slabs with the same vertical extent merge.
    """
    coords = np.asarray(poly.exterior.coords)
    d = coords[1] - coords[0]
    angle = math.atan2(d[1], d[0])
    c, s = math.cos(-angle), math.sin(-angle)
    rot = np.array([[c, -s], [s, c]])
    rings = [np.asarray(poly.exterior.coords)] + [np.asarray(r.coords) for r in poly.interiors]
    scale = max(poly.length, 1e-12)
    local = []
    for ring in rings:
        q = ring @ rot.T
        e = np.diff(q, axis=0)
        if not np.all(np.minimum(np.abs(e[:, 0]), np.abs(e[:, 1])) <= 1e-9 * scale):
            return None
        local.append(q)
    shape = Polygon(local[0], local[1:])
    xs = np.unique(np.round(np.concatenate([q[:, 0] for q in local]), 12))
    y0, y1 = shape.bounds[1] - 1.0, shape.bounds[3] + 1.0
    rects: list[list[float]] = []  # [x0, x1, ya, yb]
    open_: dict[tuple[float, float], list[float]] = {}
    for xa, xb in itertools.pairwise(xs):
        if xb - xa <= 1e-9 * scale:  # rounding duplicates of one abscissa
            continue
        # Inset the slab a little: rounding can leave a sliver of the next slab inside it.
        inset = min(1e-7 * scale, 0.25 * (xb - xa))
        cut = shape.intersection(shapely.box(xa + inset, y0, xb - inset, y1))
        spans = sorted(
            (round(g.bounds[1], 12), round(g.bounds[3], 12))
            for g in (cut.geoms if hasattr(cut, "geoms") else [cut])
            if isinstance(g, Polygon) and g.area > 1e-12 * scale * scale
        )
        now: dict[tuple[float, float], list[float]] = {}
        for span in spans:
            prev = open_.get(span)
            if prev is not None and abs(prev[1] - xa) <= 1e-9 * scale:
                prev[1] = float(xb)
                now[span] = prev
            else:
                r = [float(xa), float(xb), span[0], span[1]]
                rects.append(r)
                now[span] = r
        open_ = now
    back = rot.T
    out = []
    for xa, xb, ya, yb in rects:
        pts = np.array([(xa, ya), (xb, ya), (xb, yb), (xa, yb)]) @ back.T
        out.append(orient(Polygon(pts), 1.0))
    if abs(sum(p.area for p in out) - poly.area) > 1e-9 * max(poly.area, 1.0):
        return None
    return out


def convex_pieces(geom: Polygon | MultiPolygon, min_area: float = 1e-8) -> list[Polygon]:
    """Split a polygon (holes allowed) into convex polygons whose union is ``geom``.

    A convex polygon is its own piece; a rectilinear one (an L-shaped desk, a U-shaped couch)
    is cut into rectangles (which the world builds as boxes); anything else is triangulated
    (constrained Delaunay) and neighbours sharing an edge are merged greedily while their union
    stays convex (a Hertel-Mehlhorn style decomposition: not minimal, but few pieces).
    """
    out: list[Polygon] = []
    polys = list(geom.geoms) if isinstance(geom, MultiPolygon) else [geom]
    for poly in polys:
        if poly.is_empty or poly.area <= min_area:
            continue
        poly = orient(poly.simplify(0.0), 1.0)
        if not poly.interiors and _is_convex(poly):
            out.append(poly)
            continue
        rects = _rectilinear_pieces(poly)
        if rects is not None:
            out.extend(rects)
            continue
        tris = [
            orient(t, 1.0)
            for t in shapely.constrained_delaunay_triangles(poly).geoms
            if t.area > min_area
        ]
        merged = True
        while merged:
            merged = False
            for i in range(len(tris)):
                for j in range(i + 1, len(tris)):
                    shared = tris[i].boundary.intersection(tris[j].boundary)
                    if shared.length <= 1e-9:
                        continue
                    union = shapely.union(tris[i], tris[j]).simplify(0.0)
                    if isinstance(union, Polygon) and _is_convex(union):
                        tris[i] = orient(union, 1.0)
                        del tris[j]
                        merged = True
                        break
                if merged:
                    break
        out.extend(tris)
    return out


def _as_box(poly: Polygon) -> tuple[float, float, float, float, float] | None:
    """``(cx, cy, half_length, half_width, yaw)`` if ``poly`` is a rectangle, else None."""
    pts = list(orient(poly.simplify(0.0), 1.0).exterior.coords)[:-1]
    if len(pts) != 4:
        return None
    e = [(pts[(i + 1) % 4][0] - pts[i][0], pts[(i + 1) % 4][1] - pts[i][1]) for i in range(4)]
    lengths = [math.hypot(*v) for v in e]
    for i in range(4):
        j = (i + 1) % 4
        if abs(e[i][0] * e[j][0] + e[i][1] * e[j][1]) > 1e-9 * lengths[i] * lengths[j]:
            return None
    c = poly.centroid
    return c.x, c.y, lengths[0] / 2, lengths[1] / 2, math.atan2(e[0][1], e[0][0])

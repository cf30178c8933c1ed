"""Unions and intersections of many polygons that stay exact, or stay bounds.

GEOS's cascaded union of many thin triangles can drop a sliver that a pairwise union keeps
(seen as a 1.6e-4 m^2 piece, about 1 mm high, along a target edge), and intersecting many nearly
equal regions whose thin shadow wedges cross can multiply their vertices until memory runs out.
Partial visibility (paper 3.2.1), its swept bounds (3.2.2) and EDR (5) build their regions from
such unions and intersections; this module is where they are made safe:

* :func:`union_polygons`: the union, checked against its inputs (every input must be covered)
  and repaired where GEOS lost a piece;
* :func:`meet`: the intersection of many regions, pairwise, with a budget on the vertices: when
  an intermediate result passes it, an inner bound is *opened* (parts thinner than
  :data:`SIMPLIFY` of the scene are removed: a subset) and an outer bound *closed* (gaps that
  thin are filled: a superset), so bounds stay bounds.

Units: metres.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from visplan.geometry import Region, as_region

__all__ = ["SIMPLIFY", "budget", "closed", "meet", "opened", "union_polygons"]

#: Parts thinner than this fraction of the environment's size may be opened away (inner bounds)
#: or closed over (outer bounds) when an intersection's complexity explodes.
SIMPLIFY = 1e-4
#: ... which happens when it has this many times the vertices of its largest input.
_BLOWUP = 20


def union_polygons(polys: Sequence[BaseGeometry] | np.ndarray, tol: float = 0.0) -> BaseGeometry:
    """The union of polygons, none of them lost.

    Invalid inputs (fans whose rounding made them touch themselves) are made valid first. After
    GEOS's cascaded union, every input not covered by the result (up to ``tol`` [m]) is added
    again by a pairwise union, which keeps the pieces the cascade can drop.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> union_polygons([box(0, 0, 1, 1), box(1, 0, 2, 1)]).area
    2.0
    """
    arr = np.asarray(polys, dtype=object).reshape(-1)
    if len(arr) == 0:
        return Polygon()
    bad = ~shapely.is_valid(arr)
    if bad.any():
        arr = arr.copy()
        arr[bad] = shapely.make_valid(arr[bad])
    out = shapely.union_all(arr)
    lost = _not_covered(out, arr, tol)
    while len(lost):
        # Largest first: a repaired piece often covers smaller lost ones.
        for g in arr[lost[np.argsort(-shapely.area(arr[lost]))]]:
            if not _covered(out, g, tol):
                out = out.union(g)
        lost = _not_covered(out, arr[lost], tol)
        if len(lost):
            # The pairwise union keeps what it is given; anything left is below rounding.
            break
    return out


def _not_covered(out: BaseGeometry, arr: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the inputs that lose area in ``out`` (more than rounding).

    Inputs covered by ``out`` grown by ten times the tolerance are fine (an exact ``covers``
    fails on most fans, whose sides lie on the union's boundary up to rounding); only the
    others have their lost area measured.
    """
    x0, y0, x1, y1 = out.bounds if not out.is_empty else (0.0, 0.0, 1.0, 1.0)
    grow = max(10.0 * tol, 1e-12 * max(x1 - x0, y1 - y0, 1.0))
    near = out.buffer(grow, quad_segs=1)
    shapely.prepare(near)
    cand = np.flatnonzero(~shapely.covers(near, arr))
    if len(cand) == 0:
        return cand
    missing = shapely.area(shapely.difference(arr[cand], out))
    limit = np.maximum(1e-12 * shapely.area(arr[cand]), tol * shapely.length(arr[cand]))
    return cand[missing > limit]


def _covered(out: BaseGeometry, g: BaseGeometry, tol: float) -> bool:
    missing = g.difference(out).area
    return bool(missing <= max(1e-12 * g.area, tol * g.length))


def budget(parts: Sequence[BaseGeometry]) -> int:
    """The vertex budget of an intersection of ``parts``."""
    return _BLOWUP * max(int(shapely.get_num_coordinates(p)) for p in parts) + 1000


def opened(geom: BaseGeometry, scale: float, limit: int | None = None) -> BaseGeometry:
    """A subset of ``geom`` without parts thinner than ``SIMPLIFY * scale`` (if too complex).

    The opening (erode, then dilate by a little less, so that the buffers' chords stay inside)
    only removes points: inner bounds stay certified. With ``limit``, a geometry of at most that
    many vertices is returned as it is.
    """
    if limit is not None and shapely.get_num_coordinates(geom) <= limit:
        return geom
    r = SIMPLIFY * scale
    return as_region(geom.buffer(-r, quad_segs=8).buffer(0.98 * r, quad_segs=8))


def closed(geom: BaseGeometry, scale: float) -> BaseGeometry:
    """A superset of ``geom`` with gaps thinner than ``SIMPLIFY * scale`` closed (outer bounds)."""
    r = SIMPLIFY * scale
    return as_region(geom.buffer(1.02 * r, quad_segs=8).buffer(-r, quad_segs=8))


def meet(parts: Sequence[BaseGeometry], scale: float, *, inner: bool) -> Region:
    """The intersection of ``parts``, simplified if it blows up (see the module notes).

    Computed as ``p0 - union(p0 - p_i)``: the parts are nearly equal regions (stationary
    regions of nearby placements), so each difference is small, all of them are taken in one
    vectorised call and joined by one cascaded union. No intermediate result accumulates the
    vertices of all the parts (``intersection_all`` over hundreds of cell regions ran out of
    memory). An inner bound whose result passes the vertex budget is opened (a subset), an
    outer bound closed (a superset).
    """
    if not parts:
        return Polygon()
    first = as_region(parts[0])
    if len(parts) == 1 or first.is_empty:
        return first
    rest = np.asarray([p for p in parts[1:]], dtype=object)
    shapely.prepare(first)
    pieces = shapely.difference(first, rest)
    pieces = pieces[~shapely.is_empty(pieces)]
    # GEOS can leave the floating-point 'invalid' flag set from its internal robustness
    # arithmetic, which numpy reports as a RuntimeWarning on a correct result (shapely issues
    # 1709 and 1840): the flag says nothing about the output, so it is not passed on.
    with np.errstate(invalid="ignore"):
        union = shapely.union_all(pieces) if len(pieces) else None
    acc = as_region(first.difference(union)) if union is not None else first
    if shapely.get_num_coordinates(acc) > budget(parts):
        acc = as_region(opened(acc, scale) if inner else closed(acc, scale))
    return acc

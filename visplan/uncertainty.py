"""Sensor positional uncertainty (paper section 4).

If the sensor is commanded to ``p`` but may end up anywhere in the disc of radius ``eps`` around
it, a placement is safe only if the whole disc lies in the visibility region. The paper grows the
shadows by the uncertainty disc; equivalently the region is eroded by ``eps``:
``shrink(R, eps) = {p : disc(p, eps) subset R}``.

The result is conservative: every point of it is at least ``eps`` from the boundary of ``R``.
GEOS approximates the circular arcs of an erosion (around the region's reflex corners) by chords
whose end points lie *on* the arc, so the chords come closer than ``eps`` to the corner. With
``q`` segments a quadrant, GEOS splits an arc of angle ``A`` into ``round(A / (pi / 2q))``
equal chords (or one chord when that rounds to zero, and a single chord when the arc is very
short), so no chord spans more than ``1.5 * pi / (2q)`` and its midpoint lies at least
``eps' * cos(3 pi / (8 q))`` from the corner. Eroding by ``eps' = eps / cos(3 pi / (8 q))``
therefore keeps every point of the result at least ``eps`` from the boundary. GEOS's input
simplification before buffering only removes shallow *outward* corners on the side being eroded
(it shrinks the input), which keeps the result conservative too.

Frames and units: world frame, metres.
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Any

import shapely
from shapely.geometry.base import BaseGeometry

from visplan.errors import SceneError
from visplan.geometry import Region, arc_factor, as_region

__all__ = ["QUAD_SEGMENTS", "shrink"]

#: Segments a quadrant used to approximate the arcs of the erosion.
QUAD_SEGMENTS = 16

#: ``eps' / eps``: the chords of the arcs stay at least ``eps`` from the region's boundary.
_ARC_FACTOR = arc_factor(QUAD_SEGMENTS)


def shrink(region: Any, position_uncertainty: float) -> Region:
    """The placements that stay in ``region`` under a positional error of up to ``eps``.

    Paper section 4: the shadows grown by the uncertainty disc of radius
    ``eps = position_uncertainty``, that is, the region eroded by ``eps``.

    Parameters
    ----------
    region
        A Polygon or MultiPolygon [m] (for example from :func:`visplan.complete_visibility`).
    position_uncertainty
        The worst-case sensor placement error ``eps`` [m], at least 0.

    Returns
    -------
    Polygon or MultiPolygon
        A subset of ``{p : disc(p, eps) subset region}``: every point of it is at least ``eps``
        from the region's boundary (at most about ``0.3 %`` of ``eps`` farther than necessary).
        ``region`` itself when ``eps == 0``; empty when nothing survives.

    Raises
    ------
    SceneError
        ``eps`` negative, NaN or infinite, or ``region`` not polygonal or not a valid polygon
        (a bow-tie).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> s = shrink(box(0, 0, 4, 2), 0.5)      # inside the exact erosion, barely smaller
    >>> box(0.5, 0.5, 3.5, 1.5).contains(s), round(s.area, 2)
    (True, 2.99)
    >>> shrink(box(0, 0, 4, 2), 1.5).is_empty
    True
    """
    if isinstance(position_uncertainty, bool) or not isinstance(position_uncertainty, Real):
        raise SceneError(
            "position_uncertainty: expected a number of metres, got "
            f"{type(position_uncertainty).__name__}"
        )
    eps = float(position_uncertainty)
    if math.isnan(eps) or eps < 0.0:
        raise SceneError(f"position_uncertainty: must be a distance >= 0 m, got {eps}")
    if math.isinf(eps):
        raise SceneError("position_uncertainty: must be finite, got inf")
    if not isinstance(region, BaseGeometry) or region.geom_type not in (
        "Polygon",
        "MultiPolygon",
        "GeometryCollection",
    ):
        raise SceneError(f"region: expected a Polygon or MultiPolygon, got {type(region).__name__}")
    if not region.is_empty and not shapely.is_valid(region):
        reason = str(shapely.is_valid_reason(region))[:80]
        raise SceneError(
            f"region: not a valid polygon ({reason}); a bow-tie or a ring that "
            "crosses itself has no inside to shrink"
        )
    if eps == 0.0 or region.is_empty:
        return as_region(region)
    try:
        eroded = shapely.buffer(
            region, -eps * _ARC_FACTOR, quad_segs=QUAD_SEGMENTS, join_style="round"
        )
    except shapely.errors.ShapelyError as exc:  # pragma: no cover - defensive
        raise SceneError(f"region: could not be shrunk ({exc})") from exc
    return as_region(eroded)

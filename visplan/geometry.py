"""Validation of user geometry and small shared geometric helpers.

Everything that enters visplan from outside (a list of coordinates, a shapely polygon, a pose)
passes through :func:`as_polygon`, :func:`as_point` or :func:`as_pose`, which either return a
clean shapely object or raise :class:`~visplan.errors.SceneError` naming the object and the
reason. No raw shapely/GEOS exception escapes them.

Frames and units: world frame, metres, radians (DESIGN.md).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any, TypeAlias

import numpy as np
import shapely
from shapely.geometry import LinearRing, MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from visplan.errors import SceneError

__all__ = [
    "MAX_COORDINATE",
    "Region",
    "as_point",
    "as_polygon",
    "as_pose",
    "as_region",
    "polygons_of",
    "ring_edges",
    "wrap_angle",
]

#: Largest coordinate magnitude accepted [m]. Beyond it the tolerances used throughout (relative
#: to the scene size) stop meaning anything in double precision.
MAX_COORDINATE = 1.0e7

#: A placement region: a polygon, a multipolygon, or an empty polygon.
Region: TypeAlias = Polygon | MultiPolygon


def _real(value: Any, what: str) -> float:
    """One finite real number, or a SceneError that says what was wrong."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SceneError(f"{what}: expected a number, got {type(value).__name__} {value!r:.60}")
    try:
        x = float(value)
    except (OverflowError, ValueError) as exc:
        raise SceneError(f"{what}: {value!r:.60} is not representable as a float") from exc
    if not math.isfinite(x):
        raise SceneError(f"{what}: coordinate {x} is not finite")
    if abs(x) > MAX_COORDINATE:
        raise SceneError(f"{what}: coordinate {x:g} exceeds the limit of {MAX_COORDINATE:g} m")
    return x


def _coordinates(value: Any, what: str) -> list[tuple[float, float]]:
    if isinstance(value, (str, bytes, dict)) or not isinstance(value, (Sequence, np.ndarray)):
        raise SceneError(f"{what}: expected a list of [x, y] vertices, got {type(value).__name__}")
    pts: list[tuple[float, float]] = []
    for i, v in enumerate(value):
        if isinstance(v, (str, bytes, dict)) or not isinstance(v, (Sequence, np.ndarray)):
            raise SceneError(f"{what}: vertex {i}: expected [x, y], got {type(v).__name__}")
        if len(v) != 2:
            raise SceneError(f"{what}: vertex {i}: expected 2 coordinates, got {len(v)}")
        pts.append((_real(v[0], f"{what}: vertex {i}"), _real(v[1], f"{what}: vertex {i}")))
    return pts


def as_polygon(value: Any, what: str = "polygon") -> Polygon:
    """A validated simple polygon, counter-clockwise, without repeated vertices.

    Parameters
    ----------
    value
        A shapely ``Polygon`` (without holes) or a sequence of ``(x, y)`` vertices in metres, in
        either orientation, closed or not.
    what
        How the error message names the object (for example ``"obstacles[3] 'desk-1'"``).

    Raises
    ------
    SceneError
        Fewer than 3 distinct vertices, a NaN, infinite or huge coordinate, a self-intersection,
        zero area, holes, or not a polygon at all.

    Examples
    --------
    >>> as_polygon([[0, 0], [0, 1], [1, 1], [1, 0]]).exterior.is_ccw
    True
    >>> as_polygon([[0, 0], [1, 1], [1, 0], [0, 1]], "desk")
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: desk: the polygon intersects itself
    """
    if isinstance(value, Polygon):
        if value.is_empty:
            raise SceneError(f"{what}: the polygon is empty")
        if len(value.interiors):
            raise SceneError(f"{what}: polygons with holes are not supported")
        value = list(value.exterior.coords)
    elif isinstance(value, BaseGeometry):
        raise SceneError(f"{what}: expected a Polygon, got {value.geom_type}")
    pts = _coordinates(value, what)
    if len(pts) >= 2 and pts[0] == pts[-1]:
        pts.pop()
    dedup = [p for i, p in enumerate(pts) if i == 0 or p != pts[i - 1]]
    while len(dedup) > 1 and dedup[0] == dedup[-1]:
        dedup.pop()
    if len(set(dedup)) < 3:
        raise SceneError(
            f"{what}: a polygon needs at least 3 distinct vertices, got {len(set(dedup))}"
        )
    try:
        ring = LinearRing(dedup)
        simple = ring.is_simple
        poly = Polygon(ring)
        area = poly.area
        hull_area = poly.convex_hull.area
    except (shapely.errors.ShapelyError, ValueError, FloatingPointError) as exc:  # pragma: no cover
        raise SceneError(f"{what}: not a valid polygon ({exc})") from exc
    xs = [p[0] for p in dedup]
    ys = [p[1] for p in dedup]
    size = max(max(xs) - min(xs), max(ys) - min(ys))
    tiny = 1e-12 * size * size
    # Collinear vertices first (their ring also self-overlaps), then crossings, then slivers.
    if not math.isfinite(hull_area) or hull_area <= tiny or size == 0.0:
        raise SceneError(f"{what}: the polygon has zero area")
    if not simple or not poly.is_valid:
        raise SceneError(f"{what}: the polygon intersects itself")
    if not math.isfinite(area) or area <= tiny:  # pragma: no cover - simple rings have area
        raise SceneError(f"{what}: the polygon has zero area")
    return orient(poly, sign=1.0)


def as_point(value: Any, what: str = "point") -> tuple[float, float]:
    """A validated ``(x, y)`` pair [m]."""
    if isinstance(value, Point):
        value = (value.x, value.y)
    if isinstance(value, (str, bytes, dict)) or not isinstance(value, (Sequence, np.ndarray)):
        raise SceneError(f"{what}: expected [x, y], got {type(value).__name__}")
    if len(value) != 2:
        raise SceneError(f"{what}: expected 2 coordinates, got {len(value)}")
    return _real(value[0], what), _real(value[1], what)


def as_pose(value: Any, what: str = "pose") -> tuple[float, float, float]:
    """A validated pose ``(x [m], y [m], theta [rad])``; theta is wrapped to (-pi, pi]."""
    if isinstance(value, (str, bytes, dict)) or not isinstance(value, (Sequence, np.ndarray)):
        raise SceneError(f"{what}: expected [x, y, theta], got {type(value).__name__}")
    if len(value) != 3:
        raise SceneError(f"{what}: expected 3 numbers [x, y, theta], got {len(value)}")
    x, y, t = (_real(v, what) for v in value)
    return x, y, wrap_angle(t)


def wrap_angle(theta: float) -> float:
    """The angle in (-pi, pi] [rad]."""
    t = math.remainder(theta, 2.0 * math.pi)
    return math.pi if t == -math.pi else t


def polygons_of(geom: BaseGeometry) -> list[Polygon]:
    """The non-empty polygons of a polygonal geometry (Polygon, MultiPolygon or collection)."""
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    out: list[Polygon] = []
    for g in getattr(geom, "geoms", []):
        out.extend(polygons_of(g))
    return out


def as_region(geom: BaseGeometry) -> Region:
    """A polygonal geometry as a Polygon or MultiPolygon (lower-dimensional parts dropped)."""
    polys = [p for p in polygons_of(geom) if p.area > 0.0]
    if not polys:
        return Polygon()
    if len(polys) == 1:
        return polys[0]
    return MultiPolygon(polys)


def ring_edges(polys: Iterable[Polygon]) -> np.ndarray:
    """All edges of the polygons' exteriors and holes, as an ``(N, 2, 2)`` array [m]."""
    chunks = []
    for p in polys:
        for ring in (p.exterior, *p.interiors):
            c = np.asarray(ring.coords, dtype=float)
            chunks.append(np.stack([c[:-1], c[1:]], axis=1))
    if not chunks:
        return np.zeros((0, 2, 2))
    return np.concatenate(chunks, axis=0)

"""Validation of user geometry and small shared geometric helpers.

Everything that enters visplan from outside (a list of coordinates, a shapely polygon, a pose)
passes through :func:`as_polygon`, :func:`as_point` or :func:`as_pose`, which either return a
clean shapely object or raise :class:`~visplan.errors.SceneError` naming the object and the
reason. No raw shapely/GEOS exception escapes them.

Frames and units: world frame (x right, y up, angles counter-clockwise from +x), metres,
radians.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from itertools import chain
from typing import Any, TypeAlias

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from visplan.errors import SceneError

__all__ = [
    "MAX_COORDINATE",
    "MAX_VERTICES",
    "Region",
    "arc_factor",
    "as_point",
    "as_polygon",
    "as_polygons",
    "as_pose",
    "as_region",
    "counter_clockwise",
    "exterior_vertices",
    "polygons_of",
    "real_number",
    "ring_edges",
    "wrap_angle",
]

#: Largest coordinate magnitude accepted [m]. Beyond it the tolerances used throughout (relative
#: to the scene size) stop meaning anything in double precision.
MAX_COORDINATE = 1.0e7

#: Most vertices accepted in one polygon. The geometry built on a polygon (overlays, visibility
#: sweeps) grows at least linearly with it; a larger polygon is refused before any work is done.
MAX_VERTICES = 1_000_000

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


def real_number(
    value: Any,
    what: str,
    *,
    unit: str,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """A finite number in ``[low, high]`` (an end excluded when open), or a SceneError.

    The one numeric validator of the geometry functions' keyword arguments: the message names
    the argument, its unit and the allowed range.

    Examples
    --------
    >>> real_number(0.1, "resolution", unit="m", low=0.0, low_open=True)
    0.1
    >>> real_number(-1, "resolution", unit="m", low=0.0, low_open=True)
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: resolution: must be a finite number in (0, inf) m, got -1.0
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SceneError(f"{what}: expected a number [{unit}], got {type(value).__name__}")
    try:
        x = float(value)
    except (OverflowError, ValueError) as exc:  # pragma: no cover - huge numpy integers
        raise SceneError(f"{what}: not representable as a float") from exc
    too_low = x <= low if low_open else x < low
    too_high = x >= high if high_open else x > high
    if not math.isfinite(x) or too_low or too_high:
        lo = "(" if low_open or math.isinf(low) else "["
        hi = ")" if high_open or math.isinf(high) else "]"
        raise SceneError(
            f"{what}: must be a finite number in {lo}{low:g}, {high:g}{hi} {unit}, got {x}"
        )
    return x


#: The default chord tolerance of curved boundaries, as a fraction of the scene's size.
CHORD_TOLERANCE = 1e-4

#: The finest chord tolerance accepted, as a fraction of the scene's size: finer chords cost
#: vertices without precision (double-precision coordinates carry ~1e-16 relative).
MIN_CHORD_TOLERANCE = 1e-8


def chord_tolerance(value: Any, scale: float) -> float:
    """How far a polygon may stay inside a curved boundary [m]: ``value``, or the default.

    ``scale`` is the scene's size [m]; None gives ``CHORD_TOLERANCE * scale``. Values below
    ``MIN_CHORD_TOLERANCE * scale`` or above the scale are a SceneError naming ``tolerance``.
    """
    if value is None:
        return CHORD_TOLERANCE * scale
    return real_number(value, "tolerance", unit="m", low=MIN_CHORD_TOLERANCE * scale, high=scale)


def _is_sequence(value: Any) -> bool:
    return not isinstance(value, (str, bytes, dict)) and isinstance(value, (Sequence, np.ndarray))


def _coordinates(value: Any, what: str) -> np.ndarray:
    """The ``(k, 2)`` float array of a list of ``[x, y]`` vertices, checked all at once.

    The fast path converts the whole list with numpy and checks it with array operations; when
    that finds anything wrong the vertices are walked one by one to name the first bad one.
    """
    if not _is_sequence(value):
        raise SceneError(f"{what}: expected a list of [x, y] vertices, got {type(value).__name__}")
    if len(value) > MAX_VERTICES + 1:
        raise SceneError(
            f"{what}: {len(value)} vertices, more than the limit of {MAX_VERTICES:,} "
            "(visplan.geometry.MAX_VERTICES; raise it to accept larger polygons)"
        )
    arr = _numeric_array(value)
    if arr is not None:
        ok = np.isfinite(arr).all() and float(np.abs(arr).max(initial=0.0)) <= MAX_COORDINATE
        if ok:
            return arr
    pts: list[tuple[float, float]] = []
    for i, v in enumerate(value):
        if not _is_sequence(v):
            raise SceneError(f"{what}: vertex {i}: expected [x, y], got {type(v).__name__}")
        if len(v) != 2:
            raise SceneError(f"{what}: vertex {i}: expected 2 coordinates, got {len(v)}")
        pts.append((_real(v[0], f"{what}: vertex {i}"), _real(v[1], f"{what}: vertex {i}")))
    return np.asarray(pts, dtype=float).reshape(-1, 2)


def _numeric_array(value: Any) -> np.ndarray | None:
    """``value`` as a ``(k, 2)`` float array if it is plainly numeric (no bools, no strings)."""
    if isinstance(value, np.ndarray):
        arr = value
    else:
        try:
            arr = np.asarray(value)
        except (ValueError, TypeError, OverflowError):
            return None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.dtype.kind not in "fiu":
        return None
    if not isinstance(value, np.ndarray) and any(
        type(x) is bool
        for v in value
        for x in v  # numpy turns True into 1: refuse it here
    ):
        return None
    return arr.astype(float, copy=False)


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
        value = np.asarray(value.exterior.coords, dtype=float)
    elif isinstance(value, BaseGeometry):
        raise SceneError(f"{what}: expected a Polygon, got {value.geom_type}")
    pts = _coordinates(value, what)
    if len(pts) >= 2 and (pts[0] == pts[-1]).all():
        pts = pts[:-1]
    if len(pts):
        # Repeated consecutive vertices (the ring wraps around) are one vertex.
        keep = (pts != np.roll(pts, 1, axis=0)).any(axis=1)
        keep[0] = True
        dedup = pts[keep]
        while len(dedup) > 1 and (dedup[0] == dedup[-1]).all():
            dedup = dedup[:-1]
    else:
        dedup = pts
    distinct = len(np.unique(dedup, axis=0)) if len(dedup) else 0
    if distinct < 3:
        raise SceneError(f"{what}: a polygon needs at least 3 distinct vertices, got {distinct}")
    try:
        poly = shapely.polygons(dedup)
        valid = bool(shapely.is_valid(poly))
        area = float(poly.area)
        hull_area = float(poly.convex_hull.area)
    except (shapely.errors.ShapelyError, ValueError, FloatingPointError) as exc:  # pragma: no cover
        raise SceneError(f"{what}: not a valid polygon ({exc})") from exc
    span = dedup.max(axis=0) - dedup.min(axis=0)
    size = float(span.max())
    tiny = 1e-12 * size * size
    # Collinear vertices first (their ring also self-overlaps), then crossings, then slivers.
    if not math.isfinite(hull_area) or hull_area <= tiny or size == 0.0:
        raise SceneError(f"{what}: the polygon has zero area")
    if not valid:
        raise SceneError(f"{what}: the polygon intersects itself")
    if not math.isfinite(area) or area <= tiny:  # pragma: no cover - simple rings have area
        raise SceneError(f"{what}: the polygon has zero area")
    return orient(poly, sign=1.0)


def _plain_vertex_lists(values: Sequence[Any]) -> tuple[np.ndarray, np.ndarray] | None:
    """All of ``values`` as one ``(V, 2)`` float array and the ``(n,)`` vertex counts.

    Only when every value is a plain list or tuple of ``[x, y]`` lists or tuples of Python
    ``int`` and ``float`` (the form a scene file or a generator gives): the types are checked
    with a handful of passes over the flattened lists and the array is built in one call,
    instead of one numpy conversion per polygon. None for anything else (the caller then looks
    at each value on its own). Bools are refused here, as numpy would turn True into 1.
    """
    if not values or not set(map(type, values)) <= {list, tuple}:
        return None
    flat = list(chain.from_iterable(values))
    if not flat or not set(map(type, flat)) <= {list, tuple} or set(map(len, flat)) != {2}:
        return None
    if not set(map(type, chain.from_iterable(flat))) <= {float, int}:
        return None
    try:
        coords = np.array(flat, dtype=float)
    except (OverflowError, ValueError, TypeError):  # a Python int beyond the float range
        return None
    counts = np.fromiter(map(len, values), dtype=np.intp, count=len(values))
    return coords, counts


def _each_vertex_list(values: Sequence[Any]) -> tuple[np.ndarray, np.ndarray]:
    """The rings of ``values`` one at a time: ``(V, 2)`` coordinates and ``(n,)`` counts.

    A value that is neither a plainly numeric vertex list nor a hole-free polygon counts zero
    vertices, which sends it to :func:`as_polygon` to be named with its reason.
    """
    arrays: list[np.ndarray] = []
    for v in values:
        a: np.ndarray | None
        if isinstance(v, Polygon) and not v.is_empty and not v.interiors:
            ring = np.asarray(v.exterior.coords, dtype=float)
            a = ring if ring.shape[1:] == (2,) else None
        else:
            a = _numeric_array(v) if _is_sequence(v) and len(v) <= MAX_VERTICES + 1 else None
        arrays.append(a if a is not None else np.zeros((0, 2)))
    counts = np.fromiter(map(len, arrays), dtype=np.intp, count=len(arrays))
    coords = np.concatenate(arrays) if arrays else np.zeros((0, 2))
    return coords, counts


def as_polygons(values: Sequence[Any], names: Sequence[str]) -> list[Polygon]:
    """:func:`as_polygon` for many polygons at once (the obstacles of a large map).

    Plain vertex lists and polygons are checked together with array operations (one
    conversion of all the coordinates, one validity test, one area computation for all);
    anything the fast path does not accept goes through :func:`as_polygon` on its own, which
    names the polygon and the reason, so the messages are those of :func:`as_polygon`.

    Raises
    ------
    SceneError
        As :func:`as_polygon`, for the first bad polygon.
    """
    n = len(values)
    plain = _plain_vertex_lists(values)
    coords, given = plain if plain is not None else _each_vertex_list(values)
    counts = given.copy()
    # A closed ring (last vertex repeating the first) loses its last vertex.
    ends = np.cumsum(counts) - 1
    some = counts >= 2
    closed = np.zeros(n, dtype=bool)
    closed[some] = (coords[ends[some]] == coords[ends[some] - counts[some] + 1]).all(axis=1)
    keep = np.ones(len(coords), dtype=bool)
    keep[ends[closed]] = False
    coords = coords[keep]
    counts = counts - closed
    owner = np.repeat(np.arange(n), counts)
    wild = ~np.isfinite(coords).all(axis=1)
    wild[~wild] = np.abs(coords[~wild]).max(axis=1) > MAX_COORDINATE
    fast = (
        (counts >= 3)
        & (given <= MAX_VERTICES + 1)
        & (np.bincount(owner, weights=wild, minlength=n) == 0)
    )
    out: list[Polygon | None] = [None] * n
    if fast.any():
        rows = fast[owner]
        coords, counts = coords[rows], counts[fast]
        index = np.flatnonzero(fast)
        k = len(index)
        owner = np.repeat(np.arange(k), counts)
        starts = np.cumsum(counts) - counts
        # No repeated consecutive vertices (the slow path removes them and re-checks).
        nxt = np.roll(coords, -1, axis=0)
        last = starts + counts - 1
        nxt[last] = coords[starts]
        repeat = np.bincount(owner, weights=(coords == nxt).all(axis=1), minlength=k) > 0
        rings = shapely.linearrings(coords, indices=owner)
        polys = shapely.polygons(rings)
        span = (np.maximum.reduceat(coords, starts) - np.minimum.reduceat(coords, starts)).max(1)
        tiny = 1e-12 * span * span
        # A valid polygon with area has a convex hull with area: the hull test that tells
        # collinear vertices from crossings is left to the slow path, which names the reason.
        ok = ~repeat & shapely.is_valid(polys) & (shapely.area(polys) > tiny)
        # Reorienting copies a polygon: only the clockwise ones are rebuilt.
        turn = ok & ~shapely.is_ccw(rings)
        if turn.any():
            polys[turn] = counter_clockwise(polys[turn])
        for i, poly in zip(index[ok].tolist(), polys[ok], strict=True):
            out[i] = poly
    return [
        poly if poly is not None else as_polygon(values[i], names[i]) for i, poly in enumerate(out)
    ]


def counter_clockwise(polys: np.ndarray) -> np.ndarray:
    """The polygons of an object array with counter-clockwise exteriors and clockwise holes."""
    if hasattr(shapely, "orient_polygons"):  # shapely >= 2.1
        return np.asarray(shapely.orient_polygons(polys), dtype=object)
    return np.asarray([orient(p, sign=1.0) for p in polys], dtype=object)  # pragma: no cover


def as_point(value: Any, what: str = "point") -> tuple[float, float]:
    """A validated ``(x, y)`` pair [m]."""
    if isinstance(value, Point):
        value = (value.x, value.y)
    if not _is_sequence(value):
        raise SceneError(f"{what}: expected [x, y], got {type(value).__name__}")
    if len(value) != 2:
        raise SceneError(f"{what}: expected 2 coordinates, got {len(value)}")
    return _real(value[0], what), _real(value[1], what)


def as_pose(value: Any, what: str = "pose") -> tuple[float, float, float]:
    """A validated pose ``(x [m], y [m], theta [rad])``; theta is wrapped to (-pi, pi]."""
    if not _is_sequence(value):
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


def exterior_vertices(p: Polygon) -> np.ndarray:
    """The vertices of ``p``'s exterior in their order, shape ``(N, 2)`` [m], the closing
    repeat of the first left out."""
    return np.asarray(p.exterior.coords, dtype=float)[:-1]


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


def arc_factor(quad_segs: int) -> float:
    """How much to grow a radius so that GEOS's polygonised arcs stay outside the true circle.

    GEOS approximates a buffer's arcs by chords whose end points lie *on* the arc. With
    ``quad_segs`` segments a quadrant it splits an arc of angle ``A`` into
    ``round(A / (pi / 2q))`` equal chords (one chord when that rounds to zero), so no chord spans
    more than ``1.5 * pi / (2q)`` and its midpoint is at least ``r cos(3 pi / (8 q))`` from the
    centre. A radius grown by ``1 / cos(3 pi / (8 q))`` keeps every chord at least ``r`` away:
    an erosion by the grown radius stays ``r`` inside, a dilation covers the true disc.

    Examples
    --------
    >>> round(arc_factor(16), 6)
    1.002717
    """
    return 1.0 / math.cos(3.0 * math.pi / (8.0 * quad_segs))


def regular_polygon(radius: float, sides: int, *, outside: bool, phase: float = 0.0) -> np.ndarray:
    """The ``(sides, 2)`` vertices of a regular polygon about the origin [m].

    Inscribed in the circle of ``radius`` (vertices on it), or with ``outside`` circumscribed
    about it (edges tangent to it, vertices ``radius / cos(pi / sides)`` away). The first vertex
    is at angle ``phase`` [rad].
    """
    r = radius / math.cos(math.pi / sides) if outside else radius
    ang = phase + np.arange(sides) * (2.0 * math.pi / sides)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)])

"""Overlap regions and the non-overlap target A' of EDR (paper section 5, Figures 12 and 13).

The sensor confuses ``A_q`` (``q`` in the goal ``G``) with ``A_q'`` (``q'`` in the failure region
``H``) at a point that lies on an edge of each with the same outward normal. For every pair of
such edges the *overlap region* is ``O(e_i, e_j) = (e_i (+) G) & (e_j (+) H)``; ``O_alpha`` is
their union over the edges of orientation ``alpha``. The *non-overlap target* ``A'(q)`` is the
part of ``A_q``'s boundary outside the overlap regions of its orientation: one-sided segments,
each seen only from its outward side while the rest of ``A_q`` occludes.

This module holds the inputs of EDR (a goal or failure region is a polygon or a point, the
discrete case of 5.1), the target's edges and orientation classes, the overlap sets and the
non-overlap intervals of each edge, and the public functions :func:`overlap_regions`,
:func:`overlap_region` and :func:`non_overlap_target`.

Units: metres and radians; the target in its body frame, regions in the world frame.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiLineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from visplan.convex_pieces import is_convex
from visplan.environment import Environment
from visplan.errors import SceneError
from visplan.geometry import Region, as_point, as_polygon, real_number
from visplan.minkowski import minkowski_sum, segment_sum

__all__ = [
    "ANGLE_TOLERANCE",
    "POINT_SIZE",
    "Edge",
    "Overlap",
    "Place",
    "as_place",
    "check_angle",
    "check_disjoint",
    "edge_sweep",
    "good_intervals",
    "line_intervals",
    "non_overlap_target",
    "orientation_classes",
    "overlap_region",
    "overlap_regions",
    "overlaps_by_orientation",
    "parallel_edges",
    "placed",
    "split_body",
    "swept_through",
    "target_edges",
]

#: A region no wider than this fraction of the environment's size is a point (paper 5.1).
POINT_SIZE = 1e-6
#: Default angular tolerance for "the same orientation" [rad].
ANGLE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Place:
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


def as_place(value: Any, what: str, scale: float) -> Place:
    if isinstance(value, Point) or _is_pair(value):
        x, y = as_point(value, what)
        return Place(what, Point(x, y), np.array([x, y]), None)
    poly = as_polygon(value, what)
    x0, y0, x1, y1 = poly.bounds
    if math.hypot(x1 - x0, y1 - y0) <= POINT_SIZE * scale:
        c = poly.centroid
        return Place(what, Point(c.x, c.y), np.array([c.x, c.y]), None)
    return Place(what, poly, None, poly)


def check_angle(value: Any) -> float:
    """A validated ``angle_tolerance`` [rad], in ``[0, pi/2)``."""
    return real_number(
        value, "angle_tolerance", unit="rad", low=0.0, high=math.pi / 2, high_open=True
    )


def check_disjoint(g: Place, h: Place, tol: float) -> None:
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


def placed(a: Polygon, q: np.ndarray) -> Polygon:
    return affinity.translate(a, float(q[0]), float(q[1]))


def swept_through(env: Environment, a: Polygon, place: Place) -> Region:
    """``A (+) place``, validated to lie in free space."""
    name = f"target (swept through the {place.what})"
    if place.point is not None:
        return env.validate_target(placed(a, place.point), f"target (at the {place.what})")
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
class Edge:
    """An edge of the body-frame target, material on its left (CCW)."""

    a: np.ndarray
    b: np.ndarray
    u: np.ndarray  # unit direction a -> b
    n: np.ndarray  # unit outward normal
    length: float
    angle: float  # direction of the outward normal [rad]


def target_edges(a: Polygon) -> list[Edge]:
    c = np.asarray(orient(a, sign=1.0).exterior.coords, dtype=float)
    out = []
    for k in range(len(c) - 1):
        d = c[k + 1] - c[k]
        length = float(np.hypot(*d))
        u = d / length
        n = np.array([u[1], -u[0]])
        out.append(Edge(c[k], c[k + 1], u, n, length, math.atan2(n[1], n[0])))
    return out


def parallel_edges(edges: list[Edge], angle_tol: float) -> list[tuple[int, ...]]:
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


def orientation_classes(edges: list[Edge], parallel: list[tuple[int, ...]]) -> list[list[int]]:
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


def edge_sweep(e: Edge, place: Place) -> BaseGeometry:
    """``e (+) place``: where the edge can be with the reference point in the region."""
    return segment_sum(e.a, e.b, place.geom)


def line_intervals(
    origin: np.ndarray, u: np.ndarray, geom: BaseGeometry
) -> list[tuple[float, float]]:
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
            out.extend(line_intervals(origin, u, part))
    return out


def good_intervals(
    bad: list[tuple[float, float]], length: float, tol: float
) -> list[tuple[float, float]]:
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


class Overlap:
    """The overlap sets of one side: for edges parallel to ``e_i``, ``union e_j (+) other``."""

    def __init__(
        self, edges: list[Edge], parallel: list[tuple[int, ...]], other: Place, tol: float
    ):
        self.edges = edges
        self.parallel = parallel
        self.other = other
        self.tol = tol
        #: The other region is a point or a convex polygon: its sums with convex cells are
        #: convex (:func:`visplan.minkowski.convex_sum`).
        self.other_convex = other.poly is None or is_convex(other.poly)
        self._memo: dict[tuple[int, ...], BaseGeometry] = {}

    def grown(self, i: int) -> BaseGeometry:
        """The overlap set for edge ``i``, grown by the distance tolerance (a polygon)."""
        key = self.parallel[i]
        if key not in self._memo:
            parts = [edge_sweep(self.edges[j], self.other) for j in key]
            self._memo[key] = shapely.union_all(parts).buffer(self.tol, quad_segs=2)
        return self._memo[key]

    def pieces(self, q: np.ndarray) -> list[list[tuple[float, float]]]:
        """For each edge of ``A_q``, its non-overlap intervals (metres from its start)."""
        starts = [e.a + q for e in self.edges]
        lines = shapely.linestrings([[s, e.b + q] for s, e in zip(starts, self.edges, strict=True)])
        grown = np.asarray([self.grown(i) for i in range(len(self.edges))], dtype=object)
        # One vectorised call: the same intersection of each edge with its overlap set.
        cut = shapely.intersection(lines, grown)
        return [
            good_intervals(line_intervals(s, e.u, c), e.length, self.tol)
            for s, e, c in zip(starts, self.edges, cut, strict=True)
        ]


def split_body(
    edges: list[Edge], q: np.ndarray, goods: list[list[tuple[float, float]]], tol: float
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


def _default_tol(*geoms: BaseGeometry) -> float:
    x0, y0, x1, y1 = shapely.union_all([g for g in geoms]).bounds
    return 1e-9 * max(math.hypot(x1 - x0, y1 - y0), 1.0)


def overlaps_by_orientation(
    edges: list[Edge], parallel: list[tuple[int, ...]], g: Place, h: Place, tol: float
) -> list[tuple[float, BaseGeometry]]:
    out = []
    for cls in orientation_classes(edges, parallel):
        in_g = shapely.union_all([edge_sweep(edges[i], g) for i in cls])
        in_h = shapely.union_all([edge_sweep(edges[i], h) for i in cls])
        o = in_h.intersection(in_g.buffer(tol, quad_segs=2))
        if not o.is_empty and (o.area > 0.0 or o.length > tol):
            angle = math.atan2(*np.mean([edges[i].n for i in cls], axis=0)[::-1])
            out.append((angle, o))
    return out


def standalone_inputs(
    target: Any, goal: Any, failure: Any, angle_tolerance: Any
) -> tuple[Polygon, list[Edge], list[tuple[int, ...]], Place, Place, float]:
    a = as_polygon(target, "target")
    angle_tol = check_angle(angle_tolerance)
    probe = [a]
    for value, what in ((goal, "goal"), (failure, "failure")):
        pl = as_place(value, what, 0.0)
        probe.append(pl.geom)
    tol = _default_tol(*probe)
    scale = tol / 1e-9
    g = as_place(goal, "goal", scale)
    h = as_place(failure, "failure", scale)
    check_disjoint(g, h, tol)
    edges = target_edges(a)
    return a, edges, parallel_edges(edges, angle_tol), g, h, tol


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
    _, edges, parallel, g, h, tol = standalone_inputs(target, goal, failure, angle_tolerance)
    return overlaps_by_orientation(edges, parallel, g, h, tol)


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
    _, edges, parallel, g, h, tol = standalone_inputs(target, goal, failure, angle_tolerance)
    q = np.asarray(as_point(placement, "placement"))
    pt = Point(q)
    if g.geom.distance(pt) <= tol:
        other = h
    elif h.geom.distance(pt) <= tol:
        other = g
    else:
        raise SceneError(f"placement: {tuple(q)} is in neither the goal nor the failure region")
    goods = Overlap(edges, parallel, other, tol).pieces(q)
    lines = [
        LineString([e.a + q + s0 * e.u, e.a + q + s1 * e.u])
        for e, good in zip(edges, goods, strict=True)
        for s0, s1 in good
    ]
    return MultiLineString(lines)

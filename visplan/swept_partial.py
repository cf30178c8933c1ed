"""Partial visibility of a target translating through a goal (paper sections 3.2.2 and 3.2.3).

The wanted region is ``P(G) = {p : for every g in G, p sees part of A + g}`` minus the swept
area ``A (+) G``, for a target ``A`` given in its body frame at a fixed orientation and a goal
``G`` (the world region of its reference point). The paper's exact construction sweeps shadows
whose boundaries are conics; this module brackets ``P(G)`` between two polygonal bounds built
from the exact stationary algorithm:

* **inner (certified)**: split ``G`` into cells ``C`` of side at most ``resolution``. The part of
  the target common to every placement in a cell, ``K(C) = intersection of A + c over c in C``
  (the erosion of ``A`` by ``-C``), lies inside the target wherever it is in the cell, so whoever
  sees some point of ``K(C)`` sees the target anywhere in the cell. The inner bound is the
  intersection over cells of ``partial_visibility(K(C)) - A (+) C``. A cell whose common part is
  empty is split in four until it is not.
* **outer**: the intersection of the stationary regions ``partial_visibility(A + g)`` over a
  sample of placements ``g`` in ``G`` (the cells' corners and the goal's vertices), minus the
  swept area. Every placement of ``P(G)`` is in each of them.

Halving the resolution refines the grid (a sub-cell's common part contains its parent's) and adds
samples (the coarser grid's corners stay), so the inner bound grows, the outer bound shrinks and
their gap shrinks.

A target that may also rotate (``rotating=True``, any orientation about its reference point;
the paper gives no partial-visibility algorithm for it) keeps both bounds sound: the common
part is a polygon inside the disc that the target covers at every orientation, the swept area
is the goal grown by the target's radius (circumscribed for the inner bound, inscribed for the
outer), and the outer bound samples orientations too.

Work limits: a resolution is a finite cell size > 0 m; the grid it gives over the goal, and the
cells split from it, may have at most :data:`visplan.cells.MAX_CELLS` cells (estimated from the
goal's extent before anything is computed; a ``SceneError`` says the limit and the coarsest
resolution that fits). The many regions are intersected by :func:`visplan.overlay.meet`, whose
intermediate results never hold the vertices of all of them at once.

Units: metres, world frame; the target in its body frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from visplan.cells import (
    CellBudget,
    check_resolution,
    default_resolution,
    grid,
    split_in_four,
)
from visplan.environment import Environment, as_environment
from visplan.geometry import (
    Region,
    as_polygon,
    as_region,
    exterior_vertices,
    polygons_of,
    regular_polygon,
)
from visplan.minkowski import common_part, minkowski_sum
from visplan.overlay import meet, union_polygons
from visplan.stationary_partial import check_aim_uncertainty, clip_to_free, fan_union

__all__ = [
    "PartialBounds",
    "common_part",
    "minkowski_sum",
    "partial_visibility_bounds",
    "partial_visibility_bounds_details",
]

#: How often a cell with an empty common part is split in four before it is given up.
_MAX_SPLITS = 6


@dataclass(frozen=True)
class PartialBounds:
    """The inner and outer bound of a translating target's partial visibility region.

    Attributes
    ----------
    inner : Polygon or MultiPolygon
        Certified: every placement in it sees part of the target wherever it is in the goal [m].
    outer : Polygon or MultiPolygon
        Every placement that sees part of the target anywhere in the goal lies in it [m].
    gap_area : float
        ``area(outer) - area(inner)`` [m^2].
    resolution : float
        The largest cell side used [m].
    cells : list of Polygon
        The goal's cells (convex hulls of the goal's parts in the grid squares) [m].
    common_parts : list of BaseGeometry
        For each cell, the target's part common to all its placements in the cell, world frame.
    samples : ndarray, shape (S, 2)
        The placements of the reference point intersected for the outer bound [m].
    swept : Polygon or MultiPolygon
        The area the target sweeps through the goal, ``A (+) G`` [m].
    uncertified_area : float
        Goal area of cells given up because no common part was found even after splitting
        [m^2]; when positive the inner bound is empty.
    """

    inner: Region
    outer: Region
    gap_area: float
    resolution: float
    cells: list[Polygon] = field(default_factory=list)
    common_parts: list[BaseGeometry] = field(default_factory=list)
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    swept: Region = field(default_factory=Polygon)
    uncertified_area: float = 0.0


def _default_resolution(a: Polygon, g: Polygon) -> float:
    """Small enough that a square cell fits in the target's largest inscribed disc."""
    circle = shapely.maximum_inscribed_circle(a)
    return default_resolution(float(circle.length), g)


def _hull(geom: BaseGeometry) -> Polygon:
    h = geom.convex_hull
    return orient(h, sign=1.0) if isinstance(h, Polygon) else Polygon()


def _sees_some(env: Environment, k: Region, eps: float) -> BaseGeometry:
    """Placements that see some point of ``k`` (any of its parts; holes filled: see module),
    not yet clipped to free space (the bounds are clipped once, at the end)."""
    regions = []
    for part in polygons_of(k):
        if part.area <= 0.0:
            continue
        filled = orient(Polygon(part.exterior), sign=1.0)
        regions.append(fan_union(env, filled, eps, region_only=True))
    if not regions:
        return Polygon()
    return regions[0] if len(regions) == 1 else union_polygons(regions)


#: Sides of the polygons that stand in for discs when the target rotates.
DISC_SIDES = 64
#: Orientations sampled for the outer bound of a rotating target.
ROTATING_ORIENTATIONS = 8


def _disc(radius: float, *, outside: bool) -> Polygon:
    """A regular polygon inscribed in (or, with ``outside``, circumscribed about) a disc."""
    return Polygon(regular_polygon(radius, DISC_SIDES, outside=outside))


@dataclass(frozen=True)
class _Motion:
    """What the bounds need from the target's motion (translating, or rotating too)."""

    common_body: Polygon | None  # inside the target at every orientation (body frame)
    sweep_body: Polygon  # contains the target at every orientation (body frame)
    swept_inner: Region  # subset of the true swept area (subtracted from the outer bound)
    swept_outer: Region  # superset of it (validated, subtracted from the inner bound)
    orientations: tuple[float, ...]  # sampled for the outer bound [rad]


def _motion(a: Polygon, g: Polygon, rotating: bool) -> _Motion:
    if not rotating:
        swept = minkowski_sum(a, g)
        return _Motion(a, a, swept, swept, (0.0,))
    # Any orientation about the reference point: the target's union over orientations is the
    # disc of its radius, and the part common to all of them is the disc of the distance from
    # the reference point to its boundary (empty if the point lies outside the target).
    origin = Point(0.0, 0.0)
    r_max = float(np.max(np.hypot(*exterior_vertices(a).T)))
    r_in = float(a.exterior.distance(origin)) if a.contains(origin) else 0.0
    common = _disc(r_in, outside=False) if r_in > 0.0 else None
    sweep = _disc(r_max, outside=True)
    return _Motion(
        common,
        sweep,
        minkowski_sum(_disc(r_max, outside=False), g),
        minkowski_sum(sweep, g),
        tuple(k * 2.0 * math.pi / ROTATING_ORIENTATIONS for k in range(ROTATING_ORIENTATIONS)),
    )


def _validate(
    env: Environment, target: Any, goal: Any, rotating: bool
) -> tuple[Polygon, Polygon, _Motion]:
    a = as_polygon(target, "target")
    g = as_polygon(goal, "goal")
    rp = g.representative_point()
    env.validate_target(affinity.translate(a, rp.x, rp.y), "target (placed in the goal)")
    motion = _motion(a, g, rotating)
    swept = motion.swept_outer
    how = "rotating and translating" if rotating else "swept"
    env.validate_swept(swept, how)
    return a, g, motion


def partial_visibility_bounds_details(
    env: Environment,
    target: Any,
    goal: Any,
    *,
    resolution: float | None = None,
    aim_uncertainty: float = 0.0,
    rotating: bool = False,
) -> PartialBounds:
    """Inner and outer bounds of a translating target's partial visibility region, with detail.

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in its body frame, reference point at the origin [m].
    goal
        The world region of the reference point [m]; the orientation is fixed as given.
    resolution
        The largest cell side [m], a finite number > 0 that gives at most
        :data:`visplan.cells.MAX_CELLS` cells over the goal; None picks one that fits in the
        target's largest inscribed disc (and gives at most a few hundred cells).
    aim_uncertainty
        Applied to the inner bound's stationary regions [rad] (paper 4; keeps it certified).
    rotating
        The target may also turn to any orientation about its reference point. The common part
        is then the polygon inscribed in the disc of the distance from the reference point to
        the target's boundary (inside the target at every orientation), so the inner bound stays
        certified; the swept area is the goal grown by the target's radius (a circumscribed
        polygon, validated and subtracted from the inner bound; an inscribed one is subtracted
        from the outer bound); the outer bound also samples 8 orientations. If the reference
        point is outside the target nothing is common to all orientations: the inner bound is
        empty.

    Returns
    -------
    PartialBounds

    Raises
    ------
    SceneError
        A malformed target, goal or resolution, or a target whose sweep through the goal
        overlaps an obstacle or leaves the room.
    """
    env = as_environment(env)
    eps = check_aim_uncertainty(aim_uncertainty)
    r = check_resolution(resolution)
    a, g, motion = _validate(env, target, goal, bool(rotating))
    body = motion.common_body
    if r is None:
        r = _default_resolution(body if body is not None else a, g)
    cells_grid = grid(g, r, "goal")
    samples = cells_grid.samples
    work = CellBudget("goal")
    work.take(len(cells_grid.parts))

    cells: list[Polygon] = []
    commons: list[BaseGeometry] = []
    inner_parts: list[BaseGeometry] = []
    uncertified = 0.0 if body is not None else float(g.area)
    todo = [(part, 0) for part in cells_grid.parts] if body is not None else []
    while todo and body is not None:
        part, depth = todo.pop()
        cell = _hull(part)
        k = common_part(body, cell)
        if k.area <= 1e-12 * body.area:
            if depth >= _MAX_SPLITS:
                uncertified += part.area
                continue
            pieces = split_in_four(part)
            work.take(len(pieces))
            todo.extend((piece, depth + 1) for piece in pieces)
            continue
        cells.append(cell)
        commons.append(k)
        inner_parts.append(_sees_some(env, k, eps))
    if uncertified > 0.0 or not inner_parts:
        inner: Region = Polygon()
    else:
        # The intersection over cells of (seen - body (+) cell) is the intersection of the
        # seen regions minus the union of the cells' swept areas: one Minkowski sum.
        swept_cells = [
            minkowski_sum(motion.sweep_body, orient(p, sign=1.0))
            for p in polygons_of(shapely.union_all(cells))
        ]
        inner = as_region(
            meet(inner_parts, env.scale, inner=True).difference(shapely.union_all(swept_cells))
        )

    placed = [
        _placed(a, float(x), float(y), theta) for x, y in samples for theta in motion.orientations
    ]
    outer_parts = [fan_union(env, p, 0.0, region_only=True) for p in placed]
    # Each sampled region excludes its own placement of the target; so does their meet.
    keep_out = shapely.union_all([motion.swept_inner, *placed])
    outer = clip_to_free(env, meet(outer_parts, env.scale, inner=False), keep_out)
    # The inner bound is inside each sampled stationary region up to rounding; make it exact.
    inner = as_region(inner.intersection(outer)) if not inner.is_empty else inner
    return PartialBounds(
        inner=inner,
        outer=outer,
        gap_area=float(outer.area - inner.area),
        resolution=r,
        cells=cells,
        common_parts=commons,
        samples=samples,
        swept=motion.swept_outer,
        uncertified_area=uncertified,
    )


def _placed(a: Polygon, x: float, y: float, theta: float) -> Polygon:
    """The body-frame target turned by ``theta`` [rad] about the origin, then moved to (x, y)."""
    if theta != 0.0:
        a = orient(affinity.rotate(a, theta, origin=(0.0, 0.0), use_radians=True), sign=1.0)
    return affinity.translate(a, x, y)


def partial_visibility_bounds(
    env: Environment,
    target: Any,
    goal: Any,
    *,
    resolution: float | None = None,
    rotating: bool = False,
) -> tuple[Region, Region]:
    """Certified inner and outer bounds of the partial visibility region over a goal (3.2.2).

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in its body frame, reference point at the origin [m].
    goal
        The world region of the reference point [m]; fixed orientation unless ``rotating``.
    resolution
        The largest cell side [m] (None: automatic). The gap between the bounds shrinks as it
        shrinks.
    rotating
        The target may also turn to any orientation (see
        :func:`partial_visibility_bounds_details` for how the bounds hold then).

    Returns
    -------
    (inner, outer)
        Polygons or MultiPolygons [m], ``inner`` inside ``outer``: every placement in ``inner``
        sees part of the target wherever it is in the goal; every placement that does lies in
        ``outer``. See :func:`partial_visibility_bounds_details` for the gap and the cells.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]],
    ...                           [[[2.5, 0], [3.5, 0], [3.5, 2], [2.5, 2]]])
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> goal = [[1, 1], [1.5, 1], [1.5, 1.5], [1, 1.5]]
    >>> inner, outer = partial_visibility_bounds(env, square, goal, resolution=0.25)
    >>> inner.difference(outer).area < 1e-9 and inner.area > 0
    True
    """
    b = partial_visibility_bounds_details(
        env, target, goal, resolution=resolution, rotating=rotating
    )
    return b.inner, b.outer

"""Complete visibility regions of a stationary, translating or rotating target (paper 3.1).

A sensor at ``p`` has an *unobstructed view* of a target when no segment from ``p`` to a point of
the target crosses an obstacle (paper 3.1.1). For a target moving through a goal region the
whole swept area must be seen, and as the paper notes (3.1.2) only the convex hull ``K`` of the
swept area matters:

* stationary target ``A`` (world frame): ``K = CH(A)``;
* translating target at a fixed orientation: ``K = CH(A) (+) CH(G)`` (Minkowski sum of hulls,
  which equals ``CH(A (+) G)``);
* translating and rotating target: the swept goal ``M(G, A) = G (+) disc(r)`` with ``r`` the
  target's radius (the largest distance from its reference point to a vertex); ``K = conv(M)``,
  whose boundary consists of the tangents between the discs at the goal's hull vertices.

The region is ``{p : conv({p} u K) lies in the boundary and meets no obstacle interior}``
minus ``K``: the single cell of the arrangement of obstacles and visibility rays that contains
the target. :mod:`visplan.shadows` computes it exactly, as free space minus the shadows.

Frames and units: world frame, metres. The target of a goal is given in its body frame with its
reference point at the origin; the goal is the world region of the reference point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from shapely.geometry import MultiPoint, Polygon
from shapely.geometry.polygon import orient

from visplan.environment import Environment, as_environment
from visplan.errors import SceneError
from visplan.geometry import Region, as_polygon, as_region, polygons_of, regular_polygon
from visplan.minkowski import minkowski_sum, without_slivers
from visplan.shadows import inner_tangents, shadow_union, visibility_rays

__all__ = [
    "ARC_TOLERANCE",
    "CompleteVisibility",
    "complete_visibility",
    "complete_visibility_details",
    "swept_hull",
    "swept_target",
]

#: Relative tolerance of the polygonised discs of a rotating target: the circumscribed polygon
#: used for ``M(G, A)`` lies at most ``ARC_TOLERANCE * r`` outside the true disc of radius ``r``
#: (and never inside it, so the computed region is a subset of the true one).
ARC_TOLERANCE = 1.0e-3


@dataclass(frozen=True)
class CompleteVisibility:
    """The complete visibility region and what it was made of (for drawings and reports).

    Attributes
    ----------
    region : Polygon or MultiPolygon
        Placements [m] with an unobstructed view of ``hull``.
    hull : Polygon
        ``K``, the convex hull of the (swept) target [m].
    swept : Polygon or MultiPolygon
        The area the target covers: the stationary target, ``A (+) G``, or ``M(G, A)`` [m].
    shadows : Polygon or MultiPolygon
        The shadows inside the room, outside the obstacles: ``boundary - obstacles - region - K``.
    tangents : ndarray, shape (T, 2, 2)
        The unblocked local inner tangents, from a vertex of ``K`` to an obstacle vertex [m].
    visibility_rays : ndarray, shape (T, 2, 2)
        Each tangent continued from its obstacle vertex to the first edge it meets [m].
    """

    region: Region
    hull: Polygon
    swept: Region
    shadows: Region
    tangents: np.ndarray
    visibility_rays: np.ndarray


def _disc_polygon(radius: float) -> np.ndarray:
    """Vertices of a regular polygon circumscribing the disc of ``radius`` [m] at the origin,
    with enough sides that its vertices are at most ``ARC_TOLERANCE * radius`` outside it."""
    n = max(8, math.ceil(math.pi / math.acos(1.0 / (1.0 + ARC_TOLERANCE))))
    return regular_polygon(radius, n, outside=True, phase=math.pi / n)


def _radius(target: Polygon) -> float:
    c = np.asarray(target.exterior.coords, dtype=float)
    return float(np.hypot(c[:, 0], c[:, 1]).max())


def _inputs(target: Any, goal: Any, rotating: bool) -> tuple[Polygon, Polygon | None]:
    if not isinstance(rotating, (bool, np.bool_)):
        raise SceneError(f"rotating: expected True or False, got {rotating!r:.40}")
    poly = as_polygon(target, "target")
    if goal is None:
        if rotating:
            raise SceneError("rotating: a rotating target needs a goal region (goal=...)")
        return poly, None
    return poly, as_polygon(goal, "goal")


def swept_target(target: Any, goal: Any = None, *, rotating: bool = False) -> Region:
    """The area covered by the target while its reference point moves through ``goal``.

    Parameters
    ----------
    target
        Stationary (``goal is None``): the target in world coordinates [m]. Otherwise in its
        body frame, reference point at the origin [m].
    goal
        The world region of the reference point [m], or None.
    rotating
        Any orientation: the swept goal ``M(G, A) = G (+) disc(r)`` (paper 3.1.2), with the disc
        polygonised from outside (circumscribed, see :data:`ARC_TOLERANCE`).

    Returns
    -------
    Polygon or MultiPolygon
        ``A``, ``A (+) G`` or ``M(G, A)`` [m].

    Examples
    --------
    >>> swept_target([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
    ...              [[0, 0], [2, 0], [2, 1], [0, 1]]).area
    6.0
    """
    a, g = _inputs(target, goal, rotating)
    if g is None:
        return a
    if rotating:
        return minkowski_sum(g, Polygon(_disc_polygon(_radius(a))))
    return minkowski_sum(a, g)


def swept_hull(target: Any, goal: Any = None, *, rotating: bool = False) -> Polygon:
    """``K``: the convex hull of the swept target (paper 3.1.2), in world coordinates [m].

    ``CH(A)`` for a stationary target; ``CH(A) (+) CH(G)`` for a translating one, computed as the
    hull of the sums of vertices; ``conv(M(G, A))``, the hull of circumscribed discs of radius
    ``r`` at the goal's vertices, for a rotating one.

    Examples
    --------
    >>> swept_hull([[0, 0], [1, 0], [0, 1]], [[0, 0], [1, 0], [1, 1], [0, 1]]).area
    3.5
    """
    a, g = _inputs(target, goal, rotating)
    va = np.asarray(a.exterior.coords, dtype=float)[:-1]
    if g is None:
        return _convex(va)
    vg = np.asarray(g.exterior.coords, dtype=float)[:-1]
    vb = _disc_polygon(_radius(a)) if rotating else va
    return _convex((vg[:, None, :] + vb[None, :, :]).reshape(-1, 2))


def _convex(points: np.ndarray) -> Polygon:
    hull = MultiPoint(points).convex_hull
    assert isinstance(hull, Polygon) and hull.area > 0.0
    return orient(hull, sign=1.0)


def _validate_swept(env: Environment, swept: Region, what: str) -> None:
    """SceneError if the swept area overlaps an obstacle or leaves the boundary."""
    for part in polygons_of(swept):
        if not part.interiors:
            env.validate_target(part, what)
            continue
        tol = env.tolerance * max(part.length, 1.0)
        outside = part.difference(env.boundary).area
        if outside > tol:
            raise SceneError(f"{what}: leaves the boundary ({outside:.3g} m^2 outside)")
        overlap = part.intersection(env.obstacle_union).area if env.obstacles else 0.0
        if overlap > tol:
            raise SceneError(f"{what}: overlaps an obstacle ({overlap:.3g} m^2)")


def _prepare(
    env: Any, target: Any, goal: Any, rotating: bool
) -> tuple[Environment, Polygon, Region]:
    env = as_environment(env)
    a, g = _inputs(target, goal, rotating)
    if g is None:
        env.validate_target(a, "target")
        return env, swept_hull(a), a
    # Validation uses the exact A (+) G, or for a rotating target the disc polygonised from
    # inside (GEOS buffer): the circumscribed one would reject targets that only touch a wall.
    if rotating:
        inner = g.buffer(_radius(a), quad_segs=32)
        _validate_swept(env, inner, "target swept through the goal (rotating)")
    else:
        _validate_swept(env, minkowski_sum(a, g), "target swept through the goal")
    return env, swept_hull(a, g, rotating=rotating), swept_target(a, g, rotating=rotating)


def _region(env: Environment, hull: Polygon) -> tuple[Region, Any]:
    bad = shadow_union(env, hull)
    region = env.boundary.difference(bad).difference(hull)
    # Overlay noise along shadow rays that run exactly along an edge: drop slivers.
    return without_slivers(region, env.tolerance * env.scale), bad


def complete_visibility(
    env: Environment, target: Any, goal: Any = None, *, rotating: bool = False
) -> Region:
    """The placements with an unobstructed view of the target (paper 3.1, Theorem 1).

    Parameters
    ----------
    env
        The environment.
    target
        ``goal is None``: a stationary target polygon in world coordinates [m] (its complete
        visibility is that of its convex hull). Otherwise the target in its body frame with its
        reference point at the origin [m].
    goal
        The world region [m] that the target's reference point may occupy, or None.
    rotating
        With a goal: the target may also take any orientation (swept goal ``M(G, A)``).

    Returns
    -------
    Polygon or MultiPolygon
        The set of ``p`` such that ``conv({p} u K)`` stays inside the boundary and meets no
        obstacle interior, minus ``K`` (the hull of the swept target, :func:`swept_hull`). Its
        vertices are where visibility rays meet edges. Empty when no placement sees the target.

    Raises
    ------
    SceneError
        A malformed target or goal (the message names ``target`` or ``goal``), or a (swept)
        target that overlaps an obstacle or leaves the boundary.

    Examples
    --------
    >>> env = Environment([[0, 0], [10, 0], [10, 10], [0, 10]], [[[4, 4], [6, 4], [6, 6], [4, 6]]])
    >>> region = complete_visibility(env, [[1, 4.5], [2, 4.5], [2, 5.5], [1, 5.5]])
    >>> from shapely.geometry import Point
    >>> region.contains(Point(1.5, 8)), region.contains(Point(8, 5))
    (True, False)
    """
    env, hull, _ = _prepare(env, target, goal, rotating)
    return _region(env, hull)[0]


def complete_visibility_details(
    env: Environment, target: Any, goal: Any = None, *, rotating: bool = False
) -> CompleteVisibility:
    """:func:`complete_visibility` with its construction: hull, tangents, rays and shadows.

    The arguments are those of :func:`complete_visibility`. The tangents and visibility rays are
    the paper's (3.1.1 steps 1 and 2, Figures 5 and 6); they are computed for drawing and are
    not needed for the region itself.
    """
    env, hull, swept = _prepare(env, target, goal, rotating)
    region, bad = _region(env, hull)
    shadows = as_region(
        env.boundary.intersection(bad).difference(env.obstacle_union).difference(hull)
        if env.obstacles
        else env.boundary.intersection(bad).difference(hull)
    )
    tangents = inner_tangents(env, hull)
    return CompleteVisibility(
        region=region,
        hull=hull,
        swept=swept,
        shadows=shadows,
        tangents=tangents,
        visibility_rays=visibility_rays(env, tangents),
    )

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

**A goal that is not convex.** The hull rule asks the sensor to see all of ``K`` at once, which
is exact for a convex goal but not otherwise: an obstacle in the notch of an L-shaped goal lies
in ``K``, so no placement qualifies, although many see the target wherever it is in the goal.
The placements that see the target (its hull ``CH(A)``, as for a stationary target) at every
position ``g`` of the goal are ``R = intersection over g of R(CH(A) + g)``. Cut the goal into
convex pieces ``G_i`` (:func:`visplan.convex_pieces.convex_pieces`): ``conv({p} u (CH(A) (+)
G_i))`` is the union over ``g`` in ``G_i`` of ``conv({p} u (CH(A) + g))`` (a point
``l p + (1 - l)(k + g)`` of the one lies in the other), so the intersection over ``G_i`` is the
paper's region of the convex ``K_i = CH(A) (+) G_i``, and ``R`` is the intersection of those,
minus every ``K_i``: free space minus the union of all the pieces' shadows.

``goal_pieces="convex"`` computes that exact region. The default, ``goal_pieces="hull"``, stays
the paper's single hull, the meaning the public API gives complete visibility over a goal, so that
what callers computed before does not change; its region lies inside the exact one (a sensor
that sees all of ``K`` sees every ``K_i``, and ``K`` contains them all): never wrong, only
smaller. For a convex goal the two are one and the same computation. A rotating target is the
disc it sweeps (the paper's model), and the pieces are ``conv(G_i (+) disc(r))``.

A stationary target keeps its hull (the API's rule): a sensor must see ``CH(A)``, notches included.
A goal watched as floor rather than as a solid body (:func:`goal_visibility`, what
:func:`visplan.plan_viewpoint` watches without a target) is seen point by point under
``goal_pieces="convex"``: the pieces are the goal's own convex pieces.

**Touching obstacles.** Where obstacles touch at a point (a *pinch point*,
:attr:`visplan.environment.Environment.pinch_points`) a sight line through the point counts as
blocked. Complete visibility needs nothing for it: ``conv({p} u K)`` is two-dimensional, so if
it contains a pinch point and meets no obstacle interior, its tangent cone there is a convex
wedge of free directions, within one of the free wedges around the point, and no segment inside
it passes from one wedge to another (and the shadow of a closed obstacle includes those of its
boundary points).

Frames and units: world frame, metres. The target of a goal is given in its body frame with its
reference point at the origin; the goal is the world region of the reference point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon
from shapely.geometry.polygon import orient

from visplan.convex_pieces import convex_pieces
from visplan.environment import Environment, as_environment
from visplan.errors import SceneError
from visplan.geometry import Region, as_polygon, as_region, polygons_of, regular_polygon
from visplan.minkowski import minkowski_sum, without_slivers
from visplan.shadows import inner_tangents, shadow_union, visibility_rays

__all__ = [
    "ARC_TOLERANCE",
    "GOAL_PIECES",
    "CompleteVisibility",
    "complete_visibility",
    "complete_visibility_details",
    "goal_visibility",
    "goal_visibility_details",
    "piece_hulls",
    "swept_hull",
    "swept_target",
]

#: The rules for a goal (module notes): ``"hull"``, the paper's one hull of the swept area (the
#: default); ``"convex"``, the exact region, intersected over the goal's convex pieces.
GOAL_PIECES = ("hull", "convex")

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
    piece_hulls : tuple of Polygon
        The convex sets seen completely: ``(hull,)`` under the hull rule, for a stationary
        target and for a convex goal; otherwise one ``K_i`` per convex piece of the goal [m]
        (module notes). The region lies outside all of them; tangents, rays and shadows are
        those of every piece.
    """

    region: Region
    hull: Polygon
    swept: Region
    shadows: Region
    tangents: np.ndarray
    visibility_rays: np.ndarray
    piece_hulls: tuple[Polygon, ...] = ()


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


def _goal_rule(goal_pieces: Any) -> str:
    if not isinstance(goal_pieces, str) or goal_pieces not in GOAL_PIECES:
        raise SceneError(
            f"goal_pieces: {goal_pieces!r:.40} is not one of {', '.join(map(repr, GOAL_PIECES))}"
        )
    return goal_pieces


def piece_hulls(
    target: Any, goal: Any = None, *, rotating: bool = False, goal_pieces: str = "hull"
) -> tuple[Polygon, ...]:
    """The convex sets a sensor must see completely, one per convex piece of the goal [m].

    ``(swept_hull(target, goal),)`` for a stationary target, a convex goal or
    ``goal_pieces="hull"``; otherwise ``swept_hull(target, G_i)`` for each convex piece ``G_i``
    of the goal (:func:`visplan.convex_pieces.convex_pieces`). Their union contains the swept
    target and lies in its hull.

    Examples
    --------
    >>> square = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    >>> ell = [[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3]]
    >>> len(piece_hulls(square, ell, goal_pieces="convex")), len(piece_hulls(square, ell))
    (2, 1)
    """
    rule = _goal_rule(goal_pieces)
    a, g = _inputs(target, goal, rotating)
    if g is None or rule == "hull":
        return (swept_hull(a, g, rotating=rotating),)
    return tuple(swept_hull(a, part, rotating=rotating) for part in convex_pieces(g, "goal"))


def _prepare(
    env: Any, target: Any, goal: Any, rotating: bool, goal_pieces: str
) -> tuple[Environment, Polygon, Region, tuple[Polygon, ...]]:
    env = as_environment(env)
    rule = _goal_rule(goal_pieces)
    a, g = _inputs(target, goal, rotating)
    if g is None:
        env.validate_target(a, "target")
        hull = swept_hull(a)
        return env, hull, a, (hull,)
    # Validation uses the exact A (+) G, or for a rotating target the disc polygonised from
    # inside (GEOS buffer): the circumscribed one would reject targets that only touch a wall.
    if rotating:
        inner = g.buffer(_radius(a), quad_segs=32)
        _validate_swept(env, inner, "target swept through the goal (rotating)")
    else:
        _validate_swept(env, minkowski_sum(a, g), "target swept through the goal")
    hulls = piece_hulls(a, g, rotating=rotating, goal_pieces=rule)
    hull = hulls[0] if len(hulls) == 1 else swept_hull(a, g, rotating=rotating)
    return env, hull, swept_target(a, g, rotating=rotating), hulls


def _region(env: Environment, hulls: tuple[Polygon, ...]) -> tuple[Region, Any, Any]:
    """The placements that see every one of the convex ``hulls`` completely, the union of
    their shadows (obstacles included), and the union of the hulls."""
    if len(hulls) == 1:
        bad, inside = shadow_union(env, hulls[0]), hulls[0]
    else:
        bad = shapely.union_all([shadow_union(env, k) for k in hulls])
        inside = shapely.union_all(hulls)
    region = env.boundary.difference(bad).difference(inside)
    # Overlay noise along shadow rays that run exactly along an edge: drop slivers.
    return without_slivers(region, env.tolerance * env.scale), bad, inside


def complete_visibility(
    env: Environment,
    target: Any,
    goal: Any = None,
    *,
    rotating: bool = False,
    goal_pieces: str = "hull",
) -> Region:
    """The placements with an unobstructed view of the target (paper 3.1, Theorem 1).

    Parameters
    ----------
    env : Environment
        The environment.
    target : Polygon or sequence of (x, y)
        ``goal is None``: a stationary target polygon in world coordinates [m] (its complete
        visibility is that of its convex hull). Otherwise the target in its body frame with its
        reference point at the origin [m].
    goal : Polygon or sequence of (x, y), optional
        The world region [m] that the target's reference point may occupy, or None. Any simple
        polygon: convex or not.
    rotating : bool
        With a goal: the target may also take any orientation (swept goal ``M(G, A)``).
    goal_pieces : {"hull", "convex"}
        With a goal that is not convex: ``"hull"`` (the default, the paper's rule and
        the API's meaning) sees one hull of the whole swept area, which also asks to see the
        goal's notches; ``"convex"`` gives the exact region, the placements that see the target
        wherever it is in the goal (the intersection of the regions of the goal's convex
        pieces, module notes), a superset of the hull rule's. The same for a convex goal;
        ignored without a goal.

    Returns
    -------
    Polygon or MultiPolygon
        The set of ``p`` such that ``conv({p} u K)`` stays inside the boundary and meets no
        obstacle interior for every piece hull ``K`` (:func:`piece_hulls`; under the hull rule
        the hull of the swept target, :func:`swept_hull`), minus those hulls. Its vertices are
        where visibility rays meet edges. Empty when no placement sees the target.

    Raises
    ------
    SceneError
        A malformed target or goal (the message names ``target`` or ``goal``), a (swept)
        target that overlaps an obstacle or leaves the boundary, or an unknown ``goal_pieces``.

    Notes
    -----
    A sight line through a point where obstacles touch counts as blocked; complete visibility
    needs nothing special for it (module notes).

    Examples
    --------
    >>> env = Environment([[0, 0], [10, 0], [10, 10], [0, 10]], [[[4, 4], [6, 4], [6, 6], [4, 6]]])
    >>> region = complete_visibility(env, [[1, 4.5], [2, 4.5], [2, 5.5], [1, 5.5]])
    >>> from shapely.geometry import Point
    >>> region.contains(Point(1.5, 8)), region.contains(Point(8, 5))
    (True, False)

    An obstacle in the notch of an L-shaped goal: the paper's hull rule finds nothing, while
    the sensor at (3, 3) sees the target at every position in the goal.

    >>> notch = [[3.5, 3.5], [4, 3.5], [4, 4], [3.5, 4]]
    >>> env = Environment([[0, 0], [10, 0], [10, 10], [0, 10]], [notch])
    >>> ell = [[1, 1], [6, 1], [6, 2], [2, 2], [2, 6], [1, 6]]
    >>> dot = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    >>> complete_visibility(env, dot, ell).is_empty
    True
    >>> complete_visibility(env, dot, ell, goal_pieces="convex").contains(Point(3, 3))
    True
    """
    env, _, _, hulls = _prepare(env, target, goal, rotating, goal_pieces)
    return _region(env, hulls)[0]


def complete_visibility_details(
    env: Environment,
    target: Any,
    goal: Any = None,
    *,
    rotating: bool = False,
    goal_pieces: str = "hull",
) -> CompleteVisibility:
    """:func:`complete_visibility` with its construction: hulls, tangents, rays and shadows.

    The arguments are those of :func:`complete_visibility`. The tangents and visibility rays are
    the paper's (3.1.1 steps 1 and 2, Figures 5 and 6), of every piece hull; they are computed
    for drawing and are not needed for the region itself.
    """
    env, hull, swept, hulls = _prepare(env, target, goal, rotating, goal_pieces)
    return _details(env, hull, swept, hulls)


def _details(
    env: Environment, hull: Polygon, swept: Region, hulls: tuple[Polygon, ...]
) -> CompleteVisibility:
    region, bad, inside = _region(env, hulls)
    shadows = as_region(
        env.boundary.intersection(bad).difference(env.obstacle_union).difference(inside)
        if env.obstacles
        else env.boundary.intersection(bad).difference(inside)
    )
    tangents = np.concatenate([inner_tangents(env, k) for k in hulls]).reshape(-1, 2, 2)
    return CompleteVisibility(
        region=region,
        hull=hull,
        swept=swept,
        shadows=shadows,
        tangents=tangents,
        visibility_rays=visibility_rays(env, tangents),
        piece_hulls=hulls,
    )


def goal_visibility(env: Environment, goal: Any, *, goal_pieces: str = "hull") -> Region:
    """The placements that see every point of a goal region completely (paper 3.1).

    The goal is watched as an area of floor, not as a solid body: what must be seen is each of
    its points, which is the paper's stationary target for a convex goal and, for one that is
    not convex, the intersection of the regions of its convex pieces (a point target
    translating through the goal). This is what :func:`visplan.plan_viewpoint` watches when it
    is given no target.

    Parameters
    ----------
    env : Environment
        The environment.
    goal : Polygon or sequence of (x, y)
        The goal region [m], world frame, any simple polygon, in free space.
    goal_pieces : {"hull", "convex"}
        ``"hull"`` (default): the paper's rule, the goal's hull as a stationary target, exactly
        :func:`complete_visibility` of the goal; ``"convex"``: every point of the goal.

    Returns
    -------
    Polygon or MultiPolygon
        The placements, outside the goal (outside its hull under the hull rule) [m].

    Raises
    ------
    SceneError
        A malformed goal, one that overlaps an obstacle or leaves the room, or an unknown
        ``goal_pieces``.

    Examples
    --------
    >>> notch = [[3.5, 3.5], [4, 3.5], [4, 4], [3.5, 4]]
    >>> env = Environment([[0, 0], [10, 0], [10, 10], [0, 10]], [notch])
    >>> ell = [[1, 1], [6, 1], [6, 2], [2, 2], [2, 6], [1, 6]]
    >>> goal_visibility(env, ell).is_empty
    True
    >>> goal_visibility(env, ell, goal_pieces="convex").is_empty
    False
    """
    env, _, hulls = _prepare_goal(env, goal, goal_pieces)
    return _region(env, hulls)[0]


def goal_visibility_details(
    env: Environment, goal: Any, *, goal_pieces: str = "hull"
) -> CompleteVisibility:
    """:func:`goal_visibility` with its construction (``swept`` is the goal itself)."""
    env, g, hulls = _prepare_goal(env, goal, goal_pieces)
    return _details(env, swept_hull(g), g, hulls)


def _prepare_goal(
    env: Any, goal: Any, goal_pieces: str
) -> tuple[Environment, Polygon, tuple[Polygon, ...]]:
    env = as_environment(env)
    rule = _goal_rule(goal_pieces)
    g = env.validate_target(as_polygon(goal, "goal"), "goal")
    pieces = [g] if rule == "hull" else convex_pieces(g, "goal")
    # One piece: the goal's hull, exactly what complete_visibility(env, goal) computes.
    hulls = (swept_hull(g),) if len(pieces) == 1 else tuple(pieces)
    return env, g, hulls

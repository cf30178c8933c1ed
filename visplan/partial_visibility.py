"""Partial visibility regions (paper section 3.2) with sensor aim uncertainty (section 4).

A target ``A`` is *partially visible* from a placement ``p`` if at least one point of ``A``'s
closure is visible from ``p``: the segment from ``p`` to it meets no obstacle interior and stays
inside the room's boundary (paper 3.2.1). The placements form the partial visibility region,
computed here exactly as a union of visibility triangles
(:func:`visplan.visibility_graph.sweep_visibility_triangles`), then clipped to free space minus
the target.

For a target translating through a goal at a fixed orientation (3.2.2, 3.2.3) the region is the
set of placements that see part of the target wherever it is in the goal; see
:mod:`visplan.swept_partial` for the certified inner and the outer bound that bracket it.

Units: metres and radians, world frame; a target with a goal is in its body frame (reference
point at the origin) and the goal is the world region of the reference point.
"""

from __future__ import annotations

from typing import Any

from visplan.environment import Environment, as_environment
from visplan.errors import SceneError
from visplan.geometry import Region, as_polygon
from visplan.stationary_partial import (
    PartialVisibility,
    check_aim_uncertainty,
    stationary_details,
    stationary_region,
)
from visplan.swept_partial import partial_visibility_bounds_details
from visplan.triangle_fans import VisibilityTriangles
from visplan.visibility_graph import sweep_visibility_triangles

__all__ = [
    "PartialVisibility",
    "partial_visibility",
    "partial_visibility_details",
    "visibility_triangles",
]

#: Kept for code that imported the check from here; it lives in :mod:`visplan.environment`.
check_environment = as_environment
#: Re-exported: :func:`visplan.stationary_partial.check_aim_uncertainty` and
#: :func:`visplan.stationary_partial.stationary_details` were importable from here.
_REEXPORTED = (check_aim_uncertainty, stationary_details)


def partial_visibility_details(
    env: Environment, target: Any, *, aim_uncertainty: float = 0.0
) -> PartialVisibility:
    """A stationary target's partial visibility region with its triangles, rays and shadows.

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in world coordinates [m] (a shapely Polygon or ``(x, y)`` vertices).
    aim_uncertainty
        The sensor's maximum aim error [rad], >= 0 (paper section 4).

    Returns
    -------
    PartialVisibility

    Raises
    ------
    SceneError
        A malformed target, a target that overlaps an obstacle or leaves the room, or a NaN or
        negative aim uncertainty.
    """
    env = as_environment(env)
    eps = check_aim_uncertainty(aim_uncertainty)
    poly = env.validate_target(as_polygon(target, "target"), "target")
    return stationary_details(env, poly, eps)


def visibility_triangles(env: Environment, target: Any) -> VisibilityTriangles:
    """The visibility triangles and visibility rays of a stationary target (paper 3.2.1).

    Their union, intersected with free space and minus the target, is the partial visibility
    region; see :class:`~visplan.triangle_fans.VisibilityTriangles`.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [4, 0], [4, 3], [0, 3]], [])
    >>> tri = visibility_triangles(env, [[1, 1], [2, 1], [2, 2], [1, 2]])
    >>> len(tri) > 0
    True
    """
    env = as_environment(env)
    poly = env.validate_target(as_polygon(target, "target"), "target")
    return sweep_visibility_triangles(env, poly)


def partial_visibility(
    env: Environment,
    target: Any,
    goal: Any = None,
    *,
    aim_uncertainty: float = 0.0,
    exact: bool = False,
    aim_rule: str = "paper",
    tolerance: float | None = None,
) -> Region:
    """The placements from which the target is partially visible (paper 3.2 and 4).

    Parameters
    ----------
    env
        The environment.
    target
        Without ``goal``: the stationary target polygon in world coordinates [m]. With ``goal``:
        the target in its body frame, its reference point at the origin [m].
    goal
        The world region [m] that the target's reference point may occupy, the orientation
        fixed as given (paper 3.2.2-3.2.3), or None for a stationary target.
    aim_uncertainty
        The sensor's maximum aim error [rad], >= 0; 0 keeps the exact region. What it keeps
        depends on ``aim_rule``.
    exact
        With a goal: the exact region of the paper's swept sweep (3.2.2-3.2.3,
        :func:`visplan.swept_exact.swept_partial_visibility`: conic arcs approximated from
        inside to ``tolerance``) instead of the fast certified inner bound.
    aim_rule
        ``"paper"``: the paper's filter, visibility wedges whose core triangle is narrower than
        the aim uncertainty at their vertex are dropped (section 4). ``"cone"``: section 4's
        definition, the placements from which some aim has its whole cone
        ``(psi - eps, psi + eps)`` on the target (:func:`visplan.aim_cone.aim_cone_region`,
        stationary targets).
    tolerance
        With ``exact`` or ``aim_rule="cone"``: how far inside its curved boundary the polygon
        returned may be [m] (default: 1e-4 of the scene's size).

    Returns
    -------
    Polygon or MultiPolygon
        Without a goal: exactly the placements in free space, outside the target, from which some
        point of the target's closure is visible (aim-filtered if asked). With a goal: the
        certified inner bound of :func:`visplan.partial_visibility_bounds` (every placement in
        it sees part of the target wherever the target is in the goal), conservative as the
        paper's section 4 asks.

    Raises
    ------
    SceneError
        A malformed target or goal, a target (or its sweep through the goal) that overlaps an
        obstacle or leaves the room, or a NaN or negative aim uncertainty.

    Notes
    -----
    Exact up to floating point: the region's vertices are where visibility rays meet edges.
    A sight line may graze obstacle vertices and run along obstacle edges; it may also pass
    through a point where two obstacles touch corner to corner (it meets no interior there), so
    the region can reach through such a pinch. Merge the two obstacles to close it.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]],
    ...                           [[[2.5, 0], [3.5, 0], [3.5, 2], [2.5, 2]]])
    >>> region = partial_visibility(env, [[0.5, 0.5], [1.0, 0.5], [1.0, 1.0], [0.5, 1.0]])
    >>> from shapely.geometry import Point
    >>> region.covers(Point(5, 3.5)), region.covers(Point(5, 0.2))
    (True, False)
    """
    env = as_environment(env)
    eps = check_aim_uncertainty(aim_uncertainty)
    if aim_rule not in ("paper", "cone"):
        raise SceneError(f"aim_rule: {aim_rule!r:.40} is not recognized (valid: 'paper', 'cone')")
    if not isinstance(exact, bool):
        raise SceneError(f"exact: expected true or false, got {type(exact).__name__}")
    if goal is None:
        if exact:
            raise SceneError("exact: only for a target moving through a goal (give the goal)")
        if aim_rule == "cone" and eps > 0:
            from visplan.aim_cone import aim_cone_region

            return aim_cone_region(env, target, eps, tolerance=tolerance)
        poly = env.validate_target(as_polygon(target, "target"), "target")
        return stationary_region(env, poly, eps)
    if aim_rule == "cone" and eps > 0:
        raise SceneError("aim_rule: 'cone' is for a stationary target (no goal)")
    if exact:
        if eps > 0:
            raise SceneError("aim_uncertainty: not available with exact=True over a goal")
        from visplan.swept_exact import swept_partial_visibility

        return swept_partial_visibility(env, target, goal, tolerance=tolerance)
    return partial_visibility_bounds_details(env, target, goal, aim_uncertainty=eps).inner

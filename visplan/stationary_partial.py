"""Partial visibility of a stationary target, on validated input (paper 3.2.1 and 4).

The region is the union of the visibility triangles
(:func:`visplan.visibility_graph.sweep_visibility_triangles`) clipped to free space minus the
target; with aim uncertainty, the union of the epsilon-fat core triangles
(:mod:`visplan.aim_uncertainty`). This is the layer both :mod:`visplan.partial_visibility` (the
public functions) and :mod:`visplan.swept_partial` (the bounds over a goal, which compute many
stationary regions) build on.

Units: metres and radians, world frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from visplan.aim_uncertainty import aim_filtered_triangles
from visplan.environment import Environment
from visplan.geometry import Region, as_region, real_number
from visplan.overlay import union_polygons
from visplan.triangle_fans import VisibilityTriangles
from visplan.visibility_graph import sweep_visibility_triangles

__all__ = [
    "PartialVisibility",
    "check_aim_uncertainty",
    "clip_to_free",
    "fan_union",
    "stationary_details",
    "stationary_region",
]


@dataclass(frozen=True)
class PartialVisibility:
    """A stationary target's partial visibility region and what it is made of (paper 3.2.1, 4).

    Attributes
    ----------
    region : Polygon or MultiPolygon
        The placements from which part of the target is visible (aim-filtered if
        ``aim_uncertainty > 0``) [m], world frame.
    unfiltered : Polygon or MultiPolygon
        The exact region without the aim filter (equal to ``region`` when the filter is off).
    target : Polygon
        The target, world frame.
    triangles : VisibilityTriangles
        The visibility triangles and rays (paper Figure 8).
    shadows : Polygon or MultiPolygon
        Free space minus the target minus ``unfiltered``: the places from which the target is
        completely hidden (paper Figure 9).
    fat_triangles : ndarray of Polygon
        The core triangles kept by the aim filter (empty when it is off; paper Figure 10).
    aim_uncertainty : float
        The aim uncertainty used [rad].
    """

    region: Region
    unfiltered: Region
    target: Polygon
    triangles: VisibilityTriangles
    shadows: Region
    fat_triangles: np.ndarray
    aim_uncertainty: float


def check_aim_uncertainty(value: Any) -> float:
    """A validated aim uncertainty [rad]: a finite number >= 0 (pi or more keeps nothing)."""
    return real_number(value, "aim_uncertainty", unit="rad", low=0.0)


def clip_to_free(env: Environment, geom: BaseGeometry, target: BaseGeometry) -> Region:
    """``geom`` within free space, outside ``target``."""
    try:
        return as_region(geom.intersection(env.free_space).difference(target))
    except shapely.errors.GEOSException:  # pragma: no cover - defensive against GEOS failures
        clean = shapely.make_valid(geom)
        return as_region(clean.intersection(env.free_space).difference(target))


def fan_union(
    env: Environment, target: Polygon, aim_uncertainty: float, *, region_only: bool = False
) -> BaseGeometry:
    """The union of the visibility fans (or, with aim uncertainty, of the fat core
    triangles), not yet clipped to free space: :func:`stationary_region` before the clip, for
    callers that intersect many such unions and clip once.

    ``region_only`` sweeps and unites only what the region needs (the ``region_only`` sweep of
    :func:`~visplan.visibility_graph.sweep_visibility_triangles` and
    :meth:`~visplan.triangle_fans.VisibilityTriangles.region_fans`, without aim
    uncertainty): the same region, in about half the time, with fewer vertices marking its
    boundary. The public regions keep every fan: the exact swept region
    (:mod:`visplan.swept_exact`) is built from those boundaries and was tuned on them.
    """
    if aim_uncertainty > 0.0:
        tri = sweep_visibility_triangles(env, target)
        polys = aim_filtered_triangles(tri, aim_uncertainty)
    elif region_only:
        polys = sweep_visibility_triangles(env, target, region_only=True).region_fans()
    else:
        polys = np.asarray(sweep_visibility_triangles(env, target).fans, dtype=object)
    return union_polygons(polys, env.tolerance)


def stationary_region(env: Environment, target: Polygon, aim_uncertainty: float) -> Region:
    """Only the region of :func:`stationary_details` (no shadows computed)."""
    return clip_to_free(env, fan_union(env, target, aim_uncertainty), target)


def stationary_details(
    env: Environment, target: Polygon, aim_uncertainty: float
) -> PartialVisibility:
    """The computation behind :func:`visplan.partial_visibility_details`, on validated input."""
    tri = sweep_visibility_triangles(env, target)
    # Every fan, forward ones too (see fan_union).
    unfiltered = clip_to_free(env, union_polygons(tri.fans, env.tolerance), target)
    if aim_uncertainty > 0.0:
        fat = aim_filtered_triangles(tri, aim_uncertainty)
        region = clip_to_free(env, union_polygons(fat, env.tolerance), target)
    else:
        fat = np.empty(0, dtype=object)
        region = unfiltered
    shadows = clip_to_free(env, env.free_space.difference(unfiltered), target)
    return PartialVisibility(region, unfiltered, target, tri, shadows, fat, aim_uncertainty)

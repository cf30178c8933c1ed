"""The viewpoint region of a goal and the distances to it, cached (paper 3.1 and 4).

:func:`viewpoint_region` is the target set of :class:`sim.envs.viewpoint.ViewpointEnv`: the
complete visibility region of a scene's goal region (:func:`visplan.complete_visibility`)
eroded by the placement uncertainty (:func:`visplan.shrink`), world frame [m]. It and the two
distances the reward uses (the straight-line :class:`sim.envs.distance.RegionDistance` and the
collision-free path length :class:`sim.envs.geodesic.PathDistance`) are computed once per
(scene, goal, uncertainty) and cached, so that many environments share them.
"""

from __future__ import annotations

import functools

from sim.envs.distance import RegionDistance
from sim.envs.geodesic import PathDistance
from visplan.complete_visibility import complete_visibility
from visplan.geometry import Region
from visplan.scene import Scene, load_scene
from visplan.uncertainty import shrink

__all__ = ["viewpoint_region"]


@functools.lru_cache(maxsize=16)
def _scene(name: str) -> Scene:
    return load_scene(name)


@functools.lru_cache(maxsize=16)
def viewpoint_region(scene: str, goal: str, position_uncertainty: float) -> Region:
    """The shrunk complete visibility region of a scene's goal region [m] (paper 3.1 and 4).

    Parameters
    ----------
    scene
        A shipped scene name or a scene file path.
    goal
        The name of a region of the scene.
    position_uncertainty
        Placement error ``eps`` [m] by which the region is eroded.

    Returns
    -------
    Polygon or MultiPolygon
        ``shrink(complete_visibility(env, G), eps)``, world frame [m]. Cached.
    """
    s = _scene(scene)
    return shrink(complete_visibility(s.environment, s.region(goal)), position_uncertainty)


@functools.lru_cache(maxsize=16)
def _path_distance(
    scene: str, goal: str, position_uncertainty: float, radius: float
) -> PathDistance:
    s = _scene(scene)
    return PathDistance(s.environment, viewpoint_region(scene, goal, position_uncertainty), radius)


@functools.lru_cache(maxsize=16)
def _region_distance(
    scene: str, goal: str, position_uncertainty: float, floor: tuple[float, float, float, float]
) -> RegionDistance:
    return RegionDistance(viewpoint_region(scene, goal, position_uncertainty), floor)

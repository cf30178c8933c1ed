"""The starting state of :class:`sim.envs.viewpoint.ViewpointEnv`: a named, given or drawn pose.

:func:`check_start` turns the ``start`` argument (a scene pose name, an explicit
``(x, y, theta)`` or None) into a pose, refusing one that puts TOMMY's collision disc in
collision; :func:`free_start_pose` draws a pose uniformly (rejection sampling) with the disc
clear of obstacles and walls and at a chosen distance band from the viewpoint region. Poses are
``(x, y, theta)`` in the world frame [m, m, rad].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely

from sim.envs.viewpoint_arguments import _short
from visplan.errors import SceneError
from visplan.geometry import Region
from visplan.scene import Scene

__all__ = ["check_start", "free_start_pose"]

Pose = tuple[float, float, float]


def check_start(scene: Scene, start: Any, radius: float) -> Pose | None:
    """The start pose ``start`` names or gives, or None for a random start.

    Parameters
    ----------
    scene : visplan.Scene
        The map; a string names one of its ``poses``.
    start : str or (x, y, theta) or None
        The ``start`` argument [m, m, rad].
    radius : float
        TOMMY's collision radius [m]: an explicit pose must leave that disc free.
    """
    if start is None:
        return None
    if isinstance(start, str):
        if start not in scene.poses:
            raise SceneError(
                f"ViewpointEnv: start {_short(start)} is not a pose of scene "
                f"{scene.name!r} "
                f"(poses: {sorted(scene.poses)})"
            )
        x, y, t = scene.pose(start)
        return (float(x), float(y), float(t))
    try:
        x, y, t = (float(v) for v in start)
    except (TypeError, ValueError, OverflowError):
        raise SceneError(
            f"ViewpointEnv: start must be a pose name, (x, y, theta) or None, got {_short(start)}"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, t)):
        raise SceneError(f"ViewpointEnv: start {_short(start)} is not finite")
    if not scene.environment.disc_is_free(x, y, radius):
        raise SceneError(
            f"ViewpointEnv: start {(x, y, t)} puts TOMMY (radius {radius} m) in collision"
        )
    return (x, y, t)


def free_start_pose(
    scene: Scene,
    region: Region,
    radius: float,
    clearance: float,
    band: tuple[float, float] | None,
    rng: np.random.Generator,
) -> Pose:
    """A uniformly drawn free pose outside the region (rejection sampling).

    Parameters
    ----------
    scene : visplan.Scene
        The map; positions are drawn in its bounds.
    region : Polygon or MultiPolygon
        The viewpoint region [m].
    radius : float
        TOMMY's collision radius [m].
    clearance : float
        ``start_clearance`` [m]: the disc is grown by it, and the pose is at least this far
        outside the region.
    band : (lo, hi) or None
        ``start_distance`` [m]: the distance from the region lies between ``lo`` and ``hi``;
        None: anywhere.
    rng : numpy.random.Generator
        The environment's ``np_random``; the heading is uniform in [-pi, pi) [rad].
    """
    env = scene.environment
    x0, y0, x1, y1 = env.bounds
    r = radius + clearance
    lo, hi = band or (0.0, math.inf)
    lo = max(lo, clearance, 1e-6)
    for _ in range(100_000):
        x, y = (float(v) for v in rng.uniform((x0, y0), (x1, y1)))
        if env.disc_is_free(x, y, r) and lo <= shapely.distance(region, shapely.Point(x, y)) <= hi:
            return (x, y, float(rng.uniform(-math.pi, math.pi)))
    where = "" if band is None else f" within {band} m"
    raise SceneError(f"ViewpointEnv: no free start pose found in {scene.name!r}{where}")

"""What :class:`sim.envs.viewpoint.ViewpointEnv` observes and what it rewards (paper 3.1, 6.2).

- :func:`observation_space`: the ``Dict`` space of the odometry pose, the goal's centroid in
  the robot frame and (with a camera) the image, bounded by the floor;
- :func:`odometry_goal`: the odometry and goal values of one observation, clipped to those
  bounds and stored as float32;
- :func:`measure`: the ``info`` of TOMMY's true pose (distance and potential to the viewpoint
  region, heading error, success), from ground truth;
- :func:`reward`: the step's reward from the potentials before and after it, the success bonus
  and the bump penalty.

Frames and units: world frame [m, m, rad] for poses, robot frame (x ahead, y to the left) [m]
for the goal, angles wrapped to [-pi, pi].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces

from visplan.geometry import wrap_angle

__all__ = ["measure", "observation_space", "odometry_goal", "reward"]

Pose = tuple[float, float, float]


def observation_space(
    floor_bounds: tuple[float, float, float, float], image_size: tuple[int, int] | None
) -> tuple[spaces.Dict, tuple[float, ...], float]:
    """The observation space and its bounds as the float32 numbers of the space.

    Parameters
    ----------
    floor_bounds : (xmin, ymin, xmax, ymax)
        The floor [m]: the room, the corridors beyond its doors and a 1 m margin.
    image_size : (width, height) or None
        The camera image [px]; None: no ``"image"`` entry.

    Returns
    -------
    space : gymnasium.spaces.Dict
        ``"odometry"`` (x, y, theta), ``"goal"`` (dx, dy) and maybe ``"image"``.
    odometry_box : (xmin, ymin, xmax, ymax)
        The odometry bounds as float32 values [m], for clipping.
    reach : float
        The goal bound [m] (the floor's diagonal) as a float32 value.
    """
    x0, y0, x1, y1 = floor_bounds
    lo = np.array([x0, y0, -math.pi], dtype=np.float32)
    hi = np.array([x1, y1, math.pi], dtype=np.float32)
    reach = float(math.hypot(x1 - x0, y1 - y0))
    obs: dict[str, spaces.Space[Any]] = {
        "odometry": spaces.Box(lo, hi, dtype=np.float32),
        "goal": spaces.Box(-reach, reach, shape=(2,), dtype=np.float32),
    }
    if image_size is not None:
        w, h = image_size
        obs["image"] = spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8)
    # The bounds as the float32 numbers of the spaces, for clipping observations.
    odometry_box = tuple(float(v) for v in (lo[0], lo[1], hi[0], hi[1]))
    return spaces.Dict(obs), odometry_box, float(np.float32(reach))


def odometry_goal(
    odometry: Pose,
    goal_centroid: tuple[float, float],
    odometry_box: tuple[float, ...],
    reach: float,
) -> np.ndarray:
    """``(x, y, theta, dx, dy)`` float32: the odometry pose and the goal in the robot frame.

    ``odometry`` is the dead-reckoned pose [m, m, rad]; ``goal_centroid`` (x, y) [m] in the
    world frame; the values are clipped to ``odometry_box`` and ``reach`` [m].
    """
    x, y, t = odometry
    t = wrap_angle(t)
    gx, gy = goal_centroid
    dx, dy = gx - x, gy - y
    c, s = math.cos(t), math.sin(t)
    x0, y0, x1, y1 = odometry_box
    # Clipped to the bounds in float64, then stored as float32 (the spaces' bounds are
    # float32 values, so the stored numbers stay inside them). One array, two views: one
    # allocation a step.
    return np.array(
        (
            min(max(x, x0), x1),
            min(max(y, y0), y1),
            t,
            min(max(c * dx + s * dy, -reach), reach),
            min(max(-s * dx + c * dy, -reach), reach),
        ),
        dtype=np.float32,
    )


def measure(
    pose: Pose,
    bumped: bool,
    time: float,
    region_distance: Callable[[float, float], tuple[bool, float]],
    path_distance: Callable[[float, float], float] | None,
    goal_centroid: tuple[float, float],
    facing_tolerance: float,
) -> dict[str, Any]:
    """The ``info`` of the true pose: distance to the region [m], heading error, success.

    Parameters
    ----------
    pose : (x, y, theta)
        TOMMY's true pose [m, m, rad].
    bumped : bool
        Whether the bumper was pressed during the step.
    time : float
        Simulated time [s].
    region_distance : callable
        ``(x, y) -> (inside, distance [m])`` to the viewpoint region
        (:class:`sim.envs.distance.RegionDistance`).
    path_distance : callable or None
        ``(x, y) -> path length [m]`` (:class:`sim.envs.geodesic.PathDistance`) when the
        potential is the path length; None: the straight-line distance.
    goal_centroid : (x, y)
        [m].
    facing_tolerance : float
        [rad].
    """
    x, y, t = pose
    inside, dist = region_distance(x, y)
    potential = dist
    if path_distance is not None and not inside:
        path = path_distance(x, y)
        potential = path if math.isfinite(path) else dist
    gx, gy = goal_centroid
    err = abs(wrap_angle(math.atan2(gy - y, gx - x) - t))
    return {
        "success": inside and err <= facing_tolerance,
        "bumped": bumped,
        "distance": dist,
        "potential": potential,
        "heading_error": float(err),
        "true_pose": pose,
        "time": time,
    }


def reward(
    potential: float,
    info: dict[str, Any],
    progress_weight: float,
    success_bonus: float,
    bump_penalty: float,
) -> float:
    """The step's reward: progress on the potential [m] from ``potential`` to ``info``'s, plus
    the success bonus on success, minus the bump penalty on a bump (see the env's Rewards)."""
    r = progress_weight * (potential - info["potential"])
    if info["success"]:
        r += success_bonus
    if info["bumped"]:
        r -= bump_penalty
    return r

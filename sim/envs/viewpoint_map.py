"""The top-down map :class:`sim.envs.viewpoint.ViewpointEnv` renders (``render_view="map"``).

A matplotlib figure of the scene, the viewpoint region (green), the goal region (red) and
TOMMY's true pose (blue), drawn with :mod:`visplan.drawing.scene` and returned as an RGB image.
matplotlib is imported only when a map is drawn.
"""

from __future__ import annotations

import numpy as np

from visplan.geometry import Region
from visplan.scene import Scene

__all__ = ["render_map"]


def render_map(
    scene: Scene, region: Region, goal_region: Region, pose: tuple[float, float, float]
) -> np.ndarray:
    """The map as ``(h, w, 3)`` uint8 RGB, row 0 at the top.

    Parameters
    ----------
    scene : visplan.Scene
        The map drawn, in its bounds [m].
    region, goal_region : Polygon or MultiPolygon
        The viewpoint region and the goal region, world frame [m].
    pose : (x, y, theta)
        TOMMY's true pose [m, m, rad].
    """
    from visplan.drawing.scene import draw_polygon, draw_pose, draw_scene, frame, new_figure

    bounds = scene.environment.bounds
    # new_figure's figure is not pyplot's: nothing to close, it goes with its last reference.
    fig, ax = new_figure(bounds, width_in=5.0)
    draw_scene(ax, scene, labels=False, poses=False)
    draw_polygon(ax, region, facecolor="#2ca02c", alpha=0.25, edgecolor="none")
    draw_polygon(ax, goal_region, facecolor="#d62728", alpha=0.6, edgecolor="none")
    draw_pose(ax, pose, colour="#1f77b4")
    frame(ax, bounds)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
    return np.ascontiguousarray(rgba[:, :, :3], dtype=np.uint8)

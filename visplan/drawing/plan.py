"""Drawing a viewing plan like the paper's Figure 16.

The scene, the complete visibility region of the goal, the shrunk region (for the sensor's
position uncertainty), the placements where the robot's disc fits, the candidate points, the
start pose, the motion (one straight move or an OMPL path, with the robot's disc swept along
it), the chosen pose with its heading and the line of sight to the goal's centroid.
Matplotlib is imported lazily with the Agg backend (through :mod:`visplan.drawing.scene`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from shapely.geometry import LineString

from visplan.drawing.scene import (
    draw_polygon,
    draw_pose,
    draw_scene,
    new_figure,
    outline,
    save_figure,
    side_legend,
)
from visplan.drawing.scene import title as fit_title

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.patches import Circle

    from visplan.placement import ViewingPlan
    from visplan.scene import Scene

__all__ = ["draw_plan", "plan_figure"]

_VISIBLE = "#9ecae1"
_SHRUNK = "#3182bd"
_PATH = "#e6550d"
_VIEW = "#31a354"


def draw_plan(ax: Axes, scene: Scene, plan: ViewingPlan, *, labels: bool = True) -> None:
    """Draw ``plan`` over ``scene`` on ``ax`` (world frame, metres)."""
    draw_scene(ax, scene, labels=labels, poses=False, regions=True)
    draw_polygon(
        ax,
        plan.visibility_region,
        facecolor=_VISIBLE,
        alpha=0.45,
        edgecolor="none",
        zorder=2,
        label="complete visibility region",
    )
    draw_polygon(
        ax,
        plan.shrunk_region,
        facecolor=_SHRUNK,
        alpha=0.35,
        edgecolor="none",
        zorder=2,
        label=f"shrunk by {plan.position_uncertainty:g} m",
    )
    outline(ax, plan.placement_region, color=_SHRUNK, linewidth=0.9, linestyle="--", zorder=6)
    ax.plot(
        [],
        [],
        color=_SHRUNK,
        linewidth=0.9,
        linestyle="--",
        label=f"robot (r = {plan.robot_radius:g} m) fits",
    )
    if len(plan.candidates):
        ax.plot(
            plan.candidates[:, 0],
            plan.candidates[:, 1],
            ".",
            color=_SHRUNK,
            markersize=1.5,
            zorder=6,
            label=f"{len(plan.candidates)} candidates",
        )
    outline(ax, plan.target_hull, color="#d62728", linewidth=1.0, zorder=6)
    draw_pose(ax, plan.start_pose, colour="#1f77b4", label="start" if labels else None, zorder=9)
    if plan.reachable and plan.viewpoint is not None:
        xy = [(p[0], p[1]) for p in plan.path]
        if len(xy) >= 2 and LineString(xy).length > 0:
            swept = LineString(xy).buffer(plan.robot_radius)
            draw_polygon(ax, swept, facecolor=_PATH, alpha=0.15, edgecolor="none", zorder=7)
        ax.plot(
            [p[0] for p in xy],
            [p[1] for p in xy],
            "-o",
            color=_PATH,
            linewidth=1.6,
            markersize=3,
            zorder=8,
            label=f"motion ({plan.planner}, {plan.path_length:.2f} m)",
        )
        vx, vy, vt = plan.viewpoint
        gx, gy = plan.goal_centroid
        ax.plot(
            [vx, gx],
            [vy, gy],
            ":",
            color=_VIEW,
            linewidth=1.0,
            zorder=8,
            label=f"line of sight ({plan.distance_to_goal:.2f} m)",
        )
        draw_pose(
            ax,
            plan.viewpoint,
            colour=_VIEW,
            label="viewpoint" if labels else None,
            size=0.5,
            zorder=10,
        )
        ax.add_patch(_disc(ax, vx, vy, plan.robot_radius))
        title = (
            f"{plan.planner} motion to ({vx:.2f}, {vy:.2f}, {math.degrees(vt):.0f} deg), "
            f"{plan.distance_to_goal:.2f} m from the goal"
        )
    else:
        title = f"unreachable ({plan.failure}): {plan.reason}"
    ax.set_title(f"{fit_title(scene.name)}\n{fit_title(title)}", fontsize=9)


def _disc(ax: Axes, x: float, y: float, r: float) -> Circle:
    from matplotlib.patches import Circle as _Circle

    return _Circle((x, y), r, facecolor="none", edgecolor=_VIEW, linewidth=1.2, zorder=10)


def plan_figure(scene: Scene, plan: ViewingPlan, path: str, *, labels: bool = True) -> None:
    """Draw ``plan`` over ``scene`` and save it to ``path`` (.png, .svg or .pdf)."""
    fig, ax = new_figure(scene.environment.bounds)
    draw_plan(ax, scene, plan, labels=labels)
    side_legend(ax)
    save_figure(fig, path)

"""Drawing a complete visibility region like the paper's Figures 4 to 7.

The target (or the swept goal and its hull), the shadows cast by the obstacles, the local inner
tangents and their visibility rays, the region itself, and optionally the region shrunk for the
sensor's positional uncertainty. Matplotlib is imported lazily (Agg backend).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from shapely.geometry.base import BaseGeometry

from visplan.drawing.scene import (
    draw_polygon,
    draw_pose,
    draw_scene,
    frame,
    new_figure,
    outline,
    side_legend,
)
from visplan.drawing.scene import title as fit_title
from visplan.geometry import polygons_of

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from visplan.complete_visibility import CompleteVisibility
    from visplan.environment import Environment
    from visplan.scene import Scene

__all__ = ["draw_complete_visibility", "region_figure"]

REGION_COLOUR = "#2ca02c"
SHRUNK_COLOUR = "#1a5e1a"
SHADOW_COLOUR = "#7f7f7f"
TARGET_COLOUR = "#d62728"
RAY_COLOUR = "#ff7f0e"


def _fill(ax: Axes, geom: BaseGeometry, label: str, **style: Any) -> None:
    """Fill every piece of ``geom``, with one legend entry."""
    for i, poly in enumerate(polygons_of(geom)):
        draw_polygon(ax, poly, label=label if i == 0 else None, **style)


def draw_complete_visibility(
    ax: Axes,
    details: CompleteVisibility,
    *,
    shrunk: BaseGeometry | None = None,
    rays: bool = True,
) -> None:
    """Draw the construction of a complete visibility region on ``ax`` (world frame, metres).

    Shadows dark grey (Figure 4), tangents dotted and visibility rays solid orange (Figure 5),
    the region light green (Figure 6), the swept target and its hull red (Figure 7; the hulls of
    the goal's convex pieces when it was cut into pieces), and the shrunk region dark green.
    """
    _fill(
        ax,
        details.shadows,
        "shadows",
        facecolor=SHADOW_COLOUR,
        alpha=0.45,
        edgecolor="none",
        zorder=2,
    )
    _fill(
        ax,
        details.region,
        "complete visibility region",
        facecolor=REGION_COLOUR,
        alpha=0.35,
        edgecolor=REGION_COLOUR,
        linewidth=0.8,
        zorder=2,
    )
    if shrunk is not None and not shrunk.is_empty:
        _fill(
            ax,
            shrunk,
            "shrunk for position uncertainty",
            facecolor=SHRUNK_COLOUR,
            alpha=0.45,
            edgecolor=SHRUNK_COLOUR,
            linewidth=0.8,
            zorder=2,
        )
    if rays:
        for i, (t, r) in enumerate(zip(details.tangents, details.visibility_rays, strict=True)):
            ax.plot(
                t[:, 0],
                t[:, 1],
                color=RAY_COLOUR,
                linewidth=0.6,
                linestyle=":",
                zorder=6,
                label="inner tangents" if i == 0 else None,
            )
            ax.plot(
                r[:, 0],
                r[:, 1],
                color=RAY_COLOUR,
                linewidth=0.9,
                zorder=6,
                label="visibility rays" if i == 0 else None,
            )
    _fill(
        ax,
        details.swept,
        "target (swept)",
        facecolor=TARGET_COLOUR,
        alpha=0.5,
        edgecolor=TARGET_COLOUR,
        linewidth=0.8,
        zorder=7,
    )
    # What must be seen: the hull, or with a goal cut into convex pieces each piece's hull.
    hulls = details.piece_hulls if len(details.piece_hulls) > 1 else (details.hull,)
    for k in hulls:
        if not k.equals(details.swept):
            outline(ax, k, color=TARGET_COLOUR, linewidth=0.8, linestyle="--", zorder=7)


def region_figure(
    where: Scene | Environment,
    details: CompleteVisibility,
    *,
    shrunk: BaseGeometry | None = None,
    title: str | None = None,
) -> Figure:
    """A whole picture: the scene (or a bare environment) with the region's construction."""
    from visplan.environment import Environment

    env = where if isinstance(where, Environment) else where.environment
    fig, ax = new_figure(env.bounds)
    if isinstance(where, Environment):
        draw_polygon(
            ax, env.boundary, facecolor="#f7f7f2", edgecolor="black", linewidth=2.0, zorder=0
        )
        for ob in env.obstacles:
            draw_polygon(ax, ob, facecolor="#8c8c8c", edgecolor="black", linewidth=0.6, zorder=3)
        frame(ax, env.bounds)
    else:
        draw_scene(ax, where, labels=False, regions=False, poses=False)
        for name, pose in where.poses.items():
            draw_pose(ax, pose, colour="#1f77b4", label=name)
    draw_complete_visibility(ax, details, shrunk=shrunk)
    if title:
        ax.set_title(fit_title(title), fontsize=9)
    side_legend(ax)
    return fig

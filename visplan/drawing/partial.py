"""Pictures of partial visibility, like the paper's Figures 8 to 10.

Figure 8: the visibility rays and the visibility triangles swept between them at each vertex;
Figure 9: the shadows (where the target is completely hidden) and the region; Figure 10: the
fat core triangles kept under aim uncertainty. For a goal: the certified inner bound over the
outer bound, the goal and the area the target sweeps.

Matplotlib is imported lazily with the Agg backend (through :mod:`visplan.drawing.scene`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from shapely.geometry.base import BaseGeometry

from visplan.drawing.scene import draw_polygon, draw_scene, new_figure, save_figure, side_legend
from visplan.drawing.scene import title as fit_title

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes

    from visplan.partial_visibility import PartialVisibility
    from visplan.scene import Scene
    from visplan.swept_partial import PartialBounds

__all__ = ["draw_partial", "draw_partial_bounds", "partial_figure"]

#: At most this many triangles and rays are drawn (a 1,000-vertex map has thousands).
MAX_DRAWN = 4000


def _fill(ax: Axes, geom: BaseGeometry, label: str, **style: Any) -> Artist:
    """Fill a (multi)polygon; return one legend handle for it, however many parts it has."""
    from matplotlib.patches import Patch

    draw_polygon(ax, geom, **style)
    keys = ("facecolor", "edgecolor", "alpha", "linestyle", "linewidth")
    return Patch(**{k: style[k] for k in keys if k in style}, label=label)


def _segments(ax: Axes, segs: np.ndarray, label: str, colour: str, width: float) -> Artist:
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    if len(segs):
        ax.add_collection(
            LineCollection(list(segs), colors=colour, linewidths=width, alpha=0.6, zorder=6)
        )
    return Line2D([], [], color=colour, linewidth=max(width, 0.8), label=label)


def draw_partial(
    ax: Axes, scene: Scene, result: PartialVisibility, *, shrunk: BaseGeometry | None = None
) -> list[Artist]:
    """Scene, shadows, region, visibility triangles and rays, and the target (Figures 8-10).

    Returns the legend handles of what it drew (besides the scene's furniture).
    """
    draw_scene(ax, scene, labels=False, regions=False)
    handles = [
        _fill(
            ax,
            result.shadows,
            "shadows (target hidden)",
            facecolor="#7f7f7f",
            alpha=0.45,
            linewidth=0,
            zorder=2,
        ),
        _fill(
            ax,
            result.region,
            "partial visibility region",
            facecolor="#2ca02c",
            alpha=0.35,
            edgecolor="#1a7a1a",
            linewidth=0.8,
            zorder=2,
        ),
    ]
    if result.aim_uncertainty > 0.0:
        dropped = result.unfiltered.difference(result.region)
        handles.append(
            _fill(
                ax,
                dropped,
                "dropped by the aim filter",
                facecolor="#fff3b0",
                alpha=0.9,
                linewidth=0,
                zorder=2,
            )
        )
    tri = result.triangles
    if len(tri):
        step = max(1, len(tri) // MAX_DRAWN)
        sides = np.concatenate([np.stack([tri.apex, tri.p1], axis=1)])[::step]
        handles.append(_segments(ax, sides, "visibility triangles", "#1f77b4", 0.25))
    rays = tri.rays[:: max(1, len(tri.rays) // MAX_DRAWN)]
    handles.append(_segments(ax, rays, "visibility rays", "#ff7f0e", 0.35))
    if len(result.fat_triangles):
        edges: list[np.ndarray] = []
        for t in result.fat_triangles[:MAX_DRAWN]:
            c = np.asarray(t.exterior.coords)
            edges.extend(np.stack([c[:-1], c[1:]], axis=1))
        handles.append(
            _segments(ax, np.asarray(edges), "fat core triangles (aim filter)", "#9467bd", 0.4)
        )
    if shrunk is not None and not shrunk.is_empty:
        handles.append(
            _fill(
                ax,
                shrunk,
                "shrunk region",
                facecolor="none",
                edgecolor="#006400",
                linewidth=1.4,
                linestyle="--",
                zorder=7,
            )
        )
    handles.append(
        _fill(
            ax,
            result.target,
            "target",
            facecolor="#d62728",
            edgecolor="#8b0000",
            linewidth=1.0,
            zorder=8,
        )
    )
    return handles


def draw_partial_bounds(
    ax: Axes,
    scene: Scene,
    bounds: PartialBounds,
    goal: BaseGeometry,
    *,
    shrunk: BaseGeometry | None = None,
) -> list[Artist]:
    """Scene, the outer bound, the certified inner bound, the goal and the swept target."""
    draw_scene(ax, scene, labels=False, regions=False)
    handles = [
        _fill(
            ax, bounds.outer, "outer bound", facecolor="#ffbf00", alpha=0.4, linewidth=0, zorder=2
        ),
        _fill(
            ax,
            bounds.inner,
            "inner bound (certified)",
            facecolor="#2ca02c",
            alpha=0.5,
            edgecolor="#1a7a1a",
            linewidth=0.8,
            zorder=3,
        ),
    ]
    if shrunk is not None and not shrunk.is_empty:
        handles.append(
            _fill(
                ax,
                shrunk,
                "shrunk inner bound",
                facecolor="none",
                edgecolor="#006400",
                linewidth=1.4,
                linestyle="--",
                zorder=7,
            )
        )
    handles.append(
        _fill(
            ax,
            bounds.swept,
            "target swept through the goal",
            facecolor="#d62728",
            alpha=0.35,
            edgecolor="#8b0000",
            linewidth=0.8,
            zorder=8,
        )
    )
    handles.append(
        _fill(ax, goal, "goal", facecolor="none", edgecolor="#8b0000", linewidth=1.2, zorder=9)
    )
    return handles


def partial_figure(
    scene: Scene,
    path: str,
    title: str,
    *,
    result: PartialVisibility | None = None,
    bounds: PartialBounds | None = None,
    goal: BaseGeometry | None = None,
    shrunk: BaseGeometry | None = None,
) -> None:
    """Draw a stationary result or a pair of bounds and save it to ``path`` (.png/.svg/.pdf)."""
    fig, ax = new_figure(scene.environment.bounds)
    if bounds is not None and goal is not None:
        handles = draw_partial_bounds(ax, scene, bounds, goal, shrunk=shrunk)
    elif result is not None:
        handles = draw_partial(ax, scene, result, shrunk=shrunk)
    else:
        raise ValueError("partial_figure needs a result, or bounds and their goal")
    ax.set_title(fit_title(title), fontsize=9)
    side_legend(ax, handles)
    save_figure(fig, path)

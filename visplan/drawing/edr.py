"""Pictures of EDR placements, like the paper's Figures 1, 3 and 11 to 14.

The obstacles, the goal ``G`` and the failure region ``H`` with the target drawn in each, the
overlap regions ``O_alpha`` (Figure 12; segments for point-sized regions, Figure 13), the
non-overlap target ``A'`` at those placements (thick: what must be seen), the recognizable
region ``R(G) & R(H) - C(G, H)`` and the confusable region ``C(G, H)`` (Figure 3).

Matplotlib is imported lazily with the Agg backend (through :mod:`visplan.drawing.scene`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from visplan.drawing.scene import draw_polygon, draw_scene, new_figure, save_figure, side_legend
from visplan.drawing.scene import title as fit_title

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes

    from visplan.edr import EDRPlacements
    from visplan.scene import Scene

__all__ = ["draw_edr", "edr_figure"]


def _fill(ax: Axes, geom: BaseGeometry, label: str, **style: Any) -> Artist:
    from matplotlib.patches import Patch

    draw_polygon(ax, geom, **style)
    keys = ("facecolor", "edgecolor", "alpha", "linestyle", "linewidth", "hatch")
    return Patch(**{k: style[k] for k in keys if k in style}, label=label)


def _lines(ax: Axes, geom: BaseGeometry, label: str, **style: Any) -> Artist:
    from matplotlib.lines import Line2D

    for line in _linestrings(geom):
        c = np.asarray(line.coords)
        ax.plot(c[:, 0], c[:, 1], **style)
    return Line2D([], [], label=label, **style)


def _linestrings(geom: BaseGeometry) -> list[LineString]:
    if isinstance(geom, LineString):
        return [geom] if len(geom.coords) >= 2 else []
    return [line for part in getattr(geom, "geoms", []) for line in _linestrings(part)]


def _where(region: BaseGeometry) -> np.ndarray:
    """A placement to draw the target at: the point itself, or a point inside the region."""
    if isinstance(region, Point):
        return np.array([region.x, region.y])
    p = region.representative_point()
    return np.array([p.x, p.y])


def draw_edr(ax: Axes, scene: Scene, result: EDRPlacements, target: Polygon) -> list[Artist]:
    """Scene, regions, overlap, target in ``G`` and in ``H``, recognizable and confusable.

    ``target`` is the body-frame polygon the result was computed for. Returns the legend
    handles of what it drew (besides the scene's furniture).
    """
    from visplan.edr import non_overlap_target

    draw_scene(ax, scene, labels=False, regions=False)
    handles = []
    gap = result.recognizable_outer.difference(result.recognizable)
    if not result.exact and gap.area > 0.0:
        handles.append(
            _fill(
                ax,
                gap,
                "not certified (between the bounds)",
                facecolor="#ffe9a8",
                alpha=0.7,
                linewidth=0,
                zorder=2,
            )
        )
    handles += [
        _fill(
            ax,
            result.recognizable,
            "recognizable, never confused",
            facecolor="#2ca02c",
            alpha=0.4,
            edgecolor="#1a7a1a",
            linewidth=0.6,
            zorder=2,
        ),
        _fill(
            ax,
            result.confusable,
            "confusable C(G, H)",
            facecolor="#d62728",
            alpha=0.45,
            edgecolor="#8b0000",
            linewidth=0.4,
            zorder=2,
        ),
    ]
    swept = result.swept_goal.union(result.swept_failure)
    handles.append(
        _fill(
            ax,
            swept,
            "target swept through G and H",
            facecolor="#c7c7c7",
            alpha=0.6,
            linewidth=0,
            zorder=4,
        )
    )
    overlap = shapely.union_all([o for _, o in result.overlap]) if result.overlap else Polygon()
    if overlap.area > 0.0:
        handles.append(
            _fill(
                ax,
                overlap,
                "overlap regions O",
                facecolor="#ff7f0e",
                alpha=0.75,
                edgecolor="#a04000",
                linewidth=0.6,
                zorder=5,
            )
        )
    if overlap.length > 0.0 and overlap.area == 0.0:
        handles.append(
            _lines(ax, overlap, "overlap segments", color="#ff7f0e", linewidth=4.0, zorder=9)
        )
    for region, name, colour in (
        (result.goal, "G", "#1f3fbf"),
        (result.failure, "H", "#7b2fa0"),
    ):
        q = _where(region)
        placed = affinity.translate(target, *q)
        handles.append(
            _fill(
                ax,
                placed,
                f"target in {name}",
                facecolor="none",
                edgecolor=colour,
                linewidth=1.0,
                linestyle="--",
                zorder=7,
            )
        )
        a_prime = non_overlap_target(target, q, result.goal, result.failure)
        handles.append(
            _lines(ax, a_prime, f"A' in {name} (to be seen)", color=colour, linewidth=2.4, zorder=8)
        )
        if isinstance(region, Point):
            ax.plot([region.x], [region.y], "o", color=colour, markersize=3, zorder=10)
        else:
            handles.append(
                _fill(
                    ax,
                    region,
                    name,
                    facecolor="none",
                    edgecolor=colour,
                    linewidth=1.4,
                    zorder=9,
                )
            )
    return handles


def edr_figure(scene: Scene, path: str, title: str, result: EDRPlacements, target: Polygon) -> None:
    """Draw an EDR result on its scene and save it to ``path`` (.png/.svg/.pdf)."""
    fig, ax = new_figure(scene.environment.bounds)
    handles = draw_edr(ax, scene, result, target)
    ax.set_title(fit_title(title), fontsize=9)
    side_legend(ax, handles)
    save_figure(fig, path)

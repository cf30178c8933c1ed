"""Pictures of the exact regions: swept partial visibility with its conic arcs (paper 3.2.2-3.2.3),
aim-robust placements against the paper's aim filter (4), and EDR for a target of unknown
orientation (7).

Matplotlib is imported lazily (through :mod:`visplan.drawing.scene`: a plain Figure on an Agg
canvas), and figures are written atomically by :func:`visplan.drawing.scene.save_figure`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from shapely import affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from visplan.drawing.scene import draw_polygon, draw_scene, new_figure, save_figure, side_legend

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes

    from visplan.aim_cone import AimCone
    from visplan.edr_rotating import RotatingEDR
    from visplan.scene import Scene
    from visplan.swept_exact import ExactSweptPartial
    from visplan.swept_partial import PartialBounds

__all__ = ["aim_cone_figure", "edr_rotating_figure", "swept_exact_figure"]


def _fill(ax: Axes, geom: BaseGeometry, label: str, **style: Any) -> Artist:
    from matplotlib.patches import Patch

    draw_polygon(ax, geom, **style)
    keys = ("facecolor", "edgecolor", "alpha", "hatch")
    return Patch(**{k: style[k] for k in keys if k in style}, label=label)


def _line(label: str, **style: Any) -> Artist:
    from matplotlib.lines import Line2D

    return Line2D([], [], label=label, **style)


def swept_exact_figure(
    scene: Scene,
    path: str,
    title: str,
    result: ExactSweptPartial,
    goal: BaseGeometry,
    bounds: PartialBounds | None = None,
) -> None:
    """The exact region over a goal, its conic boundary arcs and (optionally) the two bounds."""
    fig, ax = new_figure(scene.environment.bounds)
    draw_scene(ax, scene, labels=False, poses=False, regions=False)
    handles = []
    if bounds is not None:
        handles.append(
            _fill(ax, bounds.outer, "outer bound", facecolor="#f4c7c3", edgecolor="none", zorder=2)
        )
    handles.append(
        _fill(ax, result.region, "exact region", facecolor="#8fd18f", edgecolor="none", zorder=3)
    )
    if bounds is not None:
        handles.append(
            _fill(
                ax,
                bounds.inner,
                f"inner bound ({bounds.resolution:g} m cells)",
                facecolor="#2e7d32",
                edgecolor="none",
                alpha=0.55,
                zorder=4,
            )
        )
    handles.append(
        _fill(ax, result.swept, "swept target", facecolor="#bbbbbb", edgecolor="none", zorder=4)
    )
    draw_polygon(ax, goal, facecolor="none", edgecolor="#1f4fbf", linewidth=1.5, zorder=5)
    handles.append(_line("goal", color="#1f4fbf", linewidth=1.5))
    for arc in result.arcs:
        q = arc.polyline(result.tolerance)
        ax.plot(q[:, 0], q[:, 1], color="#d62728", linewidth=2.0, zorder=6)
    handles.append(_line(f"conic arcs ({len(result.arcs)})", color="#d62728", linewidth=2.0))
    ax.set_title(title, fontsize=9)
    side_legend(ax, handles)
    save_figure(fig, path)


def aim_cone_figure(
    scene: Scene,
    path: str,
    title: str,
    result: AimCone,
    paper: BaseGeometry,
    target: Polygon,
    probe: tuple[float, float] | None = None,
) -> None:
    """The aim-robust region against the paper's filtered region, with an optional probe point."""
    fig, ax = new_figure(scene.environment.bounds)
    draw_scene(ax, scene, labels=False, poses=False, regions=False)
    deg = math.degrees(result.aim_uncertainty)
    handles = [
        _fill(
            ax,
            paper,
            f"paper's filter (eps-fat triangles), eps = {deg:g} deg",
            facecolor="#f4d9a6",
            edgecolor="none",
            zorder=2,
        ),
        _fill(
            ax,
            result.region,
            f"whole cone (psi +- {deg:g} deg) on the target",
            facecolor="#3b8bd9",
            edgecolor="none",
            alpha=0.8,
            zorder=3,
        ),
        _fill(ax, target, "target", facecolor="#d62728", edgecolor="none", zorder=4),
    ]
    if probe is not None:
        ax.plot(*probe, marker="x", color="black", markersize=8, zorder=6)
        handles.append(_line("probe placement", color="black", marker="x", linestyle="none"))
    ax.set_title(title, fontsize=9)
    side_legend(ax, handles)
    save_figure(fig, path)


def edr_rotating_figure(
    scene: Scene,
    path: str,
    title: str,
    result: RotatingEDR,
    body: Polygon,
    goal: tuple[float, float],
    failure: tuple[float, float],
    goal_angles: tuple[float, float],
    failure_angles: tuple[float, float],
) -> None:
    """Recognizable (inner and outer) and confusable placements, with the target drawn at a
    few orientations of each range and the critical poses' overlap segments."""
    fig, ax = new_figure(scene.environment.bounds)
    draw_scene(ax, scene, labels=False, poses=False, regions=False)
    handles = [
        _fill(
            ax,
            result.recognizable_outer,
            "recognizable, outer bound",
            facecolor="#cfe8cf",
            edgecolor="none",
            zorder=2,
        ),
        _fill(
            ax,
            result.recognizable,
            "recognizable, certified",
            facecolor="#2e7d32",
            edgecolor="none",
            alpha=0.7,
            zorder=3,
        ),
        _fill(ax, result.confusable, "confusable", facecolor="#d62728", edgecolor="none", zorder=4),
    ]
    for q, rng, colour, name in (
        (goal, goal_angles, "#1f4fbf", "target in G"),
        (failure, failure_angles, "#ff7f0e", "target in H"),
    ):
        for t in np.linspace(rng[0], rng[1], 5):
            placed = affinity.translate(
                affinity.rotate(body, float(t), origin=(0, 0), use_radians=True), *q
            )
            draw_polygon(ax, placed, facecolor="none", edgecolor=colour, linewidth=0.8, zorder=5)
        handles.append(_line(f"{name} (5 of its orientations)", color=colour, linewidth=0.8))
    for pose in result.critical:
        xy = np.asarray(pose.overlap.coords)
        ax.plot(xy[:, 0], xy[:, 1], color="black", linewidth=2.5, zorder=6)
    handles.append(
        _line(f"overlap at critical poses ({len(result.critical)})", color="black", linewidth=2.5)
    )
    ax.set_title(title, fontsize=9)
    side_legend(ax, handles)
    save_figure(fig, path)

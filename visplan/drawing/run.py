"""Drawing a scenario run (``visplan run``'s ``map.png``; paper section 6, Figures 15-16).

The plan's picture (:func:`visplan.drawing.plan.draw_plan`: scene, complete visibility region,
shrunk region, candidates, the planned motion and viewpoint) with the run on top: TOMMY's and
LILY's *true* paths and where TOMMY stood when it saw her. Plain coordinates in, no simulator
objects: the geometry stays free of :mod:`sim`. Matplotlib with Agg, imported lazily.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from visplan.drawing.plan import draw_plan
from visplan.drawing.scene import draw_pose, draw_scene, new_figure, save_figure, side_legend

if TYPE_CHECKING:
    from visplan.placement import ViewingPlan
    from visplan.scene import Scene

__all__ = ["run_figure"]

_TOMMY = "#08519c"
_LILY = "#d4a017"


def run_figure(
    scene: Scene,
    plan: ViewingPlan | None,
    *,
    tommy_track: Sequence[Sequence[float]] = (),
    lily_track: Sequence[Sequence[float]] = (),
    detection_pose: Sequence[float] | None = None,
    lily_estimate: Sequence[float] | None = None,
    goal: str | None = None,
    title: str = "",
    path: str,
) -> None:
    """Draw a run and save it to ``path`` (.png, .svg or .pdf).

    Parameters
    ----------
    scene
        The scene.
    plan
        TOMMY's viewing plan (None when planning did not happen).
    tommy_track, lily_track
        True positions ``(x, y)`` [m] over the run, in time order.
    detection_pose
        TOMMY's true pose ``(x, y, theta)`` when it detected LILY, if it did.
    lily_estimate
        Where the vision loop put LILY on the floor ``(x, y)`` [m], if it did.
    goal
        The goal region's name (its recognition range is drawn when the plan has one).
    title
        A line above the plan's own title.
    """
    x0, y0, x1, y1 = scene.environment.bounds
    for track in (tommy_track, lily_track):
        for p in track:
            x0, y0 = min(x0, p[0]), min(y0, p[1])
            x1, y1 = max(x1, p[0]), max(y1, p[1])
    fig, ax = new_figure((x0, y0, x1, y1))
    if plan is not None:
        draw_plan(ax, scene, plan, labels=True)
    else:
        draw_scene(ax, scene, labels=True, poses=False)
    if len(tommy_track) > 1:
        ax.plot(
            [p[0] for p in tommy_track],
            [p[1] for p in tommy_track],
            "-",
            color=_TOMMY,
            linewidth=1.4,
            zorder=11,
            label="TOMMY (true path)",
        )
    if len(lily_track) > 1:
        ax.plot(
            [p[0] for p in lily_track],
            [p[1] for p in lily_track],
            "-",
            color=_LILY,
            linewidth=2.0,
            zorder=11,
            label="LILY (true path)",
        )
        ax.plot([lily_track[0][0]], [lily_track[0][1]], "s", color=_LILY, markersize=5, zorder=11)
    if lily_estimate is not None:
        ax.plot(
            [lily_estimate[0]],
            [lily_estimate[1]],
            "x",
            color="#e31a1c",
            markersize=7,
            zorder=13,
            label="LILY where TOMMY saw her",
        )
    if detection_pose is not None:
        x, y, t = (float(v) for v in detection_pose[:3])
        draw_pose(ax, (x, y, t), colour="#e31a1c", size=0.5, zorder=12)
        ax.plot([], [], "o", color="#e31a1c", markersize=5, label="TOMMY when it saw LILY")
    pad = 0.04 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - 2.2 * pad, y1 + pad)
    if title:
        ax.set_title(f"{title}\n{ax.get_title()}", fontsize=9)
    side_legend(ax)
    save_figure(fig, path)

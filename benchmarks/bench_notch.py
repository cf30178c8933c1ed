"""Benchmark: complete visibility over goals that are not convex, convex pieces against the hull.

Issue 13, item 3. For a target translating through a goal, the paper's rule (3.1.2) takes the
convex hull of the swept area, which is exact for a convex goal but too strict for an L, a U or
a zigzag: an obstacle in a notch empties the region. ``goal_pieces="convex"`` intersects the
regions of the goal's convex pieces (each piece with the paper's hull rule), the exact answer.
Prints, for three scenes (an L with a post in its notch, a U around two posts, a zigzag in a
random room), the time of each rule (median of ``--repeat`` runs, fresh environments so that no
cache is shared), their ratio, both areas and the area gained; the hull rule's region must lie
inside the exact one.

With ``--figures DIR`` it also draws the two pictures of the README text:

* ``notch_goal.png``: the L with a post in its notch, the hull rule's (empty) region beside
  the convex pieces' one;
* ``pinch_corner.png``: two boxes touching at a corner, partial visibility before (a sight line
  through the contact counted as clear: the rule before the fix, reproduced here by swapping
  in the old pass-through arcs) and after (touching obstacles are one blocker).

Run: ``python benchmarks/bench_notch.py [--repeat 5] [--figures docs/img]`` (under a minute
on 2 cores; the machine may be shared, so read the ratios, not the absolute times).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from shapely import affinity
from shapely.geometry import Polygon, box

import visplan
from visplan.testing import random_environment

DOT = box(-0.1, -0.1, 0.1, 0.1)
L_GOAL = Polygon([(1, 1), (6, 1), (6, 2), (2, 2), (2, 6), (1, 6)])


def _l_with_post() -> tuple[visplan.Environment, Polygon, Polygon]:
    return visplan.Environment(box(0, 0, 10, 10), [box(3.5, 3.5, 4, 4)]), DOT, L_GOAL


def _u_around_posts() -> tuple[visplan.Environment, Polygon, Polygon]:
    goal = Polygon([(3, 3), (9, 3), (9, 8), (8, 8), (8, 4), (4, 4), (4, 8), (3, 8)])
    posts = [box(5.5, 6.0, 6.5, 7.0), box(5.8, 9.0, 6.2, 9.4), box(1, 1, 1.5, 1.5)]
    body = Polygon([(-0.15, -0.1), (0.15, -0.1), (0.0, 0.2)])
    return visplan.Environment(box(0, 0, 12, 11), posts), body, goal


def _zigzag_in_a_room() -> tuple[visplan.Environment, Polygon, Polygon]:
    zig = Polygon([(0, 0), (4, 0), (4, 1), (2.4, 1), (2.4, 2), (0.8, 2), (0.8, 3), (0, 3)])
    goal = affinity.translate(zig, 8.0, 5.0)
    env = random_environment(7, n_obstacles=18, keep_clear=goal.buffer(0.6))
    return env, DOT, goal


SCENES: list[tuple[str, Callable[[], tuple[visplan.Environment, Polygon, Polygon]]]] = [
    ("L with a post in its notch", _l_with_post),
    ("U around two posts", _u_around_posts),
    ("zigzag in a random room", _zigzag_in_a_room),
]


def _timed(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def bench_goals(repeat: int) -> None:
    print("complete visibility over a goal that is not convex (paper 3.1.2)")
    for name, make in SCENES:

        def rule(pieces: str, make: Callable[..., Any] = make) -> Any:
            env, body, goal = make()  # fresh: no cached derived data shared between runs
            return visplan.complete_visibility(env, body, goal, goal_pieces=pieces)

        t_hull, hull = _timed(lambda: rule("hull"), repeat)
        t_cvx, exact = _timed(lambda: rule("convex"), repeat)
        env, _, goal = make()
        from visplan.convex_pieces import convex_pieces

        outside = hull.difference(exact).area
        print(
            f"  {name}: {len(env.obstacles)} obstacles, goal of {len(convex_pieces(goal))} convex "
            f"pieces; hull rule {t_hull:.3f} s, {hull.area:.3f} m^2; convex pieces "
            f"{t_cvx:.3f} s, {exact.area:.3f} m^2; time ratio {t_cvx / t_hull:.2f}; area gained "
            f"{exact.area - hull.area:.3f} m^2 (hull region outside the exact one {outside:.1e})"
        )


@contextmanager
def _old_pinch_rule() -> Iterator[None]:
    """The pass-through rule before pinch points were handled: a line through a vertex counts
    as clear when both of its halves are free, whichever free wedges they lie in."""

    from visplan import direction_arcs as da
    from visplan import edge_index as ei
    from visplan import target_apexes as ta

    def old_pass_through(free: list[tuple[float, float]]) -> list[tuple[float, float]]:
        if not free:
            return []
        cuts = da._cuts([a + s for arc in free for a in arc for s in (0.0, math.pi)])
        mids = da._mids(cuts)
        opposite = [m + math.pi for m in mids]
        keep = [
            a and b
            for a, b in zip(da._in_arcs(mids, free), da._in_arcs(opposite, free), strict=True)
        ]
        return da._arcs_from_mask(cuts, keep)

    saved = ei.pass_through_arcs, ta.pass_through_arcs, ta.beside
    ei.pass_through_arcs = ta.pass_through_arcs = old_pass_through
    ta.beside = lambda free, material: free
    try:
        yield
    finally:
        ei.pass_through_arcs, ta.pass_through_arcs, ta.beside = saved


def _corner_boxes() -> tuple[visplan.Environment, Polygon]:
    env = visplan.Environment(box(0, 0, 10, 8), [box(3, 3, 5, 5), box(5, 5, 7, 7)])
    return env, box(3.5, 6.0, 4.0, 6.5)


def draw_figures(folder: Path) -> None:
    from matplotlib.patches import Patch

    from visplan.drawing.scene import draw_polygon, frame, new_figure, save_figure

    def room(ax: Any, env: visplan.Environment) -> None:
        draw_polygon(ax, env.boundary, facecolor="#f7f7f2", edgecolor="black", linewidth=2)
        for ob in env.obstacles:
            draw_polygon(ax, ob, facecolor="#555555", edgecolor="black", linewidth=0.8)

    # Item 3: the L with a post in its notch.
    env, body, goal = _l_with_post()
    hull = visplan.complete_visibility(env, body, goal)
    exact = visplan.complete_visibility(env, body, goal, goal_pieces="convex")
    fig, _ = new_figure(env.bounds, width_in=11.0)
    fig.clear()
    fig.set_size_inches(11.0, 5.6)
    axes = fig.subplots(1, 2)
    for ax, region, title in (
        (axes[0], hull, f"hull rule (paper 3.1.2): {hull.area:.2f} m$^2$"),
        (axes[1], exact, f"convex pieces (exact): {exact.area:.2f} m$^2$"),
    ):
        room(ax, env)
        if not region.is_empty:
            draw_polygon(ax, region, facecolor="#2ca02c", alpha=0.45, edgecolor="#1b6e1b")
        draw_polygon(ax, goal, facecolor="none", edgecolor="#1f77b4", linewidth=2, hatch="//")
        frame(ax, env.bounds)
        ax.set_title(title, fontsize=10)
    fig.legend(
        handles=[
            Patch(facecolor="#2ca02c", alpha=0.45, label="target seen everywhere in the goal"),
            Patch(facecolor="none", edgecolor="#1f77b4", hatch="//", label="goal (an L)"),
            Patch(facecolor="#555555", label="obstacle (a post in the notch)"),
        ],
        loc="lower center",
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    fig.suptitle("Complete visibility of a 0.2 m target anywhere in an L-shaped goal", fontsize=11)
    save_figure(fig, folder / "notch_goal.png")

    # Item 4: two boxes touching at a corner.
    with _old_pinch_rule():
        env_b, target = _corner_boxes()  # a fresh environment: its sweep index is built here
        before = visplan.partial_visibility(env_b, target)
    env, target = _corner_boxes()
    after = visplan.partial_visibility(env, target)
    extra = before.difference(after)
    fig, _ = new_figure(env.bounds, width_in=11.0)
    fig.clear()
    fig.set_size_inches(11.0, 5.6)
    axes = fig.subplots(1, 2)
    for ax, region, title in (
        (axes[0], before, f"before: a line through the contact is clear ({before.area:.2f} m$^2$)"),
        (axes[1], after, f"after: touching boxes are one blocker ({after.area:.2f} m$^2$)"),
    ):
        room(ax, env)
        draw_polygon(ax, region, facecolor="#ff7f0e", alpha=0.4, edgecolor="#b35900")
        if region is before:
            draw_polygon(ax, extra, facecolor="#d62728", alpha=0.6, edgecolor="#d62728")
        draw_polygon(ax, target, facecolor="#1f77b4", edgecolor="black")
        ((px, py),) = env.pinch_points.tolist()
        ax.plot([px], [py], "o", color="#d62728", markersize=6)
        frame(ax, env.bounds)
        ax.set_title(title, fontsize=10)
    fig.legend(
        handles=[
            Patch(facecolor="#ff7f0e", alpha=0.4, label="target partly visible"),
            Patch(
                facecolor="#d62728",
                alpha=0.6,
                label=f"seen only through the contact point ({extra.area:.2f} m$^2$)",
            ),
            Patch(facecolor="#1f77b4", label="target"),
        ],
        loc="lower center",
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    fig.suptitle(
        "Partial visibility behind two boxes that touch at a corner (red dot)", fontsize=11
    )
    save_figure(fig, folder / "pinch_corner.png")
    print(
        f"pinch picture: before {before.area:.3f} m^2, after {after.area:.3f} m^2, "
        f"seen only through the contact {extra.area:.3f} m^2"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per rule and scene (median)")
    ap.add_argument("--figures", type=Path, default=None, help="folder for the two pictures")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error("--repeat: at least 1")
    bench_goals(args.repeat)
    if args.figures is not None:
        args.figures.mkdir(parents=True, exist_ok=True)
        draw_figures(args.figures)


if __name__ == "__main__":
    main()

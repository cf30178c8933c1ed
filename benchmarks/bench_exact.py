"""Benchmark: the exact regions (swept, aim cone, unknown orientation) against the fast bounds.

Prints, in one run:

* swept partial visibility over a goal (paper 3.2.2-3.2.3): the exact region's time and area
  beside ``partial_visibility_bounds`` at three resolutions (time, inner and outer area, the gap
  ``outer - inner`` and how much of it the exact region closes), on the thin-column scene of the
  tests and two random column scenes; the ratio of times;
* aim-robust placements (paper 4) at eps = 1, 3, 5 and 10 degrees: time of the exact region at
  three tolerances beside the paper's filter, the areas, and the share of the paper's filtered
  region whose widest clear cone is narrower than 2 eps (sampled placements, exact test);
* EDR with unknown orientation (paper 7): inner and outer bound, their gap and time at three
  orientation steps.

Run: ``python benchmarks/bench_exact.py [--figures docs/img]`` (a few minutes on 2 cores; the
machine may be shared, so read the ratios, not the absolute times).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon, box

import visplan
from visplan.aim_cone import aim_cone_details
from visplan.edr_rotating import rotating_edr_placements
from visplan.point_visibility import target_directions
from visplan.scene import scene_from_dict
from visplan.swept_exact import swept_partial_visibility_details
from visplan.testing import random_environment, random_polygon, random_target

_A = np.linspace(0.0, 2.0 * np.pi, 5, endpoint=False) + 0.3
PENTAGON = Polygon(np.column_stack([0.5 * np.cos(_A), 0.5 * np.sin(_A)]))


def as_scene(env: visplan.Environment, name: str) -> visplan.Scene:
    return scene_from_dict(
        {
            "name": name,
            "boundary": [list(c) for c in env.boundary.exterior.coords[:-1]],
            "obstacles": [
                {
                    "name": f"o{k}",
                    "kind": "column",
                    "polygon": [list(c) for c in o.exterior.coords[:-1]],
                }
                for k, o in enumerate(env.obstacles)
            ],
        },
        name,
    )


def column_scene() -> tuple[visplan.Environment, Polygon, Polygon]:
    env = visplan.Environment(
        [[0, 0], [10, 0], [10, 6], [0, 6]], [box(4.0, 2.8, 4.3, 3.1), box(6.5, 0.5, 7.0, 1.5)]
    )
    return env, PENTAGON, box(1.0, 2.4, 2.0, 3.6)


def random_column_scene(seed: int) -> tuple[visplan.Environment, Polygon, Polygon]:
    rng = np.random.default_rng(seed)
    while True:
        env = random_environment(rng, n_obstacles=12, vertices_per_obstacle=4, size=(8.0, 6.0))
        body = random_polygon(rng, (0.0, 0.0), 0.4, 5)
        c = rng.uniform([1.5, 1.5], [6.5, 4.5])
        goal = box(c[0] - 0.4, c[1] - 0.3, c[0] + 0.4, c[1] + 0.3)
        if env.free_space.contains(goal.buffer(0.45)):
            return env, body, goal


def bench_swept(figures: Path | None) -> None:
    print("== swept partial visibility over a goal (paper 3.2.2-3.2.3)")
    scenes = [("thin column", *column_scene())]
    scenes += [(f"columns seed {s}", *random_column_scene(s)) for s in (3, 8)]
    for name, env, body, goal in scenes:
        t0 = time.perf_counter()
        ex = swept_partial_visibility_details(env, body, goal)
        t_exact = time.perf_counter() - t0
        print(
            f"{name}: exact {t_exact:.2f} s, area {ex.region.area:.4f} m^2, "
            f"{ex.n_faces} faces, {ex.n_candidate_arcs} candidate arcs, "
            f"{len(ex.arcs)} on the boundary, tolerance {ex.tolerance * 1000:.2f} mm"
        )
        side = max(goal.bounds[2] - goal.bounds[0], goal.bounds[3] - goal.bounds[1])
        last = None
        # Finer cells than these can take minutes (bounds at 0.1 m once took 58 s on one scene).
        steps = (2.5, 5.0, 10.0) if name == "thin column" else (2.0, 3.0, 5.0)
        for r in (side / k for k in steps):
            t0 = time.perf_counter()
            b = visplan.partial_visibility_bounds_details(env, body, goal, resolution=r)
            t_b = time.perf_counter() - t0
            print(
                f"  bounds at {r:.3f} m: {t_b:6.2f} s (exact/bounds time {t_exact / t_b:5.2f}), "
                f"inner {b.inner.area:.4f}, outer {b.outer.area:.4f}, gap {b.gap_area:.4f} m^2; "
                f"exact - inner {ex.region.area - b.inner.area:.4f}, "
                f"outer - exact {b.outer.area - ex.region.area:.4f} "
                f"(inner outside exact "
                f"{b.inner.difference(ex.region).area:.1e}, exact outside outer "
                f"{ex.region.difference(b.outer).area:.1e})"
            )
            last = b
        if figures is not None and name == "thin column":
            from visplan.drawing.exact import swept_exact_figure

            swept_exact_figure(
                as_scene(env, "thin column"),
                str(figures / "swept_exact.png"),
                "Exact partial visibility of a pentagon translating through the goal (3.2.2-3.2.3)"
                "\nagainst the bounds at the finest resolution; red: conic arcs traced by a free "
                "shadow vertex",
                ex,
                goal,
                last,
            )
        sys.stdout.flush()


def aim_scene(seed: int) -> tuple[visplan.Environment, Polygon]:
    rng = np.random.default_rng(seed)
    env = random_environment(rng, n_obstacles=6, vertices_per_obstacle=4, size=(8.0, 6.0))
    target = random_target(rng, env, radius=0.35, n_vertices=4)
    assert target is not None
    return env, target


def bench_aim(figures: Path | None) -> None:
    print("== aim-robust placements (paper 4): whole cone (psi - eps, psi + eps) on the target")
    env, target = aim_scene(2)
    rng = np.random.default_rng(0)
    for deg in (1.0, 3.0, 5.0, 10.0):
        eps = math.radians(deg)
        t0 = time.perf_counter()
        paper = visplan.partial_visibility(env, target, aim_uncertainty=eps)
        t_paper = time.perf_counter() - t0
        line = []
        result = None
        for tol in (1e-2, 1e-3, 1e-4):
            t0 = time.perf_counter()
            ac = aim_cone_details(env, target, eps, tolerance=tol)
            line.append(
                f"tol {tol:g} m: {time.perf_counter() - t0:.2f} s, {ac.region.area:.4f} m^2"
            )
            result = ac
        assert result is not None
        x0, y0, x1, y1 = paper.bounds
        pts = rng.uniform([x0, y0], [x1, y1], size=(20000, 2))
        pts = pts[shapely.contains_xy(paper, pts[:, 0], pts[:, 1])][:400]
        narrow = sum(target_directions(env, target, p).widest < 2 * eps for p in pts)
        print(
            f"eps {deg:4.1f} deg: paper's filter {t_paper:.2f} s, {paper.area:.3f} m^2; exact "
            + "; ".join(line)
            + f"; paper - exact {paper.difference(result.region).area:.3f} m^2, exact - paper "
            f"{result.region.difference(paper).area:.3f} m^2; {100 * narrow / len(pts):.0f}% of "
            f"{len(pts)} sampled placements in the paper's region see the target over < 2 eps"
        )
        if figures is not None and deg == 5.0:
            from visplan.drawing.exact import aim_cone_figure

            aim_cone_figure(
                as_scene(env, "aim"),
                str(figures / "aim_cone.png"),
                "Aim uncertainty eps = 5 deg: placements with a whole cone psi +- eps on the "
                "target (section 4's definition)\nagainst the paper's filter of eps-fat core "
                "triangles",
                result,
                paper,
                target,
            )
        sys.stdout.flush()


def bench_edr(figures: Path | None) -> None:
    print("== EDR with the orientation unknown in [-0.3, 0.3] rad at both points (paper 7)")
    env = visplan.Environment(
        [[0, 0], [8, 0], [8, 6], [0, 6]], [box(2.0, 3.5, 2.6, 4.1), box(5.4, 3.6, 6.0, 4.4)]
    )
    body = Polygon([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]])
    g, h, rg = (3.6, 2.0), (4.0, 2.0), (-0.3, 0.3)
    last = None
    for deg in (8.0, 4.0, 2.0):
        t0 = time.perf_counter()
        res = rotating_edr_placements(env, body, g, h, rg, rg, angle_step=math.radians(deg))
        dt = time.perf_counter() - t0
        print(
            f"step {deg:3.0f} deg: {dt:.2f} s, inner {res.recognizable.area:.4f}, outer "
            f"{res.recognizable_outer.area:.4f}, gap "
            f"{res.recognizable_outer.area - res.recognizable.area:.4f} m^2; confusable (exact) "
            f"{res.confusable.area:.4f} m^2 from {len(res.critical)} critical poses"
        )
        last = res
    if figures is not None and last is not None:
        from visplan.drawing.exact import edr_rotating_figure

        edr_rotating_figure(
            as_scene(env, "edr"),
            str(figures / "edr_rotating.png"),
            "EDR for a target whose orientation is unknown within +-0.3 rad at G and at H "
            "(paper 7)\nconfusable placements come from the critical poses where two edges "
            "coincide",
            last,
            body,
            g,
            h,
            rg,
            rg,
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figures", type=Path, default=None, help="folder for the three pictures")
    args = ap.parse_args()
    if args.figures is not None:
        args.figures.mkdir(parents=True, exist_ok=True)
    bench_swept(args.figures)
    bench_aim(args.figures)
    bench_edr(args.figures)


if __name__ == "__main__":
    main()

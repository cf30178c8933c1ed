"""Benchmark: EDR placements (paper section 5) in the lab, goal `doorway`, failure `beside-door`.

Prints, in one run:

* the time of :func:`visplan.edr_placements` (certified inner bound, outer bound at sampled
  placements, confusable placements), of :func:`visplan.recognizable_placements` and of
  :func:`visplan.confusable_placements` for a 0.3 m square robot footprint, with the areas, at
  three cell sizes;
* the discrete case (5.1, exact): the reference point at the centre of each region;
* a baseline a user would otherwise write: a 20 cm grid of placements, and for each sampled
  placement of the target (the same samples as the outer bound) 16 points on each edge, the
  overlap decided point by point, sight lines tested against every edge with numpy; its time,
  the ratio, and its agreement with the exact sampled regions away from their boundaries.

* three runs of the lab at 0.1 m cells and of goal and failure sharing an edge (the failure
  region put on the doorway's top edge), with the medians against the goals (under 1 s, at
  least 30x the baseline, the shared edge under 2 s).

Run: ``python benchmarks/bench_edr.py`` (a few minutes on 2 shared cores).
"""

from __future__ import annotations

import itertools
import math
import statistics
import time

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

import visplan
from visplan.environment import Environment
from visplan.geometry import ring_edges

SQUARE = Polygon([[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]])


def timed(fn):  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def three(fn) -> list[float]:  # type: ignore[no-untyped-def]
    return [timed(fn)[0] for _ in range(3)]


# -- baseline ---------------------------------------------------------------------------------


def _orient(ax, ay, bx, by, cx, cy):  # type: ignore[no-untyped-def]
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def edge_points(body: Polygon, k: int) -> tuple[np.ndarray, np.ndarray]:
    c = np.asarray(body.exterior.coords)
    pts, nrm = [], []
    t = (np.arange(k) + 0.5) / k
    for a, b in itertools.pairwise(c):
        d = b - a
        pts.append(a + t[:, None] * d)
        nrm.append(np.broadcast_to(np.array([d[1], -d[0]]) / np.hypot(*d), (k, 2)))
    return np.concatenate(pts), np.concatenate(nrm)


def overlapping(x: np.ndarray, n: np.ndarray, other: BaseGeometry) -> bool:
    """Whether an edge of SQUARE with normal n, moved over ``other``, passes through x."""
    c = np.asarray(SQUARE.exterior.coords)
    for a, b in itertools.pairwise(c):
        d = b - a
        m = np.array([d[1], -d[0]]) / np.hypot(*d)
        if abs(math.atan2(m[0] * n[1] - m[1] * n[0], float(m @ n))) > 1e-9:
            continue
        if LineString([x - a, x - b]).distance(other) <= 1e-8:
            return True
    return False


def brute_force(
    env: Environment, grid: np.ndarray, q: np.ndarray, other: BaseGeometry, k: int = 16
) -> tuple[np.ndarray, np.ndarray]:
    """For each grid point: (sees some edge point of A_q, sees a non-overlap one)."""
    body = affinity.translate(SQUARE, *q)
    s, n = edge_points(body, k)
    over = np.array([overlapping(x, m, other) for x, m in zip(s, n, strict=True)])
    end = s + 1e-7 * n
    px, py = grid[:, None, 0], grid[:, None, 1]
    ex, ey = end[None, :, 0], end[None, :, 1]
    ok = ((px - s[None, :, 0]) * n[None, :, 0] + (py - s[None, :, 1]) * n[None, :, 1]) > 0
    edges = np.concatenate([env.edges, ring_edges([body])])
    for (ax, ay), (bx, by) in edges:
        d1 = _orient(px, py, ex, ey, ax, ay)
        d2 = _orient(px, py, ex, ey, bx, by)
        d3 = _orient(ax, ay, bx, by, px, py)
        d4 = _orient(ax, ay, bx, by, ex, ey)
        ok &= ~((d1 * d2 < 0) & (d3 * d4 < 0))
    return ok.any(axis=1), (ok & ~over[None, :]).any(axis=1)


def main() -> None:
    scene = visplan.load_scene("cornell_lab")
    env = scene.environment
    g, h = scene.region("doorway"), scene.region("beside-door")
    print(
        f"lab: {env.n_vertices} vertices; target: 0.3 m square; goal doorway, failure beside-door"
    )

    print("\npolygonal regions (5.2): certified inner bound, outer bound, confusable (inner)")
    print(f"{'cell [m]':>9} {'time [s]':>9} {'inner m2':>9} {'outer m2':>9} {'conf m2':>8}")
    results = {}
    for r in (0.15, 0.1, 0.075):
        t, d = timed(lambda r=r: visplan.edr_placements(env, SQUARE, g, h, resolution=r))
        results[r] = (t, d)
        print(
            f"{r:9.3f} {t:9.2f} {d.recognizable.area:9.3f} {d.recognizable_outer.area:9.3f} "
            f"{d.confusable.area:8.3f}"
        )
    t_rec, rec = timed(lambda: visplan.recognizable_placements(env, SQUARE, g, h))
    t_conf, conf = timed(lambda: visplan.confusable_placements(env, SQUARE, g, h))
    print(
        f"default cells: recognizable_placements {t_rec:.2f} s ({rec.area:.3f} m^2), "
        f"confusable_placements {t_conf:.2f} s ({conf.area:.3f} m^2)"
    )
    pg, ph = Point(g.centroid), Point(h.centroid)
    t_pt, dp = timed(lambda: visplan.edr_placements(env, SQUARE, pg, ph))
    print(
        f"\ndiscrete (5.1, exact) at the regions' centres: {t_pt:.3f} s, recognizable "
        f"{dp.recognizable.area:.3f} m^2, confusable {dp.confusable.area:.3f} m^2"
    )

    # Baseline: a 20 cm grid and the same sampled placements as the outer bound.
    t_ours, d = results[0.1]
    step = 0.2
    x0, y0, x1, y1 = env.bounds
    xs, ys = np.meshgrid(np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step))
    grid = np.column_stack([xs.ravel(), ys.ravel()])
    keep = env.free_space.difference(d.swept_goal).difference(d.swept_failure)
    grid = grid[shapely.covers(keep, shapely.points(grid))]
    t0 = time.perf_counter()
    rec_bf = np.ones(len(grid), dtype=bool)
    conf_bf = np.zeros(len(grid), dtype=bool)
    for samples, other in ((d.samples_goal, h), (d.samples_failure, g)):
        for q in samples:
            anything, good = brute_force(env, grid, q, other)
            rec_bf &= good
            conf_bf |= anything & ~good
    t_bf = time.perf_counter() - t0
    n_q = len(d.samples_goal) + len(d.samples_failure)
    print(
        f"\nbaseline: {len(grid)} grid points x {n_q} sampled placements x 64 edge points: "
        f"{t_bf:.2f} s; edr_placements at 0.1 m cells: {t_ours:.2f} s; "
        f"ratio baseline/ours {t_bf / t_ours:.2f}"
    )
    pts = shapely.points(grid)
    for name, ours, bf in (
        ("outer bound (sampled, exact)", d.recognizable_outer, rec_bf),
        ("confusable (sampled, exact)", d.confusable, conf_bf),
    ):
        away = (
            shapely.distance(ours.boundary, pts) > 0.05 if not ours.is_empty else np.ones_like(bf)
        )
        agree = (shapely.covers(ours, pts) == bf)[away]
        print(
            f"  {name}: agrees with the baseline at {agree.mean() * 100:.1f}% of "
            f"{away.sum()} grid points farther than 5 cm from its boundary"
        )
    inner_pts = shapely.covers(d.recognizable.buffer(-0.05), pts)
    print(
        f"  certified inner bound: {inner_pts.sum()} grid points inside it, "
        f"{(inner_pts & rec_bf).sum()} of them recognizable for the baseline"
    )

    lab_runs = three(lambda: visplan.edr_placements(env, SQUARE, g, h, resolution=0.1))
    x0, _, x1, y1 = g.bounds
    shared = Polygon([(x0, y1), (x1, y1), (x1, y1 + 0.6), (x0, y1 + 0.6)])
    shared_runs = three(lambda: visplan.edr_placements(env, SQUARE, g, shared, resolution=0.1))
    t_lab = statistics.median(lab_runs)
    print(
        f"\nthree runs, lab at 0.1 m: {', '.join(f'{t:.2f}' for t in lab_runs)} s, median "
        f"{t_lab:.2f} s (goal < 1 s); baseline/median {t_bf / t_lab:.1f}x (goal >= 30x)"
    )
    print(
        f"goal and failure sharing an edge, 0.1 m: {', '.join(f'{t:.2f}' for t in shared_runs)}"
        f" s, median {statistics.median(shared_runs):.2f} s (goal < 2 s)"
    )


if __name__ == "__main__":
    main()

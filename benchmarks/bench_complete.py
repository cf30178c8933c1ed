"""Benchmark of complete visibility regions (paper 3.1) against a brute-force grid.

Prints, measured in this process on this machine:

* the median time of ``visplan.complete_visibility`` on the lab (doorway: stationary,
  translating and rotating robot footprint) and on random scenes of about 100, 1,000 and
  10,000 obstacle vertices (visplan.testing.random_environment; the room grows with the number
  of obstacles so that their density stays that of the default 20 x 15 m room with 10
  obstacles, and separately in that fixed room, which only gets more cluttered);
* the baseline a user would otherwise write: the brute-force oracle of the tests (one
  ``conv({p} u K)`` per point, STRtree of obstacles, interior-intersection predicate) on a 5 cm
  grid, on the lab and the 100-vertex scene, and the speed-up;
* the scaling ``time(10,000) / time(1,000)``.

Goals: lab and 100-vertex regions at least 100x faster than the grid; 10,000
vertices under 1 s; time(10,000)/time(1,000) under 15.

Run: ``python benchmarks/bench_complete.py`` (about a minute).
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon, box

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from oracles import grid_complete_visibility  # the tests' brute-force oracle

import visplan
from visplan.complete_visibility import swept_hull
from visplan.testing import random_environment

GRID = 0.05  # [m]


def median_time(fn, repeats: int) -> float:
    fn()  # warm: per-environment caches, imports
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def robot(radius: float = 0.2, n: int = 16) -> Polygon:
    ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return Polygon(radius * np.column_stack([np.cos(ang), np.sin(ang)]))


def scene(n_obstacles: int, scaled: bool):
    s = math.sqrt(n_obstacles / 10.0) if scaled else 1.0
    w, h = 20.0 * s, 15.0 * s
    target = box(w / 2 - 0.5, h / 2 - 0.3, w / 2 + 0.5, h / 2 + 0.3)
    env = random_environment(
        1,
        n_obstacles=n_obstacles,
        vertices_per_obstacle=10,
        size=(w, h),
        nonconvex_fraction=0.0,  # star obstacles often fail to build at this count; merged
        keep_clear=target,  # overlapping ones are non-convex (and may have holes)
    )
    return env, target


def n_nonconvex(env) -> int:
    obs = np.asarray(env.obstacles, dtype=object)
    return int(np.sum(shapely.area(shapely.convex_hull(obs)) - shapely.area(obs) > 1e-9))


def main() -> None:
    print(f"complete visibility benchmark  (numpy {np.__version__}, shapely {shapely.__version__})")
    lab = visplan.load_scene("cornell_lab")
    env = lab.environment
    doorway = lab.region("doorway")

    t0 = time.perf_counter()
    visplan.complete_visibility(visplan.Environment(env.boundary, env.raw_obstacles), doorway)
    cold = time.perf_counter() - t0
    t_lab = median_time(lambda: visplan.complete_visibility(env, doorway), 51)
    t_trans = median_time(lambda: visplan.complete_visibility(env, robot(), doorway), 21)
    t_rot = median_time(
        lambda: visplan.complete_visibility(env, robot(), doorway, rotating=True), 21
    )
    print(f"\nlab ({env.n_vertices} vertices), target = doorway")
    print(
        f"  stationary               {t_lab * 1e3:8.2f} ms   "
        f"(first call on a new env {cold * 1e3:.2f} ms)"
    )
    print(f"  translating 0.2 m robot  {t_trans * 1e3:8.2f} ms")
    print(f"  rotating 0.2 m robot     {t_rot * 1e3:8.2f} ms")

    g_lab = median_time(lambda: grid_complete_visibility(env, doorway, GRID), 2)
    pts = grid_complete_visibility(env, doorway, GRID)
    exact = visplan.complete_visibility(env, doorway).area
    print(
        f"  5 cm brute-force grid    {g_lab * 1e3:8.1f} ms   ({len(pts) * GRID**2:.3f} m^2 "
        f"vs exact {exact:.3f} m^2)  speed-up {g_lab / t_lab:,.0f}x"
    )

    results = {}
    for scaled in (True, False):
        label = "room grows with n (constant density)" if scaled else "fixed 20 x 15 m room"
        print(f"\nrandom scenes, {label}; target 1 x 0.6 m at the centre")
        for n_obstacles in (10, 100, 1000):
            env_n, target = scene(n_obstacles, scaled)
            repeats = 21 if n_obstacles < 1000 else 9
            t = median_time(lambda e=env_n, k=target: visplan.complete_visibility(e, k), repeats)
            region = visplan.complete_visibility(env_n, target)
            results[(scaled, n_obstacles)] = t
            x0, y0, x1, y1 = env_n.bounds
            print(
                f"  n = {env_n.n_vertices:6d} vertices ({len(env_n.obstacles):4d} obstacles, "
                f"{n_nonconvex(env_n):3d} non-convex), {x1 - x0:5.1f} x {y1 - y0:5.1f} m: "
                f"{t * 1e3:8.2f} ms   region {region.area:8.2f} m^2"
            )
            if n_obstacles == 10 and scaled:
                hull = swept_hull(target)
                g = median_time(lambda e=env_n, k=hull: grid_complete_visibility(e, k, GRID), 2)
                print(f"    5 cm brute-force grid: {g * 1e3:8.1f} ms   speed-up {g / t:,.0f}x")
                results["grid100"] = g / t
        ratio = results[(scaled, 1000)] / results[(scaled, 100)]
        print(f"  time(10,000) / time(1,000) = {ratio:.2f}")
        results[("ratio", scaled)] = ratio

    print("\ngoals:")
    print(f"  lab >= 100x faster than the grid:        {g_lab / t_lab:,.0f}x")
    print(f"  100 vertices >= 100x faster than grid:   {results['grid100']:,.0f}x")
    worst = max(results[(True, 1000)], results[(False, 1000)])
    print(f"  10,000 vertices under 1 s:               {worst * 1e3:.1f} ms")
    worst_ratio = max(results[("ratio", True)], results[("ratio", False)])
    print(f"  time(10,000)/time(1,000) under 15:       {worst_ratio:.2f}")


if __name__ == "__main__":
    main()

"""Benchmark: partial visibility regions (paper 3.2.1), the aim filter (4) and the goal bounds.

Prints, in one run (three repetitions of each timed figure, the median and the runs):

* the exact stationary region for the lab's doorway, and for random maps of about 1,000, 3,000
  and 10,000 vertices (visplan.testing.scattered_scene), each on a freshly built environment
  (so the per-environment index is part of the time), with the complete visibility region of
  the same target in the same map beside it (the peer, far ahead of every other method) and
  the ratio; the growth exponent ``log(t(10k) / t(1k)) / log(10)``;
* a baseline a user would otherwise write, on the lab: a 5 cm grid where each free point casts
  rays to 64 samples of the target's boundary and sees it if one ray is unobstructed (numpy,
  vectorised over rays and edges); its agreement with the exact region; the speed ratio;
* the aim filter's time at 3 degrees;
* the bounds of a 0.2 m robot footprint translating through the doorway: inner and outer area,
  gap and time at 0.2, 0.1 and 0.05 m, with the ratio of the 0.05 m time to the 0.1 m one.

Run: ``python benchmarks/bench_partial.py`` (a few minutes on 2 shared cores).
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

import visplan
from visplan.environment import Environment
from visplan.geometry import ring_edges
from visplan.testing import scattered_scene


def timed(fn, repeat: int) -> tuple[float, object]:  # type: ignore[no-untyped-def]
    times, out = runs(fn, repeat)
    return statistics.median(times), out


def runs(fn, repeat: int = 3) -> tuple[list[float], object]:  # type: ignore[no-untyped-def]
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return times, out


def fmt(times: list[float]) -> str:
    return f"median {statistics.median(times):7.3f} s (runs {', '.join(f'{t:.3f}' for t in times)})"


def cold(boundary, obstacles, fn, repeat: int = 3) -> list[float]:  # type: ignore[no-untyped-def]
    """``fn(env)`` on a new environment each time (built outside the timer)."""
    times = []
    for _ in range(repeat):
        env = Environment(boundary, obstacles)
        _ = env.free_space
        t0 = time.perf_counter()
        fn(env)
        times.append(time.perf_counter() - t0)
    return times


def grid_baseline(
    env: Environment, target: Polygon, step: float = 0.05
) -> tuple[np.ndarray, np.ndarray]:
    """5 cm grid; a free point sees the target if one of 64 rays to its boundary is clear."""
    x0, y0, x1, y1 = env.bounds
    xs = np.arange(x0 + step / 2, x1, step)
    ys = np.arange(y0 + step / 2, y1, step)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    free = shapely.covers(env.free_space, shapely.points(pts)) & ~shapely.covers(
        target, shapely.points(pts)
    )
    pts = pts[free]
    ring = target.exterior
    samples = np.array([ring.interpolate(f, normalized=True).coords[0] for f in np.arange(64) / 64])
    edges = ring_edges([env.boundary, *env.obstacles])
    a, e = edges[:, 0], edges[:, 1] - edges[:, 0]
    seen = np.zeros(len(pts), dtype=bool)
    for chunk in range(0, len(pts), 256):
        p = pts[chunk : chunk + 256]
        d = samples[None, :, :] - p[:, None, :]  # (P, 64, 2) rays from p to samples
        w = a[None, None, :, :] - p[:, None, None, :]  # (P, 1, E, 2)
        den = d[..., None, 0] * e[None, None, :, 1] - d[..., None, 1] * e[None, None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * e[None, None, :, 1] - w[..., 1] * e[None, None, :, 0]) / den
            s = (w[..., 0] * d[..., None, 1] - w[..., 1] * d[..., None, 0]) / den
        blocked = ((t > 1e-9) & (t < 1 - 1e-9) & (s > 1e-9) & (s < 1 - 1e-9)).any(axis=2)
        seen[chunk : chunk + 256] = (~blocked).any(axis=1)
    return pts, seen


def main() -> None:
    scene = visplan.load_scene("cornell_lab")
    env = scene.environment
    door = scene.region("doorway")
    print("partial visibility of a stationary target (paper 3.2.1), exact")
    t_lab, region = timed(lambda: visplan.partial_visibility(env, door), 9)
    assert isinstance(region, (shapely.Polygon, shapely.MultiPolygon))
    print(
        f"  lab doorway        n = {env.n_vertices:5d}   median {t_lab * 1e3:8.1f} ms   "
        f"region {region.area:.2f} m^2"
    )
    growth = {}
    for n in (1000, 3000, 10000):
        boundary, obstacles, target = scattered_scene(n, seed=n)
        t_part = cold(boundary, obstacles, lambda e, k=target: visplan.partial_visibility(e, k))
        t_comp = cold(boundary, obstacles, lambda e, k=target: visplan.complete_visibility(e, k))
        env_n = Environment(boundary, obstacles)
        growth[n] = statistics.median(t_part)
        print(
            f"  random map n = {env_n.n_vertices:6d}   partial {fmt(t_part)}   complete "
            f"(peer) {statistics.median(t_comp) * 1e3:7.1f} ms   ratio "
            f"{statistics.median(t_part) / statistics.median(t_comp):5.1f}x"
        )
    exponent = math.log(growth[10000] / growth[1000]) / math.log(10.0)
    print(
        f"  growth exponent 1k -> 10k vertices: {exponent:.2f} (goal < 1.1); 10k: "
        f"{growth[10000]:.3f} s (goal < 1 s)"
    )

    print("baseline: 5 cm grid, 64 rays to the target's boundary per point (numpy), lab")
    t0 = time.perf_counter()
    pts, seen = grid_baseline(env, door)
    t_base = time.perf_counter() - t0
    inside = shapely.covers(region, shapely.points(pts))
    far = shapely.distance(region.boundary, shapely.points(pts)) > 1e-6 * env.scale
    agree = float(np.mean(inside[far] == seen[far]))
    print(
        f"  {len(pts)} free grid points   {t_base * 1e3:8.1f} ms   agrees with the exact region "
        f"on {100 * agree:.2f}% of them (the grid misses gaps narrower than its rays)"
    )
    print(f"  ratio baseline / exact: {t_base / t_lab:.0f}x")

    t_aim, filtered = timed(
        lambda: visplan.partial_visibility(env, door, aim_uncertainty=math.radians(3.0)), 5
    )
    assert isinstance(filtered, (shapely.Polygon, shapely.MultiPolygon))
    print(
        f"aim filter at 3 deg (paper 4), lab: median {t_aim * 1e3:.1f} ms, region "
        f"{filtered.area:.2f} m^2 of {region.area:.2f}"
    )

    print("bounds for a 0.2 m robot translating through the doorway (paper 3.2.2)")
    robot = Point(0, 0).buffer(0.2, quad_segs=4)
    medians = {}
    for r in (0.2, 0.1, 0.05):
        times, b = runs(
            lambda r=r: visplan.partial_visibility_bounds_details(env, robot, door, resolution=r)
        )
        assert isinstance(b, visplan.PartialBounds)
        medians[r] = statistics.median(times)
        print(
            f"  resolution {r:5.3f} m   inner {b.inner.area:8.4f} m^2   outer {b.outer.area:8.4f}"
            f" m^2   gap {b.gap_area:.5f} m^2   {len(b.cells):4d} cells   {fmt(times)}"
        )
    print(
        f"  0.05 m: {medians[0.05]:.2f} s (goal < 2 s), {medians[0.05] / medians[0.1]:.1f}x the "
        "0.1 m run (4x the cells)"
    )


if __name__ == "__main__":
    main()

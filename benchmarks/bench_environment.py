"""Benchmark: building an Environment from a large map (goal: 283k vertices under 1 s).

Prints, for maps of about 94k and 283k obstacle vertices (visplan.testing.scattered_scene:
convex obstacles scattered over a room that grows with their number, overlapping ones merged),
three repetitions of ``visplan.Environment(boundary, obstacles)`` (validation of every polygon,
the merge of touching and overlapping obstacles), and beside it in the same process the floor:
one vectorised validity check and one union of all the obstacles
(``shapely.is_valid`` and ``shapely.union_all`` over the prebuilt polygons, no validation of the
input lists), with the ratio. Free space is computed on first use, so it is timed separately.

Run: ``python benchmarks/bench_environment.py`` (about half a minute on 2 cores).
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import shapely

import visplan
from visplan.testing import scattered_scene


def timed(fn, repeat: int = 3) -> tuple[float, list[float]]:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def main() -> None:
    print("building an Environment (validation + merge), 3 runs each; floor: is_valid + union_all")
    for n in (100_000, 300_000):
        boundary, obstacles, _ = scattered_scene(n, seed=1)
        polys = shapely.polygons(np.asarray(obstacles))
        t_env, runs = timed(lambda b=boundary, o=obstacles: visplan.Environment(b, o))
        t_floor, _ = timed(
            lambda p=polys: (shapely.is_valid(p).all(), shapely.union_all(p)), repeat=3
        )
        env = visplan.Environment(boundary, obstacles)
        t0 = time.perf_counter()
        _ = env.free_space
        t_free = time.perf_counter() - t0
        print(
            f"  {env.n_vertices:7d} vertices ({len(obstacles)} obstacles -> {len(env.obstacles)}"
            f" merged): Environment median {t_env:.3f} s (runs "
            f"{', '.join(f'{t:.3f}' for t in runs)}), floor {t_floor:.3f} s, "
            f"ratio {t_env / t_floor:.2f}x the floor; free space on first use {t_free:.3f} s"
        )


if __name__ == "__main__":
    main()

"""Benchmark: building an Environment from a large map (goal: 283k vertices under 1 s of CPU).

Prints, for maps of about 94k and 283k obstacle vertices (visplan.testing.scattered_scene:
convex obstacles scattered over a room that grows with their number, overlapping ones merged),
three repetitions of ``visplan.Environment(boundary, obstacles)`` (validation of every polygon,
the merge of touching and overlapping obstacles), as wall and CPU time (the process's CPU time
is what the goal counts: on shared cores wall time also holds the waits for a core). Beside it,
in the same process, two baselines:

* the floor of the old design: one vectorised validity check and one union of all the
  obstacles (``shapely.is_valid`` and ``shapely.union_all`` over the prebuilt polygons, no
  validation of the input lists); the environment now unites only the groups that meet;
* reading the input alone: ``shapely.polygons(np.asarray(obstacles))``, the least any
  builder of shapely polygons from these lists pays.

Free space is computed on first use, so it is timed separately.

Run: ``python benchmarks/bench_environment.py`` (about half a minute on 2 cores).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import shapely

import visplan
from visplan.testing import scattered_scene


def timed(fn: Callable[[], Any], repeat: int = 3) -> tuple[float, float, list[float]]:
    """Median wall [s], median CPU [s] and the wall times of ``repeat`` runs of ``fn``."""
    walls, cpus = [], []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), walls


def main() -> None:
    print(
        "building an Environment (validation + merge), 3 runs each; floor: is_valid + union_all;"
        " input: shapely.polygons(np.asarray(obstacles))"
    )
    for n in (100_000, 300_000):
        boundary, obstacles, _ = scattered_scene(n, seed=1)
        polys = shapely.polygons(np.asarray(obstacles))
        t_env, c_env, runs = timed(lambda b=boundary, o=obstacles: visplan.Environment(b, o))
        t_floor, c_floor, _ = timed(
            lambda p=polys: (shapely.is_valid(p).all(), shapely.union_all(p)), repeat=3
        )
        t_in, c_in, _ = timed(lambda o=obstacles: shapely.polygons(np.asarray(o)))
        env = visplan.Environment(boundary, obstacles)
        c0, t0 = time.process_time(), time.perf_counter()
        _ = env.free_space
        t_free, c_free = time.perf_counter() - t0, time.process_time() - c0
        print(
            f"  {env.n_vertices:7d} vertices ({len(obstacles)} obstacles -> {len(env.obstacles)}"
            f" merged): Environment median {t_env:.3f} s wall / {c_env:.3f} s CPU (runs "
            f"{', '.join(f'{t:.3f}' for t in runs)}); floor {t_floor:.3f} s wall / "
            f"{c_floor:.3f} s CPU, ratio {c_env / c_floor:.2f}x (CPU); input alone {t_in:.3f} s "
            f"wall / {c_in:.3f} s CPU, ratio {c_env / c_in:.2f}x (CPU); free space on first use "
            f"{t_free:.3f} s wall / {c_free:.3f} s CPU"
        )


if __name__ == "__main__":
    main()

"""Seeded random scenes shared by the partial visibility and aim uncertainty tests."""

from __future__ import annotations

import numpy as np
from shapely.geometry import Polygon

import visplan
from visplan.errors import SceneError
from visplan.testing import random_environment, random_polygon


def random_scene(seed: int) -> tuple[visplan.Environment, Polygon]:
    """A seeded random room (rect or L) with convex and non-convex obstacles, and a target."""
    rng = np.random.default_rng(seed)
    room = "L" if seed % 2 else "rect"
    for _ in range(50):
        w, h = rng.uniform(8.0, 20.0), rng.uniform(6.0, 15.0)
        centre = (rng.uniform(1.0, w - 1.0), rng.uniform(1.0, h - 1.0))
        target = random_polygon(
            rng, centre, rng.uniform(0.2, 0.8), int(rng.integers(3, 7)), convex=rng.random() < 0.6
        )
        if not target.is_valid:
            continue
        try:
            env = random_environment(
                rng,
                n_obstacles=int(rng.integers(3, 25)),
                vertices_per_obstacle=int(rng.integers(3, 8)),
                room=room,
                size=(w, h),
                nonconvex_fraction=0.4,
                keep_clear=target,
            )
        except SceneError:
            continue  # random_polygon can make a self-intersecting non-convex obstacle
        if env.free_space.buffer(-1e-6).contains(target):
            return env, target
    raise AssertionError(f"no random scene for seed {seed}")

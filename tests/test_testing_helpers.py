"""The random scene generator used by the oracle tests and benchmarks makes valid scenes."""

from __future__ import annotations

import numpy as np
import pytest

from visplan.testing import random_environment, random_polygon, random_target


@pytest.mark.parametrize("convex", [True, False])
def test_random_polygons_are_simple(convex: bool) -> None:
    rng = np.random.default_rng(0)
    for n in (3, 4, 5, 8, 13):
        for _ in range(200):
            poly = random_polygon(rng, (0.0, 0.0), 1.0, n, convex=convex)
            assert poly.is_valid and len(poly.exterior.coords) == n + 1
            if convex:
                assert poly.convex_hull.area == pytest.approx(poly.area)


@pytest.mark.parametrize("room", ["rect", "L"])
def test_random_environments_are_valid_and_seeded(room: str) -> None:
    for seed in range(40):
        env = random_environment(seed, n_obstacles=25, room=room, nonconvex_fraction=1.0)
        assert env.free_space.area > 0.3 * env.boundary.area
        again = random_environment(seed, n_obstacles=25, room=room, nonconvex_fraction=1.0)
        assert env.free_space.equals(again.free_space)
        target = random_target(np.random.default_rng(seed), env)
        assert target is None or env.free_space.covers(target)


@pytest.mark.parametrize("n", [100, 2000])
def test_scattered_scenes_are_valid_seeded_and_keep_the_target_clear(n: int) -> None:
    from visplan import Environment
    from visplan.testing import scattered_scene

    boundary, obstacles, target = scattered_scene(n, seed=3)
    env = Environment(boundary, obstacles)
    assert 0.6 * n < env.n_vertices < 1.2 * n
    assert env.free_space.covers(target)
    assert env.obstacle_union.distance(target) > 0.1
    again = scattered_scene(n, seed=3)
    assert again[1] == obstacles and again[0] == boundary

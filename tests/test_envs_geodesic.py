"""sim.envs.geodesic: shortest-path distance to a region for a disc robot (the shaping potential).

Oracles: a hand-computed path round a wall; shortest paths on a 16-neighbour grid graph in the
same free space (``oracles_envs.grid_path_distance``: every grid path is a real path, so the
exact distance may not exceed it, and the grid is at most ~3 % plus two steps longer); the
straight-line distance as a lower bound; the triangle inequality along free segments; an
independent numpy clearance (``oracles_motion.clearance``) for the configuration space.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from oracles_envs import grid_path_distance
from oracles_motion import clearance
from shapely.geometry import Point, Polygon, box

from sim.envs.geodesic import PathDistance, configuration_space
from sim.envs.viewpoint_region import viewpoint_region
from visplan import Environment, load_scene

ROOM = [[0, 0], [10, 0], [10, 10], [0, 10]]
WALL = [[4, 0], [6, 0], [6, 8], [4, 8]]
TARGET = Polygon([(8, 1), (9, 1), (9, 2), (8, 2)])


def _maze() -> Environment:
    """A room with a wall from the south, a wall from the north, and a free-standing block."""
    return Environment(
        ROOM,
        [
            [[3, 0], [3.4, 0], [3.4, 7], [3, 7]],
            [[6, 3], [6.4, 3], [6.4, 10], [6, 10]],
            [[7.5, 1.5], [8.5, 1.5], [8.5, 2.5], [7.5, 2.5]],
        ],
    )


def test_the_way_round_a_wall_by_hand():
    env = Environment(ROOM, [WALL])
    d = PathDistance(env, TARGET, 0.5)
    # Corners of the grown wall: (3.5, 8.5) and (6.5, 8.5); then straight to (8, 2).
    expected = math.hypot(1.5, 7.0) + 3.0 + math.hypot(1.5, 6.5)
    assert d(2.0, 1.5) == pytest.approx(expected, abs=1e-9)
    assert d(7.0, 1.5) == pytest.approx(1.0, abs=1e-12)  # in plain view: the straight line
    assert d(8.5, 1.5) == 0.0  # inside
    assert sorted(map(tuple, d.corners)) == [(3.5, 8.5), (6.5, 8.5)]


def test_a_point_outside_the_free_space_is_charged_the_way_back_in():
    env = Environment(ROOM, [WALL])
    d = PathDistance(env, TARGET, 0.5)
    # (0.2, 1.5) is 0.3 m from the free space's edge x = 0.5.
    assert d(0.2, 1.5) == pytest.approx(0.3 + d(0.5, 1.5), abs=1e-9)


def test_a_target_behind_closed_walls_is_unreachable():
    env = Environment(ROOM, [[[6, 0], [6.4, 0], [6.4, 10], [6, 10]]])  # a wall across the room
    d = PathDistance(env, TARGET, 0.3)
    assert math.isinf(d(2.0, 2.0))
    assert d(7.5, 1.5) == pytest.approx(0.5, abs=1e-12)  # on the target's side


@pytest.mark.parametrize("radius", [0.2, 0.45])
def test_agrees_with_a_grid_graph_of_real_paths(radius):
    env = _maze()
    target = box(8.8, 8.5, 9.6, 9.5)
    d = PathDistance(env, target, radius)
    h = 0.2
    nodes, grid = grid_path_distance(d.free, d.target, env.bounds, h)
    assert len(nodes) > 500
    exact = np.array([d(x, y) for x, y in nodes])
    assert np.array_equal(np.isinf(exact), np.isinf(grid))
    ok = np.isfinite(grid)
    assert ok.sum() > 500
    # A grid path is a real path: never shorter than the shortest one ...
    assert np.all(exact[ok] <= grid[ok] + 1e-9)
    # ... and the 16-neighbourhood is within 2.8 % of straight, plus a step at either end.
    assert np.all(grid[ok] <= 1.028 * exact[ok] + 2 * h)
    # The maze makes paths much longer than straight lines: the comparison compared something.
    straight = shapely.distance(shapely.points(nodes[ok]), d.target)
    assert np.max(exact[ok] - straight) > 5.0


def test_bounds_and_triangle_inequality_on_the_lab():
    scene = load_scene("cornell_lab")
    region = viewpoint_region("cornell_lab", "doorway", 0.1)
    d = PathDistance(scene.environment, region, 0.215)
    rng = np.random.default_rng(3)
    x0, y0, x1, y1 = scene.environment.bounds
    pts = rng.uniform((x0, y0), (x1, y1), size=(300, 2))
    pts = pts[shapely.covers(d.free, shapely.points(pts))]
    values = np.array([d(x, y) for x, y in pts])
    assert np.all(np.isfinite(values))
    straight = shapely.distance(shapely.points(pts), region)
    assert np.all(values >= straight - 1e-9)
    # |d(p) - d(q)| <= |pq| whenever the segment pq is free.
    checked = 0
    for i in range(0, len(pts) - 1, 2):
        p, q = pts[i], pts[i + 1]
        if shapely.covers(d.free, shapely.LineString([p, q])):
            assert abs(values[i] - values[i + 1]) <= math.dist(p, q) + 1e-9
            checked += 1
    assert checked > 10
    # From tommy-west the straight line runs into furniture: the path is longer.
    assert d(1.8, 4.2) > region.distance(Point(1.8, 4.2)) + 0.1


def test_the_configuration_space_keeps_the_disc_clear():
    env = _maze()
    r = 0.3
    free = configuration_space(env, r)
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 10, size=(4000, 2))
    inside = shapely.covers(free, shapely.points(pts))
    c = clearance(env, pts)
    assert np.all(c[inside] >= r - 1e-9)  # conservative: the disc fits everywhere in it
    # and it is not much smaller than the true free space: mitred corners reach r*(sqrt(2)-1).
    assert np.all(inside[c >= r * math.sqrt(2) + 1e-9])

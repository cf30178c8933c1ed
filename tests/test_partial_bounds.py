"""Bounds of the partial visibility region of a target translating through a goal (3.2.2-3.2.3)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from oracles_partial import sees_partially
from shapely import affinity
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.errors import SceneError
from visplan.swept_partial import common_part, minkowski_sum

SQUARE = Polygon([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
_A = np.linspace(0.0, 2.0 * np.pi, 5, endpoint=False) + 0.3
PENTAGON = Polygon(np.column_stack([0.5 * np.cos(_A), 0.5 * np.sin(_A)]))
ELL = Polygon([[-0.3, -0.3], [0.3, -0.3], [0.3, -0.1], [-0.1, -0.1], [-0.1, 0.3], [-0.3, 0.3]])


def moving_shadow_scene() -> tuple[visplan.Environment, Polygon]:
    """A room with a thin column and a box; the goal lies in front of the column.

    The pentagonal target is wider than the column, so the column's shadow is a triangle whose
    free apex (where two moving visibility rays cross) traces a curve as the target translates:
    the swept shadow is not polygonal and the bounds differ (paper 3.2.2).
    """
    env = visplan.Environment(
        [[0, 0], [10, 0], [10, 6], [0, 6]],
        [box(4.0, 2.8, 4.3, 3.1), box(6.5, 0.5, 7.0, 1.5)],
    )
    goal = box(1.0, 2.4, 2.0, 3.6)
    return env, goal


def random_points_in(geom: Polygon, n: int, rng: np.random.Generator) -> np.ndarray:
    x0, y0, x1, y1 = geom.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(40 * n, 2))
    inside = [p for p in pts if geom.buffer(-1e-6).covers(Point(p))]
    return np.asarray(inside[:n])


@pytest.fixture(scope="module")
def bounds_by_resolution() -> dict[float, visplan.PartialBounds]:
    env, goal = moving_shadow_scene()
    return {
        r: visplan.partial_visibility_bounds_details(env, PENTAGON, goal, resolution=r)
        for r in (0.4, 0.2, 0.1)
    }


def test_inner_inside_outer_and_gap_shrinks(
    bounds_by_resolution: dict[float, visplan.PartialBounds],
) -> None:
    gaps = []
    ordered = sorted(bounds_by_resolution.items(), reverse=True)
    for r, b in ordered:
        assert b.inner.area > 0.0
        assert b.resolution == r
        gaps.append(b.gap_area)
    assert gaps[0] > 0.0
    assert gaps[1] <= gaps[0] + 1e-9 and gaps[2] <= gaps[1] + 1e-9
    assert gaps[2] < 0.75 * gaps[0]
    # Halving the resolution refines the cells and keeps the coarser samples: the inner bound
    # only grows and the outer bound only shrinks.
    for (_, coarse), (_, fine) in itertools.pairwise(ordered):
        assert coarse.inner.difference(fine.inner).area < 1e-7
        assert fine.outer.difference(coarse.outer).area < 1e-7


def test_inner_is_certified_by_the_oracle(
    bounds_by_resolution: dict[float, visplan.PartialBounds],
) -> None:
    env, goal = moving_shadow_scene()
    rng = np.random.default_rng(3)
    inner = bounds_by_resolution[0.2].inner
    placements = random_points_in(goal, 12, rng)
    for p in random_points_in(inner, 25, rng):
        for g in placements:
            placed = affinity.translate(PENTAGON, g[0], g[1])
            assert sees_partially(env, placed, (p[0], p[1])), (tuple(p), tuple(g))


def test_inner_inside_every_stationary_region(
    bounds_by_resolution: dict[float, visplan.PartialBounds],
) -> None:
    # Placements that are not among the samples (the inner bound was never intersected with
    # their regions): the certificate must hold there too, by area.
    env, goal = moving_shadow_scene()
    rng = np.random.default_rng(4)
    b = bounds_by_resolution[0.4]
    fresh = [
        g for g in random_points_in(goal, 12, rng) if np.min(np.hypot(*(b.samples - g).T)) > 0.01
    ]
    assert len(fresh) >= 8
    for g in fresh:
        stationary = visplan.partial_visibility(env, affinity.translate(PENTAGON, g[0], g[1]))
        assert b.inner.difference(stationary).area < 1e-9


def test_outside_outer_some_sample_is_hidden(
    bounds_by_resolution: dict[float, visplan.PartialBounds],
) -> None:
    env, _ = moving_shadow_scene()
    b = bounds_by_resolution[0.4]
    rng = np.random.default_rng(5)
    hidden = 0
    for p in rng.uniform([0, 0], [10, 6], size=(300, 2)):
        pt = Point(p)
        if b.outer.covers(pt) or b.swept.covers(pt) or not env.free_space.covers(pt):
            continue
        if b.outer.boundary.distance(pt) < 1e-6:
            continue
        assert not all(
            sees_partially(env, affinity.translate(PENTAGON, g[0], g[1]), (p[0], p[1]))
            for g in b.samples
        )
        hidden += 1
    assert hidden > 10


def test_partial_visibility_with_a_goal_is_the_inner_bound() -> None:
    env, goal = moving_shadow_scene()
    region = visplan.partial_visibility(env, SQUARE, goal)
    inner, _ = visplan.partial_visibility_bounds(env, SQUARE, goal)
    assert region.symmetric_difference(inner).area < 1e-9
    # The 0.4 m square swept through the 1 x 1.2 m goal box is the box grown by 0.2 m.
    swept = box(1.0 - 0.2, 2.4 - 0.2, 2.0 + 0.2, 3.6 + 0.2)
    assert region.intersection(swept).area < 1e-9
    # With aim uncertainty the inner bound only shrinks.
    filtered = visplan.partial_visibility(env, SQUARE, goal, aim_uncertainty=0.05)
    assert filtered.difference(region).area < 1e-9


def test_non_convex_target_is_certified() -> None:
    env, goal = moving_shadow_scene()
    b = visplan.partial_visibility_bounds_details(env, ELL, goal, resolution=0.3)
    assert b.inner.area > 0.0 and b.inner.difference(b.outer).area < 1e-9
    assert all(not k.is_empty for k in b.common_parts)
    rng = np.random.default_rng(7)
    placements = random_points_in(goal, 8, rng)
    for p in random_points_in(b.inner, 15, rng):
        for g in placements:
            assert sees_partially(env, affinity.translate(ELL, g[0], g[1]), (p[0], p[1]))


def test_adding_an_obstacle_never_enlarges_the_bounds() -> None:
    env, goal = moving_shadow_scene()
    inner, outer = visplan.partial_visibility_bounds(env, SQUARE, goal, resolution=0.5)
    more = env.with_obstacles([box(7.5, 3.5, 8.0, 5.0)])
    inner2, outer2 = visplan.partial_visibility_bounds(more, SQUARE, goal, resolution=0.5)
    assert inner2.difference(inner).area < 1e-9
    assert outer2.difference(outer).area < 1e-9
    assert outer2.area < outer.area


def test_lab_robot_through_the_doorway() -> None:
    scene = visplan.load_scene("cornell_lab")
    robot = Point(0, 0).buffer(0.2, quad_segs=4)
    b = visplan.partial_visibility_bounds_details(
        scene.environment, robot, scene.region("doorway"), resolution=0.2
    )
    assert b.inner.area > 1.0
    assert b.inner.difference(b.outer).area < 1e-9
    assert b.uncertified_area == 0.0


def test_common_part_and_minkowski_sum_known_answers() -> None:
    a = box(-1, -1, 1, 1)
    k = common_part(a, box(0, 0, 0.5, 0.5))
    assert k.symmetric_difference(box(-0.5, -0.5, 1, 1)).area < 1e-12
    assert common_part(a, box(0, 0, 3, 3)).is_empty
    s = minkowski_sum(a, box(0, 0, 0.5, 0.5))
    assert s.symmetric_difference(box(-1, -1, 1.5, 1.5)).area < 1e-12
    tri = Polygon([[0, 0], [1, 0], [0, 1]])
    assert (
        minkowski_sum(tri, tri).symmetric_difference(Polygon([[0, 0], [2, 0], [0, 2]])).area < 1e-12
    )
    # An L-shaped target: erosion by a small square keeps a thinner L.
    k = common_part(ELL, box(0, 0, 0.05, 0.05))
    assert k.area == pytest.approx(ELL.area - 0.05 * ELL.length / 2 + 0.05**2, rel=0.05)


def test_a_tiny_target_gets_its_cells_split() -> None:
    env, _ = moving_shadow_scene()
    tiny = Polygon([[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]])
    b = visplan.partial_visibility_bounds_details(
        env, tiny, box(1.0, 2.4, 1.2, 2.6), resolution=0.2
    )
    assert len(b.cells) > 1 and b.uncertified_area == 0.0
    assert b.inner.area > 0.0


@pytest.mark.parametrize(
    ("target", "goal", "resolution", "message"),
    [
        (SQUARE, [[0, 0], [1, 1]], None, "goal"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], box(1, 1, 2, 2), None, "target"),
        (SQUARE, box(3.5, 2.5, 4.5, 3.0), None, "overlaps an obstacle"),
        (SQUARE, box(9.0, 2.0, 9.9, 3.0), None, "leaves the boundary"),
        (SQUARE, box(1, 2.4, 2, 3.6), float("nan"), "resolution"),
        (SQUARE, box(1, 2.4, 2, 3.6), -0.1, "resolution"),
        (SQUARE, box(1, 2.4, 2, 3.6), 0.0, "resolution"),
    ],
)
def test_bad_input(target: object, goal: object, resolution: object, message: str) -> None:
    env, _ = moving_shadow_scene()
    with pytest.raises(SceneError, match=message):
        visplan.partial_visibility_bounds(env, target, goal, resolution=resolution)  # type: ignore[arg-type]


def test_rotating_target_bounds_are_certified() -> None:
    env, goal = moving_shadow_scene()
    b = visplan.partial_visibility_bounds_details(
        env, PENTAGON, goal, resolution=0.4, rotating=True
    )
    fixed = visplan.partial_visibility_bounds_details(env, PENTAGON, goal, resolution=0.4)
    assert b.inner.area > 0.0 and b.inner.difference(b.outer).area < 1e-9
    # Turning too is harder to watch than translating alone.
    assert b.inner.difference(fixed.inner).area < 1e-9
    assert b.outer.difference(fixed.outer).area < 1e-3 * fixed.outer.area
    rng = np.random.default_rng(11)
    for p in random_points_in(b.inner, 15, rng):
        for g in random_points_in(goal, 4, rng):
            for theta in rng.uniform(0.0, 2.0 * np.pi, 3):
                turned = affinity.rotate(PENTAGON, theta, origin=(0, 0), use_radians=True)
                placed = affinity.translate(turned, g[0], g[1])
                assert sees_partially(env, placed, (p[0], p[1]))
    # The reference point outside the target: nothing is common to every orientation.
    off = affinity.translate(PENTAGON, 0.45, 0.0)
    e = visplan.partial_visibility_bounds_details(env, off, goal, resolution=0.4, rotating=True)
    assert e.inner.is_empty and e.uncertified_area == pytest.approx(goal.area)
    # Next to the column the pentagon fits at its given orientation but not turning.
    near = box(3.0, 2.4, 3.51, 3.6)
    assert visplan.partial_visibility_bounds(env, PENTAGON, near, resolution=0.6)[1].area > 0
    with pytest.raises(SceneError, match="rotating and translating"):
        visplan.partial_visibility_bounds(env, PENTAGON, near, rotating=True)

"""Aim uncertainty in the partial visibility model (paper section 4)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from oracles_partial import sees_partially
from random_scenes import random_scene
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.aim_uncertainty import (
    MAX_SPAN,
    VisibilityPolygon,
    core_triangle,
    visibility_polygons,
)


def slit_scene(gap: float = 0.01) -> tuple[visplan.Environment, Polygon]:
    """A 1 m thick wall across the room with one slit ``gap`` wide; the target on the left."""
    wall_low = box(4.0, 0.0, 5.0, 3.0)
    wall_high = box(4.0, 3.0 + gap, 5.0, 6.0)
    env = visplan.Environment([[0, 0], [10, 0], [10, 6], [0, 6]], [wall_low, wall_high])
    return env, box(1.0, 2.5, 2.0, 3.5)


def test_needle_thin_gap_is_removed_by_the_aim_filter() -> None:
    env, target = slit_scene()
    exact = visplan.partial_visibility(env, target)
    filtered = visplan.partial_visibility(env, target, aim_uncertainty=math.radians(2.0))
    # Through the slit the exact region reaches the far side of the wall...
    far = Point(7.0, 3.005)
    assert sees_partially(env, target, (far.x, far.y))
    assert exact.covers(far)
    right = box(5.0, 0.0, 10.0, 6.0)
    assert exact.intersection(right).area > 0.0
    # ...but only through wedges narrower than the aim uncertainty, which are dropped.
    assert filtered.intersection(right).area < 1e-9
    assert not filtered.covers(far)
    # The near side, seen through wide wedges, stays.
    assert filtered.covers(Point(3.0, 1.0)) and filtered.covers(Point(0.5, 5.5))
    assert filtered.difference(exact).area < 1e-9


def test_wide_gap_survives_the_aim_filter() -> None:
    env, target = slit_scene(gap=1.0)
    filtered = visplan.partial_visibility(env, target, aim_uncertainty=math.radians(2.0))
    assert filtered.intersection(box(5.0, 0.0, 10.0, 6.0)).area > 0.5


@pytest.mark.parametrize("seed", range(10))
def test_filtered_inside_unfiltered_and_monotone(seed: int) -> None:
    env, target = random_scene(seed)
    exact = visplan.partial_visibility(env, target)
    assert visplan.partial_visibility(env, target, aim_uncertainty=0.0).equals(exact)
    previous = exact
    for deg in (0.5, 2.0, 5.0, 15.0):
        region = visplan.partial_visibility(env, target, aim_uncertainty=math.radians(deg))
        assert region.difference(exact).area < 1e-8
        assert region.difference(previous).area < 1e-8
        previous = region
    assert visplan.partial_visibility(env, target, aim_uncertainty=math.pi).is_empty


def test_core_triangle_of_a_straight_chain_is_the_whole_polygon() -> None:
    vp = VisibilityPolygon(
        apex=np.array([0.0, 0.0]),
        angle0=0.0,
        angle1=math.pi / 2,
        chain=np.array([[2.0, 0.0], [1.0, 1.0], [0.0, 2.0]]),
        far_polygon=0,
        kind=1,
    )
    core = core_triangle(vp)
    assert core is not None
    assert Polygon(core).area == pytest.approx(2.0, rel=1e-8)


def test_core_triangle_of_a_dented_chain() -> None:
    # The far chain bulges to (0.5, 0.5): the base must pass beyond it; the largest triangle
    # with sides on the axes then has legs 2 and 2/3 (area 2/3), not the symmetric 1 x 1.
    vp = VisibilityPolygon(
        apex=np.array([1.0, 1.0]),
        angle0=0.0,
        angle1=math.pi / 2,
        chain=np.array([[3.0, 1.0], [1.5, 1.5], [1.0, 3.0]]),
        far_polygon=2,
        kind=1,
    )
    core = core_triangle(vp)
    assert core is not None
    assert Polygon(core).area == pytest.approx(2.0 / 3.0, rel=1e-7)
    assert Polygon(core).difference(vp.polygon()).area < 1e-12


@pytest.mark.parametrize("seed", range(5))
def test_core_triangles_inscribed_and_spanning(seed: int) -> None:
    env, target = random_scene(seed)
    tri = visplan.visibility_triangles(env, target)
    vps = visibility_polygons(tri)
    assert sum(len(vp.chain) for vp in vps) == 2 * len(tri)
    for vp in vps:
        assert 0.0 < vp.apex_angle < MAX_SPAN + 1e-12
        core = core_triangle(vp)
        if core is None:
            continue
        fan = vp.polygon().buffer(0)
        assert Polygon(core).difference(fan).area <= 1e-9 * max(fan.area, 1e-3)
        a0 = math.atan2(*(core[1] - core[0])[::-1])
        a1 = math.atan2(*(core[2] - core[0])[::-1])
        assert math.remainder(a0 - vp.angle0, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        assert math.remainder(a1 - vp.angle1, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_visibility_polygons_merge_triangles_on_one_polygon() -> None:
    env, target = random_scene(2)
    tri = visplan.visibility_triangles(env, target)
    vps = visibility_polygons(tri)
    assert len(vps) < len(tri)
    # Two consecutive polygons of one run end on different polygons, or the run was too wide.
    adjacent = 0
    for a, b in itertools.pairwise(vps):
        if a.kind == b.kind and np.array_equal(a.apex, b.apex) and a.angle1 == b.angle0:
            adjacent += 1
            assert a.far_polygon != b.far_polygon or b.angle1 - a.angle0 >= MAX_SPAN
    assert adjacent > 0

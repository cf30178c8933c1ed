"""shrink: erosion of a placement region by the sensor's positional uncertainty (paper 4).

Oracle: distances measured by shapely from densely sampled points of the result to the input
region's boundary; every one must be at least eps (the result is conservative).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

import visplan
from visplan.errors import SceneError
from visplan.testing import random_polygon


def _region(seed: int):
    """A random non-convex region, sometimes with a hole, sometimes in two pieces."""
    rng = np.random.default_rng(seed)
    outer = random_polygon(rng, (0.0, 0.0), 5.0, int(rng.integers(5, 16)), convex=False)
    if not outer.is_valid:
        outer = outer.convex_hull
    if rng.random() < 0.5:
        hole = random_polygon(rng, (rng.uniform(-1, 1), rng.uniform(-1, 1)), 1.2, 6)
        outer = outer.difference(hole)
    if rng.random() < 0.3:
        outer = outer.union(random_polygon(rng, (12.0, 0.0), 3.0, 7))
    return outer


def _boundary_samples(geom, step: float) -> np.ndarray:
    return shapely.get_coordinates(shapely.segmentize(geom.boundary, step))


def _assert_conservative(region, shrunk, eps: float) -> None:
    assert shrunk.difference(region).area <= 1e-12
    if shrunk.is_empty:
        return
    pts = shapely.points(_boundary_samples(shrunk, eps / 40.0))
    assert shapely.covered_by(pts, region).all()
    d = shapely.distance(region.boundary, pts)
    assert d.min() >= eps * (1.0 - 1e-9), f"a point of the result is {d.min():.9g} < {eps} away"


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), eps=st.floats(0.01, 2.0))
def test_shrunk_region_is_inside_and_at_least_eps_from_the_boundary(seed, eps):
    region = _region(seed)
    shrunk = visplan.shrink(region, eps)
    _assert_conservative(region, shrunk, eps)
    # ...and not needlessly small: it contains the erosion by 1 % more (computed finely).
    finer = region.buffer(-1.01 * eps, quad_segs=64)
    assert finer.difference(shrunk).area <= 1e-9 * max(region.area, 1.0)


def test_plain_negative_buffer_is_not_conservative_at_reflex_corners():
    # The check above can fail: GEOS's chords cut into the arcs around a reflex corner.
    region = Polygon([(0, 0), (4, 0), (4, 4), (2, 4), (2, 2), (0, 2)])
    eps = 0.5
    plain = region.buffer(-eps)
    d = shapely.distance(region.boundary, shapely.points(_boundary_samples(plain, eps / 40)))
    assert d.min() < eps * (1 - 1e-4)
    _assert_conservative(region, visplan.shrink(region, eps), eps)


def test_shrinking_an_l_shape_has_the_hand_computed_area():
    # The L of three unit squares eroded by 0.25: the reflex corner (1, 1) cuts a quarter disc.
    region = Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    eps = 0.25
    shrunk = visplan.shrink(region, eps)
    # Exact erosion: the arms [0.25, 1.75] x [0.25, 0.75] and [0.25, 0.75] x [0.25, 1.75], plus
    # the square [0.75, 1]^2 minus the quarter disc of radius 0.25 around the reflex corner.
    exact_area = 2 * 1.5 * 0.5 - 0.5 * 0.5 + (0.25**2 - math.pi * 0.25**2 / 4)
    assert exact_area * 0.985 < shrunk.area <= exact_area


def test_zero_uncertainty_returns_the_region():
    region = box(0, 0, 3, 2)
    assert visplan.shrink(region, 0.0).equals(region)
    assert visplan.shrink(region, 0).equals(region)


@pytest.mark.parametrize("eps", [-0.1, float("nan"), float("inf"), "0.1", None, True])
def test_bad_uncertainty_is_a_scene_error(eps):
    with pytest.raises(SceneError, match="position_uncertainty"):
        visplan.shrink(box(0, 0, 1, 1), eps)


@pytest.mark.parametrize("region", [LineString([(0, 0), (1, 1)]), Point(0, 0), "box", None])
def test_non_polygonal_region_is_a_scene_error(region):
    with pytest.raises(SceneError, match="region"):
        visplan.shrink(region, 0.1)


def test_empty_and_vanishing_regions():
    assert visplan.shrink(Polygon(), 0.1).is_empty
    assert visplan.shrink(box(0, 0, 1, 1), 0.6).is_empty
    two = MultiPolygon([box(0, 0, 1, 1), box(2, 0, 5, 3)])
    one = visplan.shrink(two, 0.6)
    assert one.geom_type == "Polygon" and box(2, 0, 5, 3).contains(one)


def test_numpy_scalars_are_accepted():
    assert not visplan.shrink(box(0, 0, 2, 2), np.float32(0.5)).is_empty


def test_lab_region_shrunk_keeps_a_safe_margin():
    scene = visplan.load_scene("cornell_lab")
    region = visplan.complete_visibility(scene.environment, scene.region("doorway"))
    shrunk = visplan.shrink(region, 0.1)
    assert shrunk.area > 0.5
    _assert_conservative(region, shrunk, 0.1)

"""sim.envs.distance.RegionDistance: the environments' inside test and distance, against shapely.

Oracle: shapely's ``contains_xy`` and ``distance`` (GEOS) at many points, on the viewpoint
regions of the shipped scenes and on random regions with several parts and holes; points inside
the index's grid, outside it, and on vertices. And the environment's ``info["distance"]`` against
shapely's distance of the true pose.
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

import sim.envs  # noqa: F401  (registers the ids)
from sim.envs.distance import RegionDistance
from sim.envs.viewpoint_region import viewpoint_region


def _agree(region, index, pts):
    inside = shapely.contains_xy(region, pts[:, 0], pts[:, 1])
    dist = shapely.distance(region, shapely.points(pts))
    got = [index(float(x), float(y)) for x, y in pts]
    for (gi, gd), ri, rd, p in zip(got, inside, dist, pts, strict=True):
        if rd > 1e-9:  # off the boundary: the inside test is defined
            assert gi == bool(ri), p
        assert gd == pytest.approx(0.0 if ri else rd, abs=1e-9), p


@pytest.mark.parametrize(("scene", "goal"), [("cornell_lab", "doorway"), ("office", "printer-bay")])
def test_agrees_with_shapely_on_the_shipped_regions(scene, goal):
    region = viewpoint_region(scene, goal, 0.1)
    x0, y0, x1, y1 = region.bounds
    index = RegionDistance(region, (x0 - 1, y0 - 1, x1 + 1, y1 + 1), cell=0.5)
    rng = np.random.default_rng(0)
    inner = rng.uniform((x0 - 1, y0 - 1), (x1 + 1, y1 + 1), size=(4000, 2))
    outer = rng.uniform((x0 - 6, y0 - 6), (x1 + 6, y1 + 6), size=(500, 2))  # beyond the grid
    _agree(region, index, np.concatenate([inner, outer]))
    # The vertices themselves: distance 0.
    for x, y in list(region.exterior.coords)[:20]:
        assert index(x, y)[1] == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    cell=st.sampled_from([0.13, 0.5, 2.0]),
)
def test_agrees_with_shapely_on_random_regions_with_holes(seed, cell):
    rng = np.random.default_rng(seed)
    blobs = [shapely.Point(*rng.uniform(0, 10, 2)).buffer(rng.uniform(0.5, 2.5)) for _ in range(6)]
    region = shapely.union_all(blobs)
    for _ in range(3):  # holes
        region = region.difference(box(*(c := rng.uniform(0, 9, 2)), *(c + rng.uniform(0.2, 1.5))))
    if region.is_empty:
        return
    index = RegionDistance(region, (-1.0, -1.0, 11.0, 11.0), cell=cell)
    _agree(region, index, rng.uniform(-3, 13, size=(600, 2)))


def test_an_empty_region_is_refused():
    with pytest.raises(ValueError, match="empty"):
        RegionDistance(shapely.Polygon(), (0, 0, 1, 1))


def test_the_environment_reports_the_geometric_distance():
    env = gymnasium.make("visplan/LabViewpointRandom-v0")
    region = viewpoint_region("cornell_lab", "doorway", 0.1)
    rng = np.random.default_rng(2)
    try:
        for seed in range(3):
            _, info = env.reset(seed=seed)
            for _ in range(15):
                _, _, term, trunc, info = env.step(rng.uniform([0, -2], [0.6, 2]).astype("f4"))
                x, y, _ = info["true_pose"]
                expected = shapely.distance(region, shapely.Point(x, y))
                assert info["distance"] == pytest.approx(expected, abs=1e-9)
                assert not math.isnan(info["potential"])
                if term or trunc:
                    break
    finally:
        env.close()

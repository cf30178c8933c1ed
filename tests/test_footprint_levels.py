"""visplan.footprint_search: the depth levels built on first use are the eager ones.

The search lays out its levels (depth, box row, columns) at once and builds each level's scaled
model only when a frame first tests it. Oracles written another way, here:

- each level rebuilt eagerly from its depth alone: the model scaled to that depth by the pinhole
  rule written out (every point's pixel centre times ``d0 / d``, floored), its ground-contact
  points the same way from the calibrated model's lowest band, and the pixels within the
  threshold of a model point found by brute force (every box pixel against every point);
- the box row and anchor columns from an independent pinhole projection of the reference point;
- a search whose levels were all built before scoring gives bit-for-bit the scores of a fresh one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, box

from visplan.camera import CameraSpec
from visplan.footprint_search import FootprintSearch
from visplan.recognition import accept_zone
from visplan.target_model import TargetModel

CAM = CameraSpec(320, 240, math.radians(60.0), forward=0.1, mount_height=0.48)
TARGET = TargetModel.cylinder(0.17, 0.56, CAM)
GOAL = box(4.75, -0.3, 5.25, 0.3)
POSE = (2.0, 0.0, 0.0)


def _search(threshold: float = 2.0) -> FootprintSearch:
    zone = accept_zone(GOAL, 0.17, 0.1).buffer(0.5)
    return FootprintSearch(CAM, POSE, TARGET, zone, threshold=threshold, fraction=0.8)


def _eager_level(d: float, threshold: float):
    """(points (x, y) sorted, size, anchor, contact per point, reach pixels) at depth ``d``."""
    e = TARGET.edges
    s = e.distance / d
    w, h = e.size
    size = (max(1, math.ceil(w * s - 1e-9)), max(1, math.ceil(h * s - 1e-9)))
    scaled = {}
    z = TARGET.plane_points()[:, 1]
    low = z <= z.min() + TARGET.contact_band
    for (x, y), c in zip(e.points.tolist(), low.tolist(), strict=True):
        q = (
            min(math.floor((x + 0.5) * s), size[0] - 1),
            min(math.floor((y + 0.5) * s), size[1] - 1),
        )
        scaled[q] = scaled.get(q, False) or c
    pts = sorted(scaled)
    r2 = math.floor(threshold * threshold + 1e-9)
    reach = sorted(
        (u, v)
        for u in range(size[0])
        for v in range(size[1])
        if any((u - a) ** 2 + (v - b) ** 2 <= r2 for a, b in pts)
    )
    return pts, size, (e.anchor[0] * s, e.anchor[1] * s), [scaled[q] for q in pts], reach


def _row_of_reference(d: float) -> float:
    """Independent pinhole: the frame row of the reference point at depth ``d`` (level camera)."""
    f = 0.5 * CAM.width / math.tan(0.5 * CAM.hfov)
    return 0.5 * CAM.height - f * (TARGET.reference_height - CAM.mount_height) / d


@pytest.mark.parametrize("threshold", [1.0, 2.0])
def test_levels_built_on_use_equal_the_eager_oracle(threshold):
    search = _search(threshold)
    assert search.levels.built == 0  # nothing is built until a level is used
    for k, d in enumerate(search.depths):
        lv = search.levels[k]
        pts, size, anchor, contact, reach = _eager_level(float(d), threshold)
        got = sorted(zip(lv.px.tolist(), lv.py.tolist(), strict=True))
        assert got == pts
        assert lv.model.size == size
        assert lv.model.anchor == pytest.approx(anchor, abs=1e-12)
        by_point = dict(
            zip(zip(lv.px.tolist(), lv.py.tolist(), strict=True), lv.contact.tolist(), strict=True)
        )
        assert [by_point[q] for q in pts] == contact
        assert sorted(zip(lv.rx.tolist(), lv.ry.tolist(), strict=True)) == reach
        assert lv.depth == float(d)
        assert lv.top == round(_row_of_reference(float(d)) - anchor[1])
        assert search.levels[k] is lv  # built once
    assert search.levels.built == len(search.levels)
    assert search.levels[-1] is search.levels[len(search.levels) - 1]
    with pytest.raises(IndexError):
        search.levels[len(search.levels)]


def test_crop_holds_every_level_box_over_its_columns():
    search = _search()
    x0, y0, x1, y1 = search.crop
    for k in range(len(search.levels)):
        lv = search.levels[k]
        if lv.tu1 <= lv.tu0:
            continue
        w, h = lv.model.size
        assert y0 <= lv.top and lv.top + h <= y1
        assert x0 <= lv.tu0 and lv.tu1 + w <= x1


def _frame() -> np.ndarray:
    """Edges of a box outline where a target at (5, 0) stands, and clutter beside it."""
    search = _search()
    img = np.zeros((search.crop[3] - search.crop[1], search.crop[2] - search.crop[0]), bool)
    k = len(search.levels) // 2
    lv = search.levels[k]
    j = search.width // 2
    tu = math.ceil(search.c0 + j - lv.model.anchor[0]) - search.crop[0]
    r = lv.top - search.crop[1]
    img[r + lv.py, tu + lv.px] = True
    img[r + 3, :] = True  # a floor line crossing every column
    return img


@pytest.mark.parametrize("stride", [1, 3])
def test_scores_do_not_depend_on_when_levels_are_built(stride):
    edges = _frame()
    fresh = _search()
    forced = _search()
    for k in range(len(forced.levels)):
        forced.levels[k]
    a, b = fresh.score(edges, stride=stride), forced.score(edges, stride=stride)
    for name in ("fraction", "contact", "reverse", "distance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert fresh.matching(a).any()  # the planted outline is found
    if stride > 1:
        assert fresh.levels.built < len(fresh.levels)  # and not every level was built


def test_cells_in_zone_are_the_cells_whose_four_corners_the_zone_covers():
    """The corner test (coordinates against the prepared zone) against shapely's ``covers`` of
    each corner as a Point, one at a time, on a zone whose boundary some corners lie on."""
    search = _search()
    corners = search.cell_corners
    k, w = search.in_zone.shape
    rng = np.random.default_rng(3)
    for _ in range(400):
        i, j = int(rng.integers(k)), int(rng.integers(w))
        want = all(search.zone.covers(Point(*corners[i, j, c])) for c in range(4))
        assert bool(search.in_zone[i, j]) == want
    assert search.in_zone.any() and not search.in_zone.all()
    every = shapely.covers(search.zone, shapely.points(corners.reshape(-1, 2)))
    np.testing.assert_array_equal(search.in_zone, every.reshape(k, w, 4).all(axis=2))
    # Points on the boundary (vertices, edge midpoints) count as covered, as with covers.
    zone = box(0.0, 0.0, 1.0, 1.0)
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.5], [0.5, 0.5], [1.0 + 1e-12, 0.5]])
    got = shapely.intersects_xy(zone, pts[:, 0], pts[:, 1])
    assert got.tolist() == [zone.covers(Point(*p)) for p in pts] == [True] * 4 + [False]

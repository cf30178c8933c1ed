"""visplan.recognition: the footprint search and its decision rule, on synthetic edge images.

Oracles: a pinhole camera and a cylinder outline drawn here with OpenCV (not the search's own
geometry): the edge image of a target standing at a known floor point. Properties checked:

- the target's true floor point lies within the floor area of a matching component (what the
  rule's argument rests on);
- a target whose footprint does not reach the goal is never accepted, wherever it stands in
  view (hypothesis over positions), and a target wholly inside the goal is, from a viewpoint
  inside the recognition range;
- a second fit a step nearer (a side lobe from another horizontal edge) is judged with the
  target's own, so it cannot stand in for a target outside;
- the hypotheses' floor points are the back-projections an independent pinhole gives.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, box

from visplan.camera import CameraSpec
from visplan.errors import VisionError
from visplan.recognition import (
    FootprintSearch,
    Recognizer,
    TargetModel,
    _overlap,
    accept_zone,
    decide,
)

CAM = CameraSpec(320, 240, math.radians(60.0), forward=0.1, mount_height=0.48)
RADIUS, HEIGHT = 0.17, 0.56
TARGET = TargetModel.cylinder(RADIUS, HEIGHT, CAM)
GOAL = box(4.75, -0.3, 5.25, 0.3)  # 0.5 x 0.6 m, ahead of the camera on the x axis
POSE = (2.0, 0.0, 0.0)  # 3 m from the goal's centre
POSE_ERROR = 0.1


def _project(pose, point):
    """Independent pinhole: a level camera ``forward`` ahead of the axle."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    ex, ey = x + CAM.forward * c, y + CAM.forward * s
    dx, dy, dz = point[0] - ex, point[1] - ey, point[2] - CAM.mount_height
    depth = dx * c + dy * s
    right = dx * s - dy * c
    f = 0.5 * CAM.width / math.tan(0.5 * CAM.hfov)
    return 0.5 * CAM.width + f * right / depth, 0.5 * CAM.height - f * dz / depth, depth


def _draw_target(edges: np.ndarray, pose, q) -> None:
    """The outline of an upright cylinder at floor point ``q`` as seen from ``pose``: its two
    sides and its bottom and top edges at its depth (the synthetic model's shape)."""
    _x, _y, th = pose
    right = (math.sin(th), -math.cos(th))
    pts = {}
    for side in (-1, 1):
        for z in (0.0, HEIGHT):
            p = (q[0] + side * RADIUS * right[0], q[1] + side * RADIUS * right[1], z)
            pts[(side, z)] = _project(pose, p)[:2]
    for a, b in [
        ((-1, 0.0), (1, 0.0)),
        ((-1, HEIGHT), (1, HEIGHT)),
        ((-1, 0.0), (-1, HEIGHT)),
        ((1, 0.0), (1, HEIGHT)),
    ]:
        pa = tuple(round(v - 0.5) for v in pts[a])
        pb = tuple(round(v - 0.5) for v in pts[b])
        cv2.line(edges, pa, pb, 1, 1)


def _frame_edges(pose, targets, extra_rows=()):
    img = np.zeros((CAM.height, CAM.width), np.uint8)
    for q in targets:
        _draw_target(img, pose, q)
    for row, c0, c1 in extra_rows:
        img[row, c0:c1] = 1
    return img.astype(bool)


@pytest.fixture(scope="module")
def search():
    acc = accept_zone(GOAL, RADIUS, POSE_ERROR)
    return FootprintSearch(CAM, POSE, TARGET, acc.buffer(0.5), threshold=2.0, fraction=0.8)


@pytest.fixture(scope="module")
def accept():
    return accept_zone(GOAL, RADIUS, POSE_ERROR)


def _sightings(search, accept, pose, targets, extra_rows=()):
    edges = _frame_edges(pose, targets, extra_rows)
    window = np.zeros((search.crop[3] - search.crop[1], search.crop[2] - search.crop[0]), bool)
    x0, y0, x1, y1 = search.crop
    fx0, fy0 = max(0, x0), max(0, y0)
    fx1, fy1 = min(CAM.width, x1), min(CAM.height, y1)
    window[fy0 - y0 : fy1 - y0, fx0 - x0 : fx1 - x0] = edges[fy0:fy1, fx0:fx1]
    return decide(search, search.score(window, stride=1), accept)


def test_hypothesis_floor_points_are_the_pinhole_back_projections(search):
    k = len(search.levels) // 2
    j = search.width // 2
    x, y = search.cell_floor[k, j]
    u, v, depth = _project(POSE, (x, y, TARGET.reference_height))
    assert depth == pytest.approx(search.depths[k], rel=1e-9)
    assert u == pytest.approx(search.c0 + j + 0.5, abs=1e-9)
    # The anchor's row at that depth is where the reference point projects.
    assert search._anchor_row(search.depths[k]) == pytest.approx(v, abs=1e-9)


def test_target_in_the_goal_is_accepted_and_its_true_point_is_in_the_component(search, accept):
    q = (5.0, 0.0)
    found = _sightings(search, accept, POSE, [q])
    assert found and found[0].accepted, found
    best = found[0]
    assert math.dist(best.position, q) <= best.extent
    assert best.fraction >= 0.8 and best.contact >= 0.8


def test_empty_frame_and_a_far_target_give_nothing(search, accept):
    assert _sightings(search, accept, POSE, []) == []
    # Far beyond the zone: its components are outside the grid, or unbounded.
    assert not [s for s in _sightings(search, accept, POSE, [(7.5, 0.0)]) if s.accepted]


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    x=st.floats(min_value=3.6, max_value=6.5),
    y=st.floats(min_value=-0.9, max_value=0.9),
)
def test_a_target_outside_the_goal_is_never_accepted(search, accept, x, y):
    q = (x, y)
    in_goal = GOAL.distance(Point(q)) <= RADIUS
    found = _sightings(search, accept, POSE, [q])
    for s in found:
        if s.accepted:
            assert in_goal, (q, s)
            # The guarantee the rule rests on: the true point is in the accepted floor area.
            assert math.dist(s.position, q) <= s.extent + 1e-9


@pytest.mark.parametrize("q", [(4.92, -0.1), (5.08, 0.1), (5.0, 0.12), (4.95, 0.0)])
def test_a_target_wholly_inside_the_goal_is_recognized(search, accept, q):
    assert GOAL.buffer(-RADIUS).covers(Point(q))
    found = _sightings(search, accept, POSE, [q])
    assert any(s.accepted for s in found), found


def test_a_side_lobe_is_judged_with_the_target(search, accept):
    """Two separate fits along one viewing ray whose model boxes cover mostly the same pixels
    (a target's outline also fits a step nearer when its base edge lands on another horizontal
    edge) are one sighting: a lobe inside the goal cannot stand in for a target outside it."""
    from visplan.recognition import Scores

    k_levels, w = len(search.levels), search.width
    j = w // 2
    inside = [
        k
        for k in range(1, k_levels - 1)
        if accept.buffer(-0.05).covers(Point(search.cell_floor[k, j]))
    ]
    outside = [
        k
        for k in range(1, k_levels - 1)
        if search.in_zone[k, j]
        and not accept.buffer(0.1).covers(Point(search.cell_floor[k, j]))
        and search.cell_floor[k, j][0] > 5.3
    ]
    k_in, k_out = inside[len(inside) // 2], outside[0]

    def scores(cells):
        frac = np.zeros((k_levels, w))
        cont = np.zeros((k_levels, w))
        rev = np.zeros((k_levels, w))
        dist = np.full((k_levels, w), np.nan)
        for k in cells:
            frac[k, j] = cont[k, j] = rev[k, j] = 1.0
            dist[k, j] = 0.5
        return Scores(frac, cont, rev, dist)

    alone = decide(search, scores([k_in]), accept)
    assert len(alone) == 1 and alone[0].accepted  # the lobe alone would pass
    assert _overlap(search.box(k_in, j), search.box(k_out, j)) >= 0.5
    both = decide(search, scores([k_in, k_out]), accept)
    assert len(both) == 1 and both[0].components == 2 and not both[0].accepted
    assert _overlap((0, 0, 10, 10), (5, 5, 15, 15)) == pytest.approx(0.25)
    assert _overlap((0, 0, 10, 10), (20, 20, 30, 30)) == 0.0


def test_two_targets_one_inside_one_behind(search, accept):
    found = _sightings(search, accept, POSE, [(5.0, 0.0), (5.9, 0.35)])
    accepted = [s for s in found if s.accepted]
    assert len(accepted) == 1 and math.dist(accepted[0].position, (5.0, 0.0)) < 0.2


def test_recognizer_needs_consecutive_frames(search, accept):
    rec = Recognizer(search, accept, confirm=2)
    frame_with = np.zeros((CAM.height, CAM.width, 3), np.uint8)
    edges = _frame_edges(POSE, [(5.0, 0.0)])
    frame_with[edges] = 255  # white outline on black: Canny finds it again
    empty = np.zeros_like(frame_with)
    assert rec.update(frame_with) is None  # one frame: not yet
    assert rec.update(empty) is None  # the streak breaks
    assert rec.update(frame_with) is None
    got = rec.update(frame_with)
    assert got is not None and got.accepted
    with pytest.raises(VisionError):
        Recognizer(search, accept, confirm=0)


def test_matching_extent_grows_with_distance_and_bounds_the_depth_spread(search, accept):
    near = [TARGET.matching_extent(d, CAM, threshold=2.0, fraction=0.8)[1] for d in (2, 3, 4)]
    assert near[0] < near[1] < near[2]
    s = _sightings(search, accept, POSE, [(5.0, 0.0)])[0]
    lo, hi = s.depth_range
    d = 5.0 - POSE[0] - CAM.forward  # the target's true depth
    # On the target's own outline the fitting depths stay within the predicted extent around
    # the true depth (plus a level either way), and the best cell is near the truth.
    n, f = TARGET.matching_extent(d, CAM, threshold=2.0, fraction=0.8)
    step = d * d * search._dinv
    assert d - lo <= n + 2 * step and hi - d <= f + 2 * step
    # The synthetic model's outline sits on whole pixels, about 1 px short of the cylinder's
    # 38.8 px at its 4 m: its best depth is a few per cent short.
    assert abs(s.depth - d) <= 0.04 * d


def test_bad_settings_and_zones():
    acc = accept_zone(GOAL, RADIUS, POSE_ERROR)
    with pytest.raises(VisionError, match="fractions"):
        FootprintSearch(CAM, POSE, TARGET, acc, fraction=1.5)
    with pytest.raises(VisionError, match="threshold"):
        FootprintSearch(CAM, POSE, TARGET, acc, threshold=-1)
    with pytest.raises(VisionError, match="empty"):
        FootprintSearch(CAM, POSE, TARGET, shapely.Polygon())
    with pytest.raises(VisionError, match="in front of the camera"):
        FootprintSearch(CAM, POSE, TARGET, box(0, -1, 1.9, 1))
    with pytest.raises(VisionError, match="depth levels"):
        FootprintSearch(CAM, POSE, TARGET, box(2.3, -5, 30, 5))
    with pytest.raises(VisionError, match="positive"):
        TargetModel(TARGET.edges, -1.0, CAM.focal, 0.48, 0.17, 0.56)


def test_accept_zone_is_the_goal_grown_by_the_footprint_less_the_pose_error():
    acc = accept_zone(GOAL, 0.17, 0.1)
    grown = GOAL.buffer(0.17)
    # Every accepted point's footprint reaches the goal, and keeps the pose error to spare.
    pts = shapely.points(np.random.default_rng(0).uniform((4.3, -0.8), (5.7, 0.8), (4000, 2)))
    inside = shapely.covers(acc, pts)
    assert inside.any()
    assert (shapely.distance(GOAL, pts[inside]) <= 0.17 + 1e-9).all()
    assert (shapely.distance(grown.exterior, pts[inside]) >= 0.1 - 1e-3).all()

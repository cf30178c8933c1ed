"""The vision loop's matcher (visplan.vision, paper 6.4).

Oracles:

- a brute-force partial Hausdorff distance: for every translation, the numpy distances from
  every translated model point to every image edge point, sorted, the K-th value (and, for the
  reverse check, from every image edge point in the box to every model point); no distance
  transform, no correlation;
- synthetic scenes drawn here with OpenCV primitives (a LILY-like "T": a yellow base, a red mast
  and a red disc) at known positions and sizes, with noise and clutter; other shapes (a person,
  a box) that must not match (paper 6.5);
- hand-made cases (an L of five points, a pinhole formula for bearings);
- the simulator: the camera's pinhole projection of LILY's centre (sim.sensors.Camera.project,
  plain arithmetic) against where the matcher finds her in rendered frames.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import visplan
from visplan.errors import VisionError, VisplanError
from visplan.testing import draw_lily, draw_person
from visplan.vision import (
    Detection,
    EdgeModel,
    Match,
    bearing_of,
    build_model,
    crop_to_expected,
    expected_box,
    find_matches,
    foreground_mask,
    group_matches,
    intensity_edges,
    locate,
    scale_model,
)

# -- the brute-force oracle --------------------------------------------------------------------


def brute_force(edges, points, size, fraction, threshold, reverse_fraction=None):
    """{(u, v): (h_K, fraction within, reverse)} over the translations keeping the box inside.

    ``fraction`` must be dyadic (0.5, 0.75, ...) so that ``K = ceil(fraction * N)`` is exact.
    """
    img = np.argwhere(edges)[:, ::-1].astype(float)  # (x, y) of every edge pixel
    pts = np.asarray(points, dtype=float)
    n = len(pts)
    k = math.ceil(fraction * n)
    w, h = size
    H, W = edges.shape
    out = {}
    if len(img) == 0:
        return out
    for v in range(H - h + 1):
        for u in range(W - w + 1):
            moved = pts + np.array([u, v])
            d = np.sqrt(((moved[:, None, :] - img[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
            hk = np.sort(d)[k - 1]
            if hk > threshold:
                continue
            rev = None
            if reverse_fraction is not None:
                inside = img[
                    (img[:, 0] >= u) & (img[:, 0] < u + w) & (img[:, 1] >= v) & (img[:, 1] < v + h)
                ]
                if len(inside):
                    dr = np.sqrt(((inside[:, None, :] - moved[None, :, :]) ** 2).sum(axis=2))
                    rev = float(np.mean(dr.min(axis=1) <= threshold))
                else:
                    rev = 1.0
                if rev < reverse_fraction:
                    continue
            out[(u, v)] = (float(hk), float(np.mean(d <= threshold)), rev)
    return out


def _random_case(seed):
    rng = np.random.default_rng(seed)
    H, W = rng.integers(18, 30), rng.integers(18, 30)
    w, h = rng.integers(3, 8), rng.integers(3, 8)
    n = int(rng.integers(4, min(16, w * h) + 1))
    flat = rng.choice(w * h, size=n, replace=False)
    pts = np.column_stack([flat % w, flat // w])
    # Make the box tight, as build_model does (EdgeModel accepts loose boxes too).
    edges = rng.random((H, W)) < rng.uniform(0.03, 0.25)
    # Plant the model somewhere, with a few points knocked out, so that there are matches.
    u0, v0 = rng.integers(0, W - w + 1), rng.integers(0, H - h + 1)
    keep = rng.random(n) < 0.85
    edges[pts[keep, 1] + v0, pts[keep, 0] + u0] = True
    return edges, EdgeModel(pts, 4.0, (int(w), int(h)), (w / 2, h / 2))


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize(
    ("fraction", "threshold"), [(1.0, 0.0), (0.75, 1.0), (0.5, 1.5), (0.875, 2.0), (0.625, 3.0)]
)
def test_matches_are_exactly_the_brute_force_partial_hausdorff_set(seed, fraction, threshold):
    edges, model = _random_case(seed)
    got = {
        (m.u, m.v): m for m in find_matches(edges, model, fraction=fraction, threshold=threshold)
    }
    want = brute_force(edges, model.points, model.size, fraction, threshold)
    assert set(got) == set(want)
    for t, (hk, frac, _) in want.items():
        assert got[t].distance == pytest.approx(hk, abs=1e-5)
        assert got[t].fraction == pytest.approx(frac)
        u, v = t
        assert got[t].box == (u, v, u + model.size[0], v + model.size[1])


@pytest.mark.parametrize("seed", range(3))
def test_a_large_sparse_model_matches_the_brute_force_set(seed):
    """A 40 x 36 model (OpenCV may correlate large templates by FFT, in floating point)."""
    rng = np.random.default_rng(300 + seed)
    w, h = 40, 36
    flat = rng.choice(w * h, size=60, replace=False)
    pts = np.column_stack([flat % w, flat // w])
    model = EdgeModel(pts, 4.0, (w, h), (w / 2, h / 2))
    edges = rng.random((64, 80)) < 0.08
    for u0, v0 in ((5, 7), (31, 20)):
        keep = rng.random(len(pts)) < 0.8
        edges[pts[keep, 1] + v0, pts[keep, 0] + u0] = True
    got = {(m.u, m.v): m.distance for m in find_matches(edges, model, fraction=0.75, threshold=1.0)}
    want = brute_force(edges, model.points, model.size, 0.75, 1.0)
    assert set(got) == set(want) and len(want) >= 1
    for t, (hk, _, _) in want.items():
        assert got[t] == pytest.approx(hk, abs=1e-5)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("reverse_fraction", [0.25, 0.5])
def test_reverse_check_is_exactly_the_brute_force_set(seed, reverse_fraction):
    edges, model = _random_case(100 + seed)
    got = {
        (m.u, m.v): m
        for m in find_matches(
            edges, model, fraction=0.5, threshold=1.5, reverse_fraction=reverse_fraction
        )
    }
    want = brute_force(edges, model.points, model.size, 0.5, 1.5, reverse_fraction)
    assert set(got) == set(want)
    for t, (_, _, rev) in want.items():
        assert got[t].reverse == pytest.approx(rev)


@pytest.mark.parametrize("seed", range(6))
def test_roi_is_matching_in_the_cropped_image(seed):
    edges, model = _random_case(200 + seed)
    H, W = edges.shape
    roi = (3, 2, W - 1, H - 4)
    got = {(m.u, m.v) for m in find_matches(edges, model, fraction=0.5, threshold=1.5, roi=roi)}
    sub = edges[roi[1] : roi[3], roi[0] : roi[2]]
    want = {
        (u + roi[0], v + roi[1]) for u, v in brute_force(sub, model.points, model.size, 0.5, 1.5)
    }
    assert got == want


def test_k_is_the_ceiling_of_fraction_times_n_by_hand():
    # Ten points in a row; the image has the first eight of them: 80 % fit exactly.
    pts = np.column_stack([np.arange(10), np.zeros(10, int)])
    model = EdgeModel(pts, 4.0, (10, 1), (5.0, 0.5))
    edges = np.zeros((1, 10), bool)
    edges[0, :8] = True
    (m,) = find_matches(edges, model, fraction=0.8, threshold=0.0)
    assert (m.u, m.v, m.fraction, m.distance) == (0, 0, 0.8, 0.0)
    assert find_matches(edges, model, fraction=0.81, threshold=0.0) == []
    # The 9th-ranked distance is 1 (point 8), the 10th is 2 (point 9).
    assert find_matches(edges, model, fraction=0.9, threshold=0.99) == []
    assert find_matches(edges, model, fraction=0.9, threshold=1.0)[0].distance == 1.0
    assert find_matches(edges, model, fraction=1.0, threshold=2.0)[0].distance == 2.0


def test_an_l_found_at_its_place_by_hand():
    model = EdgeModel(np.array([[0, 0], [1, 0], [2, 0], [0, 1], [0, 2]]), 4.0, (3, 3), (1.0, 1.0))
    edges = np.zeros((12, 14), np.uint8)
    edges[7, 9:12] = 255
    edges[8:10, 9] = 255
    (m,) = find_matches(edges, model, fraction=1.0, threshold=0.0)
    assert (m.u, m.v, m.box, m.centre) == (9, 7, (9, 7, 12, 10), (10.0, 8.0))
    assert find_matches(np.zeros((12, 14), bool), model) == []


# -- synthetic scenes: a T like LILY's silhouette ------------------------------------------------

GREY = (120, 120, 118)


def draw_box(img, ref, scale=1.0):
    cx, cy = ref
    s = scale
    cv2.rectangle(
        img,
        (round(cx - 15 * s), round(cy - 20 * s)),
        (round(cx + 15 * s), round(cy + 20 * s)),
        (150, 90, 40),
        -1,
    )


def scene(rng, shapes, size=(240, 320), clutter=12, noise=6.0):
    """A grey image with random clutter (lines, rectangles, circles) and noise, and ``shapes``
    ``[(draw, ref, scale)]`` painted on top."""
    img = np.empty((*size, 3), np.uint8)
    img[:] = GREY
    H, W = size
    for _ in range(clutter):
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        kind = rng.integers(3)
        a = (int(rng.integers(0, W)), int(rng.integers(0, H)))
        b = (int(rng.integers(0, W)), int(rng.integers(0, H)))
        if kind == 0:
            cv2.line(img, a, b, colour, int(rng.integers(1, 4)))
        elif kind == 1:
            cv2.rectangle(
                img,
                a,
                (a[0] + int(rng.integers(5, 60)), a[1] + int(rng.integers(5, 60))),
                colour,
                -1,
            )
        else:
            cv2.circle(img, a, int(rng.integers(3, 25)), colour, -1)
    for draw, ref, scale in shapes:
        draw(img, ref, scale)
    noisy = img.astype(float) + rng.normal(0.0, noise, img.shape)
    return np.clip(noisy, 0, 255).astype(np.uint8)


REF = (60, 50)  # where LILY's mast meets her base in the model image [px]
#: A model drawn here is exact, so LILY fits at a fraction of 1.0 even with noise; the random
#: clutter (ragged Canny edges along noisy thick lines) fits up to about 0.82 (measured over
#: 40 other seeds), so the synthetic scenes use 0.9 rather than the paper-like default 0.8.
FRACTION = 0.9


@pytest.fixture(scope="module")
def lily_model():
    img = np.empty((100, 120, 3), np.uint8)
    img[:] = GREY
    draw_lily(img, REF)
    return build_model(img, 4.0, crop=(30, 20, 90, 80), anchor=(REF[0] + 0.5, REF[1] + 0.5))


def test_the_model_is_the_canny_outline_of_the_t(lily_model):
    w, h = lily_model.size
    assert 30 <= w <= 33 and 38 <= h <= 42  # the disc is 30 px wide, the whole T 40 px tall
    assert 120 <= lily_model.n_points <= 400
    # Unaltered Canny edges: the points are exactly the edge pixels of the image.
    img = np.empty((100, 120, 3), np.uint8)
    img[:] = GREY
    draw_lily(img, REF)
    ys, xs = np.nonzero(intensity_edges(img))
    want = sorted(zip((xs - xs.min()).tolist(), (ys - ys.min()).tolist(), strict=True))
    assert sorted(map(tuple, lily_model.points.tolist())) == want
    assert not lily_model.points.flags.writeable


@pytest.mark.parametrize("seed", range(6))
def test_lily_found_where_she_was_drawn_amid_clutter(seed, lily_model):
    rng = np.random.default_rng(seed)
    ref = (int(rng.integers(40, 280)), int(rng.integers(40, 200)))
    img = scene(rng, [(draw_lily, ref, 1.0)])
    dets = locate(img, lily_model, fraction=FRACTION)
    assert dets, "LILY not found"
    cx, cy = dets[0].centre
    assert abs(cx - (ref[0] + 0.5)) <= 1.0 and abs(cy - (ref[1] + 0.5)) <= 1.0
    # No false match: every other detection overlaps her.
    for d in dets[1:]:
        assert abs(d.centre[0] - cx) < 20 and abs(d.centre[1] - cy) < 25


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("draw", [draw_person, draw_box], ids=["person", "box"])
def test_other_shapes_are_not_matched(seed, draw, lily_model):
    rng = np.random.default_rng(50 + seed)
    ref = (int(rng.integers(60, 260)), int(rng.integers(90, 200)))
    img = scene(rng, [(draw, ref, 1.0)])
    assert locate(img, lily_model, fraction=FRACTION) == []


def test_the_empty_image_gives_no_match(lily_model):
    blank = np.empty((240, 320, 3), np.uint8)
    blank[:] = GREY
    assert not intensity_edges(blank).any()
    assert locate(blank, lily_model) == []
    noise_only = scene(np.random.default_rng(7), [], clutter=0)
    assert locate(noise_only, lily_model) == []


def test_lily_beside_a_person_is_found_and_the_person_is_not(lily_model):
    rng = np.random.default_rng(3)
    img = scene(rng, [(draw_person, (80, 150), 1.0), (draw_lily, (220, 120), 1.0)])
    dets = locate(img, lily_model, fraction=FRACTION)
    assert len(dets) == 1
    assert dets[0].centre == pytest.approx((220.5, 120.5), abs=1.0)


def test_the_reverse_check_rejects_a_patch_of_dense_clutter_but_keeps_lily(lily_model):
    rng = np.random.default_rng(5)
    img = scene(rng, [(draw_lily, (240, 120), 1.0)], clutter=0)
    edges = intensity_edges(img)
    edges[40:200, 20:150] |= rng.random((160, 130)) < 0.5  # every model fits in here
    forward = group_matches(find_matches(edges, lily_model))
    assert len(forward) >= 2
    assert any(abs(d.centre[0] - 240.5) <= 1 for d in forward)
    both = group_matches(find_matches(edges, lily_model, reverse_fraction=0.6))
    assert len(both) == 1
    assert both[0].centre == pytest.approx((240.5, 120.5), abs=1.0)
    assert both[0].best.reverse >= 0.6


def test_crop_to_the_expected_box_keeps_frame_coordinates(lily_model):
    rng = np.random.default_rng(11)
    img = scene(rng, [(draw_lily, (200, 100), 1.0), (draw_lily, (80, 160), 1.0)])
    both = locate(img, lily_model, fraction=FRACTION)
    assert len(both) == 2
    only = locate(img, lily_model, fraction=FRACTION, expected=(150, 40, 260, 150))
    assert len(only) == 1
    assert only[0].centre == pytest.approx((200.5, 100.5), abs=1.0)
    assert expected_box([(160, 50), (250, 140), (200, 90)], margin=10) == (150, 40, 260, 150)
    crop, offset = crop_to_expected(img, (150, 40, 260, 150))
    assert offset == (150, 40) and crop.shape == (110, 110, 3)
    assert np.shares_memory(crop, img)


# -- scaling -----------------------------------------------------------------------------------


def test_a_model_at_4_m_scaled_to_2_m_matches_lily_drawn_twice_as_large(lily_model):
    rng = np.random.default_rng(21)
    ref = (150, 110)
    img = scene(rng, [(draw_lily, ref, 2.0)], clutter=8)
    near = scale_model(lily_model, 2.0)
    assert near.distance == 2.0
    assert near.size[0] == pytest.approx(2 * lily_model.size[0], abs=1)
    dets = locate(img, near)
    assert dets
    assert dets[0].centre == pytest.approx((ref[0] + 0.5, ref[1] + 0.5), abs=2.0)
    assert locate(img, lily_model) == []  # the unscaled model does not fit her at 2 m
    far = scale_model(lily_model, 8.0)
    assert locate(img, far) == [] or all(abs(d.centre[0] - ref[0]) < 40 for d in locate(img, far))


def test_scale_model_by_hand_and_round_trip():
    m = EdgeModel(np.array([[0, 0], [1, 0], [5, 3]]), 4.0, (6, 4), (3.0, 2.0))
    same = scale_model(m, 4.0)
    assert same.points.tolist() == m.points.tolist() and same.size == m.size
    half = scale_model(m, 8.0)  # pixel centres 0.5, 1.5, 5.5 -> 0.25, 0.75, 2.75
    assert half.points.tolist() == [[0, 0], [2, 1]]  # two points merge
    assert half.size == (3, 2) and half.anchor == (1.5, 1.0)
    twice = scale_model(m, 2.0)  # centres 1, 3, 11 -> pixels 1, 3, 11
    assert twice.points.tolist() == [[1, 1], [3, 1], [11, 7]]
    assert twice.size == (12, 8)


# -- bearings and grouping ---------------------------------------------------------------------


@pytest.mark.parametrize("deg", [-25.0, -7.5, 0.0, 3.0, 29.0])
def test_bearing_of_inverts_the_pinhole_formula(deg):
    W, hfov = 320, math.radians(60.0)
    f = 160.0 / math.tan(math.radians(30.0))
    b = math.radians(deg)
    u = 160.0 - f * math.tan(b)  # a point b to the left of the axis (x right in the image)
    assert bearing_of(u, W, hfov) == pytest.approx(b, abs=1e-12)
    # With the camera 0.11 m ahead of the axle: the robot's turn to face a point (X, Y).
    X, Y = 3.0 * math.cos(b) + 0.4, 3.0 * math.sin(b)
    seen = math.atan2(Y, X - 0.11)
    u2 = 160.0 - f * math.tan(seen)
    turn = bearing_of(u2, W, hfov, offset=0.11, distance=math.hypot(X - 0.11, Y))
    assert turn == pytest.approx(math.atan2(Y, X), abs=1e-12)


def test_group_matches_by_hand():
    def m(u, v, fr, d=1.0):
        return Match(u, v, fr, d, None, (u, v, u + 4, v + 4), (u + 2.0, v + 2.0))

    ms = [m(10, 10, 0.9), m(11, 11, 0.95), m(12, 11, 0.95, 0.5), m(14, 11, 0.99), m(0, 0, 0.8)]
    dets = group_matches(ms)
    assert [(d.best.u, d.best.v) for d in dets] == [(14, 11), (12, 11), (0, 0)]
    assert [d.n_translations for d in dets] == [1, 3, 1]
    assert dets[1].extent == (10, 10, 13, 12)
    assert dets[1].centre == (14.0, 13.0) and isinstance(dets[1], Detection)
    assert group_matches([]) == []


# -- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "image",
    [
        np.zeros((10, 10), np.float32),
        np.zeros((10, 10, 4), np.uint8),
        np.zeros(10, np.uint8),
        np.zeros((0, 5), np.uint8),
        [[0, 1], [2, 3]],
    ],
    ids=["float", "rgba", "1d", "empty", "list"],
)
def test_bad_images_raise_vision_error(image):
    with pytest.raises(VisionError, match="intensity_edges: image"):
        intensity_edges(image)
    with pytest.raises(VisionError, match="build_model: image"):
        build_model(image, 4.0)


def test_bad_arguments_raise_vision_error(lily_model):
    edges = np.zeros((20, 20), bool)
    for kwargs, match in [
        ({"fraction": 0.0}, "fraction"),
        ({"fraction": 1.5}, "fraction"),
        ({"threshold": -1.0}, "threshold"),
        ({"threshold": math.nan}, "threshold"),
        ({"reverse_fraction": 2.0}, "reverse_fraction"),
        ({"roi": (30, 30, 40, 40)}, "outside"),
        ({"roi": (5, 5, 5, 9)}, "empty"),
    ]:
        with pytest.raises(VisionError, match=match):
            find_matches(edges, lily_model, **kwargs)
    with pytest.raises(VisionError, match="edge map"):
        find_matches(np.zeros((20, 20, 3), np.uint8), lily_model)
    with pytest.raises(VisionError, match="bool or integer"):
        find_matches(np.zeros((20, 20)), lily_model)
    with pytest.raises(VisionError, match="EdgeModel"):
        find_matches(edges, "lily")
    with pytest.raises(VisionError, match="low"):
        intensity_edges(np.zeros((5, 5), np.uint8), low=200, high=100)
    blank = np.zeros((30, 30), np.uint8)
    with pytest.raises(VisionError, match="0 edge points"):
        build_model(blank, 4.0)
    with pytest.raises(VisionError, match="distance"):
        build_model(blank, 0.0)
    with pytest.raises(VisionError, match="distance"):
        scale_model(lily_model, -2.0)
    with pytest.raises(VisionError, match="outside"):
        crop_to_expected(blank, (40, 40, 50, 50))
    with pytest.raises(VisionError, match="leave"):
        EdgeModel(np.array([[0, 0], [5, 0]]), 4.0, (3, 3), (1.0, 1.0))
    with pytest.raises(VisionError, match="shape"):
        foreground_mask(blank, np.zeros((3, 3), np.uint8))
    with pytest.raises(VisionError, match="behind the camera"):
        expected_box([(1.0, 2.0), (math.nan, math.nan)])
    with pytest.raises(VisionError, match="pairs"):
        expected_box([])
    with pytest.raises(VisionError, match="hfov"):
        bearing_of(10.0, 320, math.pi)
    with pytest.raises(VisionError, match="distance"):
        bearing_of(10.0, 320, 1.0, offset=0.1)
    err = VisionError("x")
    assert isinstance(err, ValueError) and isinstance(err, VisplanError)


def test_public_names_are_exported():
    for name in (
        "EdgeModel",
        "build_model",
        "scale_model",
        "find_matches",
        "locate",
        "VisionError",
    ):
        assert hasattr(visplan, name)


# -- the simulator ------------------------------------------------------------------------------

Z_REF = 0.28  # [m] LILY's reference point: on her axis, half her height up


@pytest.fixture(scope="module")
def sim_model():
    """LILY's model from a frame taken 4 m from TOMMY's camera in open floor, masked by the
    difference from the same view without her (the room behind her is not part of her)."""
    from sim.robots import LILY, TOMMY
    from sim.world import World

    lab = visplan.load_scene("cornell_lab")
    forward = TOMMY.camera.forward
    tommy_pose = (4.0, 6.3, 0.0)
    with World(lab) as w:
        tommy = w.add_robot(TOMMY, tommy_pose)
        w.step(5)
        background = tommy.camera.capture()
        lily_at = (tommy_pose[0] + forward + 4.0, tommy_pose[1], math.pi)
        w.add_robot(LILY, lily_at)
        w.step(5)
        image = tommy.camera.capture()
        anchor = tommy.camera.project((lily_at[0], lily_at[1], Z_REF))
    model = build_model(image, 4.0, mask=foreground_mask(image, background), anchor=anchor)
    return lab, model


def _doorway_frame(lab, distance, heading, occupant):
    from sim.people import walk
    from sim.robots import LILY, TOMMY
    from sim.world import World

    centre = lab.region("doorway").centroid
    forward = TOMMY.camera.forward
    with World(lab) as w:
        tommy = w.add_robot(TOMMY, (centre.x - distance - forward, centre.y, heading))
        if occupant == "lily":
            w.add_robot(LILY, (centre.x, centre.y, math.pi))
        elif occupant == "person":
            w.add_person(walk([(centre.x, centre.y)]))
        w.step(5)
        frame = tommy.camera.capture()
        expected = tommy.camera.project((centre.x, centre.y, Z_REF))
        pose = tommy.true_pose()
        box = [
            tommy.camera.project((x, y, z))
            for x, y in lab.region("doorway").exterior.coords
            for z in (0.0, 0.6)
        ]
    return frame, expected, pose, box


@pytest.mark.parametrize(("distance", "heading"), [(2.5, 0.0), (2.5, 0.15), (4.0, -0.1)])
def test_sim_lily_found_in_the_doorway_where_the_camera_projects_her(sim_model, distance, heading):
    lab, model = sim_model
    assert 20 <= model.size[0] <= 40 and model.n_points > 100
    frame, (eu, ev), pose, corners = _doorway_frame(lab, distance, heading, "lily")
    scaled = scale_model(model, distance)
    expected = expected_box(corners, margin=max(scaled.size))
    dets = locate(frame, scaled, expected=expected)
    assert len(dets) == 1
    u, v = dets[0].centre
    assert abs(u - eu) <= 2.0 and abs(v - ev) <= 2.0
    # The rotational correction that centres her points TOMMY's camera at the doorway.
    from sim.robots import TOMMY

    turn = bearing_of(u, TOMMY.camera.width, TOMMY.camera.hfov)
    centre = lab.region("doorway").centroid
    cam_x = pose[0] + TOMMY.camera.forward * math.cos(pose[2])
    cam_y = pose[1] + TOMMY.camera.forward * math.sin(pose[2])
    true_turn = math.atan2(centre.y - cam_y, centre.x - cam_x) - pose[2]
    assert turn == pytest.approx(true_turn, abs=math.radians(0.5))


@pytest.mark.parametrize("occupant", ["person", None])
@pytest.mark.parametrize("distance", [2.5, 4.0])
def test_sim_no_false_match_with_a_person_or_nobody_in_the_doorway(sim_model, occupant, distance):
    lab, model = sim_model
    frame, _, _, _ = _doorway_frame(lab, distance, 0.0, occupant)
    assert locate(frame, scale_model(model, distance)) == []


def test_foreground_mask_by_hand():
    background = np.full((20, 30, 3), 100, np.uint8)
    image = background.copy()
    image[5:10, 12:15] = (100, 100, 140)  # a changed patch
    image[0, 0] = (105, 95, 100)  # a change within tolerance
    mask = foreground_mask(image, background, tolerance=12, grow=2)
    want = np.zeros((20, 30), bool)
    want[3:12, 10:17] = True
    assert np.array_equal(mask, want)
    patch = np.zeros((20, 30), bool)
    patch[5:10, 12:15] = True
    assert np.array_equal(foreground_mask(image, background, grow=0), patch)


@pytest.mark.parametrize("seed", range(4))
def test_matches_move_with_the_image(seed):
    """Translation equivariance: shifting the edge image shifts every match by the same."""
    edges, model = _random_case(400 + seed)
    dx, dy = 3, 2
    moved = np.zeros((edges.shape[0] + dy, edges.shape[1] + dx), bool)
    moved[dy:, dx:] = edges
    a = {
        (m.u + dx, m.v + dy, m.fraction, m.distance)
        for m in find_matches(edges, model, fraction=0.5)
    }
    b = {(m.u, m.v, m.fraction, m.distance) for m in find_matches(moved, model, fraction=0.5)}
    # Translations whose box lies in the shifted copy see the same edges; the others (the box
    # partly over the empty margin) are extra.
    assert {(u, v, f, d) for u, v, f, d in b if u >= dx and v >= dy} == a

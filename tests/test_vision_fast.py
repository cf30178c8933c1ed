"""The fast matcher of visplan.vision against the exact distance transform path (paper 6.4).

The matcher counts model points within the threshold with a dilation by the exact pixel disc
and a coarse-to-fine bound over blocks of translations, and finds h_K by nested dilations; the
oracle (tests/oracles_vision.py) takes the whole exact distance transform, thresholds it, adds
one shifted copy per model point at every translation and sorts the distances. Same matches
means, hypothesis by hypothesis: the same translations, the same counts, the same h_K (the
float32 value the distance transform gives) and the same reverse fraction, on the benchmark's
kind of frame (LILY amid clutter, scaled as from 4, 2.5 and 1.5 m), on the tests' frames, and on
random edge maps sparse and dense (where the matcher falls back to one full correlation).
"""

from __future__ import annotations

import math

import hausdorff_adapters
import numpy as np
import pytest
from oracles_vision import exact_matches, lily_frame, lily_model_image, squared_distances

from visplan import hausdorff_search, vision
from visplan.vision import (
    EdgeModel,
    Match,
    build_model,
    crop_to_expected,
    find_matches,
    group_matches,
    intensity_edges,
    locate,
    scale_model,
)


@pytest.fixture(scope="module")
def base_model() -> EdgeModel:
    return build_model(lily_model_image(), 4.0, crop=(30, 20, 90, 80), anchor=(60.5, 50.5))


def assert_same(got: list[Match], want: dict, model: EdgeModel) -> None:
    """The matcher's matches are the oracle's, hypothesis by hypothesis."""
    have = {(m.u, m.v): m for m in got}
    assert len(have) == len(got)
    assert set(have) == set(want)
    w, h = model.size
    for (u, v), (count, hk, rev) in want.items():
        m = have[(u, v)]
        assert m.fraction == count / model.n_points, (u, v)
        assert m.distance == hk, (u, v)  # exactly the distance transform's float32 value
        assert m.reverse == rev, (u, v)
        assert m.box == (u, v, u + w, v + h)


# -- the thresholded map -----------------------------------------------------------------------


@pytest.mark.parametrize("threshold", [0.0, 0.5, 1.0, 1.2, 1.5, 2.0, 2.3, 2.9, 3.0, 3.5, 4.5])
def test_the_disc_dilation_is_the_thresholded_distance_transform(threshold):
    rng = np.random.default_rng(int(threshold * 10))
    for density in (0.002, 0.02, 0.1):
        edges = rng.random((60, 80)) < density
        edges[0, 5] = edges[59, 79] = True  # edges on the border too
        want = squared_distances(edges) <= math.floor(threshold * threshold + 1e-9)
        got = hausdorff_search._within(edges, threshold) != 0
        assert np.array_equal(got, want)


# -- whole frames: the benchmark's kind and the tests' kind --------------------------------------


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("distance", [4.0, 2.5, 1.5])
@pytest.mark.parametrize(
    ("fraction", "threshold", "reverse_fraction"),
    [(0.8, 2.0, None), (0.9, 2.0, None), (0.6, 1.5, None), (0.7, 3.0, None), (0.8, 2.0, 0.5)],
)
def test_lily_frames_give_the_exact_path_matches(
    seed, distance, fraction, threshold, reverse_fraction, base_model
):
    model = scale_model(base_model, distance)
    img, _ = lily_frame(seed, 4.0 / distance, person=seed % 2 == 1)
    edges = intensity_edges(img)
    got = find_matches(
        edges, model, fraction=fraction, threshold=threshold, reverse_fraction=reverse_fraction
    )
    want = exact_matches(edges, model.points, model.size, fraction, threshold, reverse_fraction)
    if fraction <= 0.8 and reverse_fraction is None:
        assert want, "LILY is in the frame: the oracle must find her"
    assert_same(got, want, model)


@pytest.mark.parametrize("seed", range(3))
def test_a_threshold_with_many_lengths_takes_the_distance_transform_and_agrees(seed, base_model):
    """From sqrt(13) = 3.61 px on there are more than 8 squared lengths: h_K by a distance
    transform."""
    model = scale_model(base_model, 2.5)
    img, _ = lily_frame(50 + seed, 1.6)
    edges = intensity_edges(img)
    for threshold in (3.7, 4.0):
        assert len(hausdorff_search._squared_levels(hausdorff_search._limit(threshold))) > 8
        got = find_matches(edges, model, fraction=0.8, threshold=threshold)
        want = exact_matches(edges, model.points, model.size, 0.8, threshold)
        assert want
        assert_same(got, want, model)


# -- random edge maps, every path of the search ------------------------------------------------


def random_case(seed: int) -> tuple[np.ndarray, EdgeModel]:
    rng = np.random.default_rng(1000 + seed)
    H, W = int(rng.integers(20, 90)), int(rng.integers(20, 90))
    w, h = int(rng.integers(2, min(W, 40))), int(rng.integers(2, min(H, 40)))
    n = int(rng.integers(3, min(120, w * h) + 1))
    flat = rng.choice(w * h, size=n, replace=False)
    pts = np.column_stack([flat % w, flat // w])
    edges = rng.random((H, W)) < rng.choice([0.01, 0.05, 0.15, 0.4])
    for _ in range(int(rng.integers(1, 4))):  # plant the model, a few points knocked out
        u0, v0 = int(rng.integers(0, W - w + 1)), int(rng.integers(0, H - h + 1))
        keep = rng.random(n) < 0.85
        edges[pts[keep, 1] + v0, pts[keep, 0] + u0] = True
    return edges, EdgeModel(pts, 4.0, (w, h), (w / 2, h / 2))


@pytest.fixture
def correlate_calls(monkeypatch):
    """A list that gets one entry per full correlation the matcher runs (a spy on
    ``hausdorff_search._correlate``, which still computes)."""
    calls = []
    real = hausdorff_search._correlate

    def spy(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(hausdorff_search, "_correlate", spy)
    return calls


@pytest.mark.parametrize("seed", range(16))
@pytest.mark.parametrize("top", [1, 2, 4, 8, 16])
@pytest.mark.parametrize("budget", [0.0, 4.0, math.inf])
def test_random_maps_give_the_exact_path_matches_on_every_path(
    seed, top, budget, monkeypatch, correlate_calls
):
    """``top=1`` or a zero gather budget: one full correlation; an infinite budget: the pyramid
    all the way down; the default: whichever is cheaper."""
    monkeypatch.setattr(hausdorff_search, "_TOP", top)
    monkeypatch.setattr(hausdorff_search, "_GATHER_BUDGET", budget)
    calls = correlate_calls
    edges, model = random_case(seed)
    rng = np.random.default_rng(seed)
    fraction = float(rng.choice([0.5, 0.7, 0.8, 1.0]))
    threshold = float(rng.choice([0.0, 1.0, 1.5, 2.0, 3.0]))
    rf = None if seed % 3 else float(rng.choice([0.25, 0.5]))
    got = find_matches(edges, model, fraction=fraction, threshold=threshold, reverse_fraction=rf)
    want = exact_matches(edges, model.points, model.size, fraction, threshold, rf)
    assert_same(got, want, model)
    if top == 1:
        assert calls, "top 1: one full correlation"
    elif budget == math.inf:
        assert not calls, "an infinite budget: the pyramid all the way down"


@pytest.mark.parametrize("top", [2, 4, 8, 16])
@pytest.mark.parametrize("size", [(1, 1), (1, 5), (5, 1), (2, 3), (3, 17)])
def test_models_narrower_than_a_block_give_each_translation_once(top, size, monkeypatch):
    """A block's right quarters lie past the last column when the model is narrower than the
    block: they must not wrap round to the next row (another block, seen twice)."""
    monkeypatch.setattr(hausdorff_search, "_TOP", top)
    monkeypatch.setattr(hausdorff_search, "_GATHER_BUDGET", math.inf)
    rng = np.random.default_rng(top * 100 + size[0] * 10 + size[1])
    w, h = size
    flat = rng.choice(w * h, size=max(1, (w * h) // 2), replace=False)
    flat[0] = 0
    pts = np.column_stack([flat % w, flat // w])
    pts = np.vstack([pts, [[w - 1, h - 1]]])
    model = EdgeModel(pts, 4.0, (w, h), (w / 2, h / 2))
    edges = rng.random((23, 21)) < 0.3
    got = find_matches(edges, model, fraction=0.5, threshold=1.0)
    assert_same(got, exact_matches(edges, model.points, model.size, 0.5, 1.0), model)


@pytest.mark.parametrize("above", [True, False])
def test_h_k_sees_edges_beyond_the_rows_of_the_translations_checked(above):
    """One translation checked, its farthest point 1 px from an edge in the row just above
    (or below) its box: the distances must look beyond the box's rows by the threshold."""
    pts = np.array([[0, 0]] + [[x, 4] for x in range(10)])
    if not above:
        pts = np.array([[x, 0] for x in range(10)] + [[0, 4]])
    model = EdgeModel(pts, 4.0, (10, 5), (5.0, 2.5))
    edges = np.zeros((30, 20), bool)
    if above:
        edges[14, 0:10] = True  # under the line of ten points at v = 10
        edges[9, 0] = True  # 1 px above the lone point at (0, 10)
    else:
        edges[10, 0:10] = True
        edges[15, 0] = True  # 1 px below the lone point at (0, 14)
    near = hausdorff_search._within(edges, 1.5)
    found = np.array([10]), np.array([0])
    v, u, count, hk = hausdorff_adapters.counts_and_distances(edges, near, model, 11, 1.5, *found)
    assert (v.tolist(), u.tolist(), count.tolist(), hk.tolist()) == ([10], [0], [11], [1.0])
    want = exact_matches(edges, model.points, model.size, 1.0, 1.5)
    assert want[(0, 10)] == (11, 1.0, None)


def test_dense_clutter_takes_the_full_correlation_and_a_sparse_frame_does_not(
    base_model, correlate_calls
):
    calls = correlate_calls
    model = scale_model(base_model, 4.0)
    img, _ = lily_frame(3)
    edges = intensity_edges(img)
    assert find_matches(edges, model) and calls == []
    dense = np.random.default_rng(0).random(edges.shape) < 0.3
    got = find_matches(dense, model, fraction=0.5)
    assert calls, "dense clutter: one full correlation"
    assert_same(got, exact_matches(dense, model.points, model.size, 0.5, 2.0), model)


@pytest.mark.parametrize("seed", range(6))
def test_the_block_bound_keeps_every_translation_with_k_points(seed):
    """At every k, the pyramid keeps (at least) every translation with k points on the map."""
    edges, model = random_case(200 + seed)
    near = hausdorff_search._within(edges, 1.5)
    H, W = near.shape
    w, h = model.size
    counts = np.zeros((H - h + 1, W - w + 1), np.int64)
    for x, y in model.points.tolist():
        counts += near[y : y + H - h + 1, x : x + W - w + 1]
    for top in (2, 4, 8):
        for k in range(1, model.n_points + 1):
            found = hausdorff_adapters.pyramid(near, model, k, top)
            if found is None:
                continue
            v, u = found
            kept = set(zip(v.tolist(), u.tolist(), strict=True))
            need = {tuple(t) for t in np.argwhere(counts >= k).tolist()}
            assert need <= kept, (top, k)


# -- locate: crop, edges, match, group ---------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("distance", [4.0, 2.0])
def test_locate_is_group_matches_of_the_matches_in_the_crop(seed, distance, base_model):
    model = scale_model(base_model, distance)
    img, ref = lily_frame(100 + seed, 4.0 / distance, person=seed % 2 == 0)
    boxes = [None, (ref[0] - 70, ref[1] - 60, ref[0] + 80, ref[1] + 70)]
    for expected in boxes:
        for kwargs in ({}, {"fraction": 0.6}, {"reverse_fraction": 0.5}, {"threshold": 3.0}):
            got = locate(img, model, expected=expected, **kwargs)
            crop, (ox, oy) = (img, (0, 0)) if expected is None else crop_to_expected(img, expected)
            matches = find_matches(intensity_edges(crop), model, **kwargs)
            shifted = [
                Match(
                    m.u + ox,
                    m.v + oy,
                    m.fraction,
                    m.distance,
                    m.reverse,
                    (m.box[0] + ox, m.box[1] + oy, m.box[2] + ox, m.box[3] + oy),
                    (m.centre[0] + ox, m.centre[1] + oy),
                )
                for m in matches
            ]
            assert got == group_matches(shifted)
            if not kwargs and expected is not None:
                assert got, "LILY is in the crop"


def test_locate_of_an_empty_or_too_small_crop_is_empty(base_model):
    blank = np.zeros((240, 320, 3), np.uint8)
    assert locate(blank, base_model) == []
    img, ref = lily_frame(7)
    assert locate(img, base_model, expected=(ref[0], ref[1], ref[0] + 10, ref[1] + 10)) == []


def test_the_model_caches_do_not_keep_models_alive():
    import gc
    import weakref

    pts = np.array([[0, 0], [3, 1], [5, 4], [1, 6]])
    model = EdgeModel(pts, 4.0, (6, 7), (3.0, 3.5))
    edges = np.zeros((20, 20), bool)
    edges[5 + pts[:, 1], 5 + pts[:, 0]] = True
    assert [(m.u, m.v) for m in find_matches(edges, model, fraction=1.0, threshold=0.0)] == [(5, 5)]
    assert model in hausdorff_search._PYRAMIDS
    ref = weakref.ref(model)
    del model
    gc.collect()
    assert ref() is None


def test_a_frame_with_the_model_twice_gives_two_detections_in_rank_order(base_model):
    """Grouping by connected components: two copies far apart are two detections."""
    model = scale_model(base_model, 4.0)
    mask = model.mask()
    edges = np.zeros((120, 200), bool)
    h, w = mask.shape
    edges[10 : 10 + h, 20 : 20 + w] |= mask
    partial = mask.copy()
    partial[:, : w // 8] = False  # about 10 % of the points missing
    edges[60 : 60 + h, 140 : 140 + w] |= partial
    dets = vision._detections(*vision._match_arrays(edges, model, 0.8, 2.0, None), model, (0, 0))
    assert len(dets) == 2
    assert (dets[0].best.u, dets[0].best.v) == (20, 10)
    assert dets[0].best.fraction == 1.0 and dets[0].best.distance == 0.0
    u0, v0, u1, v1 = dets[1].extent  # the partial copy: somewhere around where it was put
    assert u0 <= 140 < u1 and v0 <= 60 < v1
    assert 0.8 <= dets[1].best.fraction < 1.0
    assert dets == group_matches(find_matches(edges, model))

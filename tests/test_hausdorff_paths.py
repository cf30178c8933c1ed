"""The time-saving paths of visplan.hausdorff_search against plain oracles (paper 6.4).

Each path here changes only how a value is computed, not the value: the bound of the top
blocks by ``cv2.filter2D`` or ``cv2.matchTemplate`` (:func:`hausdorff_search._bound`), against
the same sum written as one shifted copy per cell; whole frames through either path, and the
exact counts and h_K at arbitrary translations for every k (with and without matches), against
the exact distance transform path of tests/oracles_vision.py.
"""

from __future__ import annotations

import hausdorff_adapters
import numpy as np
import pytest
from oracles_vision import exact_matches, lily_frame, lily_model_image

from visplan import hausdorff_search
from visplan.vision import EdgeModel, build_model, find_matches, intensity_edges, scale_model


def shifted_sum(sampled: np.ndarray, xs: np.ndarray, ys: np.ndarray, ws: np.ndarray, shape):
    """``out[J] = sum over cells (x, y, w) of w * sampled[J + (y, x)]``, 0 past the edge, for
    ``J`` in ``shape``: one shifted copy of the map per cell, in int64."""
    rows, cols = shape
    H, W = sampled.shape
    pad = np.zeros((rows + int(ys.max()) + H, cols + int(xs.max()) + W), np.int64)
    pad[:H, :W] = sampled
    out = np.zeros(shape, np.int64)
    for x, y, w in zip(xs.tolist(), ys.tolist(), ws.tolist(), strict=True):
        out += w * pad[y : y + rows, x : x + cols]
    return out


@pytest.mark.parametrize("direct", [0, 10**9])
@pytest.mark.parametrize("seed", range(12))
def test_the_top_bound_is_the_weighted_sum_of_the_sampled_map(seed, direct, monkeypatch):
    """Both branches (``direct=0``: always ``matchTemplate``; huge: always ``filter2D``), over
    the blocks the search reads, within 0.5 of the integer sum."""
    monkeypatch.setattr(hausdorff_search, "_DIRECT_CELLS", direct)
    rng = np.random.default_rng(seed)
    H, W = int(rng.integers(20, 120)), int(rng.integers(20, 120))
    w, h = int(rng.integers(1, min(W, 60))), int(rng.integers(1, min(H, 60)))
    n = int(rng.integers(1, w * h + 1))
    flat = rng.choice(w * h, size=n, replace=False)
    model = EdgeModel(np.column_stack([flat % w, flat // w]), 4.0, (w, h), (w / 2, h / 2))
    near = (rng.random((H, W)) < rng.choice([0.05, 0.3, 0.8])).astype(np.uint8)
    for top in (2, 4, 8):
        sampled = hausdorff_adapters.sampled_maps(near, top)[-1]
        level = hausdorff_search._level(model, top)
        rows, cols = -(-(H - h + 1) // top), -(-(W - w + 1) // top)
        got = hausdorff_search._bound(sampled, level)[:rows, :cols]
        assert got.shape == (rows, cols)
        want = shifted_sum(sampled, level.x, level.y, level.weights.astype(np.int64), got.shape)
        assert np.abs(got - want).max() < 0.5, (top, w, h)


@pytest.fixture(scope="module")
def base_model() -> EdgeModel:
    return build_model(lily_model_image(), 4.0, crop=(30, 20, 90, 80), anchor=(60.5, 50.5))


@pytest.mark.parametrize("direct", [0, 10**9])
@pytest.mark.parametrize("distance", [4.0, 2.5, 1.5])
@pytest.mark.parametrize("seed", range(2))
def test_lily_frames_give_the_exact_path_matches_through_either_bound(
    seed, distance, direct, base_model, monkeypatch
):
    monkeypatch.setattr(hausdorff_search, "_DIRECT_CELLS", direct)
    model = scale_model(base_model, distance)
    img, _ = lily_frame(300 + seed, 4.0 / distance, person=seed == 1)
    edges = intensity_edges(img)
    got = find_matches(edges, model, fraction=0.8, threshold=2.0)
    want = exact_matches(edges, model.points, model.size, 0.8, 2.0)
    assert want, "LILY is in the frame"
    have = {(m.u, m.v): (m.fraction, m.distance) for m in got}
    assert len(have) == len(got)
    assert have == {t: (c / model.n_points, hk) for t, (c, hk, _) in want.items()}


@pytest.mark.parametrize("seed", range(8))
def test_counts_and_distances_at_any_translations_are_the_oracle_s(seed):
    """Exact counts and h_K at an arbitrary set of translations, for every k from 1 to N (at
    the top, often no translation matches: then no distances are computed, and none are
    returned)."""
    rng = np.random.default_rng(500 + seed)
    H, W = int(rng.integers(15, 60)), int(rng.integers(15, 60))
    w, h = int(rng.integers(2, 12)), int(rng.integers(2, 12))
    n = int(rng.integers(2, w * h + 1))
    flat = rng.choice(w * h, size=n, replace=False)
    pts = np.column_stack([flat % w, flat // w])
    model = EdgeModel(pts, 4.0, (w, h), (w / 2, h / 2))
    edges = rng.random((H, W)) < 0.2
    threshold = float(rng.choice([0.0, 1.0, 1.5, 2.0, 3.0, 4.0]))
    near = hausdorff_search._within(edges, threshold)
    nv, nu = H - h + 1, W - w + 1
    chosen = rng.choice(nv * nu, size=min(nv * nu, 40), replace=False)
    v, u = np.divmod(chosen, nu)
    found = v * W + u
    for k in range(1, n + 1):
        want = exact_matches(edges, pts, (w, h), k / n, threshold)
        want = {t: (c, hk) for t, (c, hk, _) in want.items() if t[1] * W + t[0] in set(found)}
        gv, gu, gc, ghk = hausdorff_adapters.counts_and_distances(
            edges, near, model, k, threshold, *np.divmod(found, W)
        )
        got = {
            (a, b): (c, d)
            for b, a, c, d in zip(gv.tolist(), gu.tolist(), gc.tolist(), ghk.tolist(), strict=True)
        }
        assert len(got) == len(gv)
        assert got == want, (k, threshold)

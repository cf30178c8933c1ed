"""The 2 x 2 blocks of translations of visplan.hausdorff_search, bounded and counted four at a
time (paper 6.4).

The four quarters of a 4 x 4 block (their bounds at step 2) and the four translations of a
2 x 2 block (their exact counts) are each read once over the union of their shifted cells or
points and summed by one product with a weight matrix (:func:`hausdorff_search._union`). These
change only how a value is computed, not the value, and are checked against the definitions
written another way:

- :func:`hausdorff_search._union`: for every shift, the product equals the weighted sum over the
  points read one by one at that shift (a Python loop);
- :func:`hausdorff_search._exact_blocks`: at arbitrary blocks, including blocks that straddle
  or lie past the last row or column of translations, the translations kept and their counts
  are those of one shifted copy of the thresholded map per model point (the exact distance
  transform, tests/oracles_vision.py), for every ``k``;
- :func:`hausdorff_search._blocks` with its quarters: every translation with ``k`` points lies
  in a block it returns, for every ``k``, the blocks' first translations on the even grid of
  the pyramid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracles_vision import squared_distances

from visplan import hausdorff_search
from visplan.vision import EdgeModel


def random_model(rng: np.random.Generator, w: int, h: int) -> EdgeModel:
    n = int(rng.integers(1, w * h + 1))
    flat = rng.choice(w * h, size=n, replace=False)
    return EdgeModel(np.column_stack([flat % w, flat // w]), 4.0, (w, h), (w / 2, h / 2))


def shifted_counts(near: np.ndarray, points: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Model points on the 0/1 map ``near`` at every translation ``(v, u)`` of ``shape``: one
    shifted copy of the map per point, in int64."""
    nv, nu = shape
    out = np.zeros(shape, np.int64)
    for x, y in points.tolist():
        out += near[y : y + nv, x : x + nu]
    return out


@pytest.mark.parametrize("seed", range(12))
def test_one_read_of_the_union_is_the_weighted_sum_at_each_shift(seed):
    rng = np.random.default_rng(900 + seed)
    w, h = int(rng.integers(1, 20)), int(rng.integers(1, 20))
    n = int(rng.integers(1, w * h + 1))
    flat = rng.choice(w * h, size=n, replace=False)
    x, y = (flat % w).astype(np.int64), (flat // w).astype(np.int64)
    weights = rng.integers(1, 17, n).astype(np.float32)
    width = w + int(rng.integers(2, 9))  # a padded map: at least two columns wider
    m = rng.integers(0, 2, (h + 3, width)).astype(np.uint8)
    keys, matrix = hausdorff_search._union(x, y, weights, width)
    assert len(set(keys.tolist())) == len(keys) <= 4 * n
    assert matrix.shape == (len(keys), 4)
    for start in (0, 1, width, width + 1):  # a few first positions inside the map
        got = m.ravel()[start + keys].astype(np.float32) @ matrix
        for i, (dv, du) in enumerate(zip([0, 0, 1, 1], [0, 1, 0, 1], strict=True)):
            want = sum(
                float(wt) * int(m.ravel()[start + (yy + dv) * width + (xx + du)])
                for xx, yy, wt in zip(x.tolist(), y.tolist(), weights.tolist(), strict=True)
            )
            assert got[i] == want, (start, i)


@pytest.mark.parametrize("pad", [2, 4, 8])
@pytest.mark.parametrize("seed", range(8))
def test_exact_blocks_at_any_blocks_are_the_shifted_copies_counts(seed, pad):
    """Blocks anywhere the search may put them: first translations on the even grid up to one
    past the last translation (their corners past it must be dropped), on maps where the
    model is as wide or as tall as the image (one column or row of translations)."""
    rng = np.random.default_rng(1000 + seed)
    H, W = int(rng.integers(4, 40)), int(rng.integers(4, 40))
    kind = seed % 3
    w = W if kind == 0 else int(rng.integers(1, W))
    h = H if kind == 1 else int(rng.integers(1, H))
    model = random_model(rng, w, h)
    edges = rng.random((H, W)) < float(rng.choice([0.03, 0.1, 0.4]))
    threshold = float(rng.choice([0.0, 1.0, 1.5, 2.0]))
    limit = math.floor(threshold * threshold + 1e-9)
    near = (squared_distances(edges) <= limit).astype(np.int64)
    nv, nu = H - h + 1, W - w + 1
    counts = shifted_counts(near, model.points, (nv, nu))
    nearp = hausdorff_search._within_padded(edges, threshold, pad)
    Wp = W + pad
    # Blocks on the even grid (as _blocks gives them) whose first translation is at most one
    # past the last, while the model's points stay in the padded map: a random half of them.
    rows = np.arange(0, min(nv + 2, H + pad - h), 2)
    cols = np.arange(0, min(nu + 2, Wp - w), 2)
    firsts = (rows[:, None] * Wp + cols[None, :]).ravel()
    blocks = rng.choice(firsts, size=max(1, len(firsts) // 2), replace=False)
    inside = set()
    for b in blocks.tolist():
        v, u = divmod(b, Wp)
        inside |= {
            (v + dv, u + du) for dv in (0, 1) for du in (0, 1) if v + dv < nv and u + du < nu
        }
    for k in range(1, model.n_points + 1):
        found = hausdorff_search._exact_blocks(nearp, edges, model, k, limit, blocks)
        got = {
            (a, b): c
            for a, b, c in zip(
                found.v.tolist(), found.u.tolist(), found.count.tolist(), strict=True
            )
        }
        assert len(got) == len(found.v), (k, "a translation twice")
        want = {(v, u): int(counts[v, u]) for v, u in inside if counts[v, u] >= k}
        assert got == want, k


@pytest.mark.parametrize("top", [2, 4, 8])
@pytest.mark.parametrize("seed", range(6))
def test_the_blocks_hold_every_translation_with_k_points(seed, top, monkeypatch):
    monkeypatch.setattr(hausdorff_search, "_GATHER_BUDGET", math.inf)
    rng = np.random.default_rng(1100 + seed)
    H, W = int(rng.integers(top + 2, 60)), int(rng.integers(top + 2, 60))
    w, h = int(rng.integers(1, W)), int(rng.integers(1, H))
    model = random_model(rng, w, h)
    edges = rng.random((H, W)) < float(rng.choice([0.02, 0.1, 0.3]))
    edges[model.points[:, 1] + H - h, model.points[:, 0] + W - w] = True  # at the far corner
    threshold = float(rng.choice([0.0, 1.0, 2.0]))
    near = (squared_distances(edges) <= math.floor(threshold * threshold + 1e-9)).astype(int)
    counts = shifted_counts(near, model.points, (H - h + 1, W - w + 1))
    nearp = hausdorff_search._within_padded(edges, threshold, top)
    for k in range(1, model.n_points + 1):
        blocks = hausdorff_search._blocks(nearp, (H, W), model, k, top)
        assert blocks is not None
        v, u = np.divmod(blocks, W + top)
        assert (v % 2 == 0).all() and (u % 2 == 0).all(), "blocks on the even grid"
        assert len(set(blocks.tolist())) == len(blocks), (k, "a block twice")
        held = {
            (a + dv, b + du)
            for a, b in zip(v.tolist(), u.tolist(), strict=True)
            for dv in (0, 1)
            for du in (0, 1)
        }
        assert {tuple(p) for p in np.argwhere(counts >= k).tolist()} <= held, k

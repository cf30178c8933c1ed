"""The flat-index search, the code sums and the lazy h_K of visplan.hausdorff_search (paper 6.4).

Each path here changes only how a value is computed, not the value, and is checked against an
oracle written another way (tests/oracles_vision.py: the exact distance transform, one shifted
copy per model point, sorted distances; and :func:`visplan.vision.group_matches`, a plain
breadth-first grouping of Match objects):

- :func:`hausdorff_search._blocks` (flat indices in a zero-padded map), its translations by
  ``hausdorff_adapters.translations``: every translation it returns keeps the model inside
  the image, none twice, and it keeps every translation with ``k`` points, for every ``k``,
  on maps where the model is as wide or as tall as the image and the translations end one
  pixel before a block does;
- :func:`hausdorff_search._code_filter` and :func:`hausdorff_search._distances`: the largest
  code read off the weighted sum over the disc is the code of the exact squared distance, for
  every squared length up to 12 (uint8, uint16 and float32 sums), and h_K at arbitrary
  translations for every ``k`` is the oracle's, at thresholds of each kind of sum, and at
  one or a few matches (the window one translation wide or cut by the image's sides);
- :func:`hausdorff_search._even_pixels` (16-bit pairs cast to uint8): numpy's strided sample;
- :func:`visplan.vision._detections` given h_K as a function: the same detections as
  :func:`group_matches` of every match, with h_K asked for only at each group's largest count.
"""

from __future__ import annotations

import math

import hausdorff_adapters
import numpy as np
import pytest
from oracles_vision import exact_matches, squared_distances

from visplan import hausdorff_search, vision
from visplan.vision import EdgeModel, Match, group_matches


def random_model(rng: np.random.Generator, w: int, h: int) -> EdgeModel:
    n = int(rng.integers(1, w * h + 1))
    flat = rng.choice(w * h, size=n, replace=False)
    pts = np.column_stack([flat % w, flat // w])
    return EdgeModel(pts, 4.0, (w, h), (w / 2, h / 2))


def oracle_counts(near: np.ndarray, model: EdgeModel) -> np.ndarray:
    """Model points on ``near`` at every translation: one shifted copy per point."""
    H, W = near.shape
    w, h = model.size
    counts = np.zeros((H - h + 1, W - w + 1), np.int64)
    for x, y in model.points.tolist():
        counts += near[y : y + H - h + 1, x : x + W - w + 1]
    return counts


# -- the flat-index search ---------------------------------------------------------------------


@pytest.mark.parametrize("top", [2, 4, 8])
@pytest.mark.parametrize("seed", range(10))
def test_flat_translations_are_inside_once_and_keep_every_k(seed, top, monkeypatch):
    """Shapes chosen so that the last translation is one pixel before the end of a block, at a
    block's end, or the model spans the whole width or height (a single column or row of
    translations): the pad must keep the blocks past the end from wrapping round a row."""
    monkeypatch.setattr(hausdorff_search, "_GATHER_BUDGET", math.inf)
    rng = np.random.default_rng(700 + seed)
    H, W = int(rng.integers(top + 2, 50)), int(rng.integers(top + 2, 50))
    kind = seed % 4
    if kind == 0:  # the model as wide as the image: one column of translations
        w, h = W, int(rng.integers(1, H))
    elif kind == 1:  # as tall: one row
        w, h = int(rng.integers(1, W)), H
    else:  # nv, nu one short of a multiple of top (kind 2) or a multiple (kind 3)
        short = 1 if kind == 2 else 0
        nv = max(1, top * int(rng.integers(1, max(2, H // top))) - short)
        nu = max(1, top * int(rng.integers(1, max(2, W // top))) - short)
        h, w = H - nv + 1, W - nu + 1
    model = random_model(rng, w, h)
    edges = rng.random((H, W)) < float(rng.choice([0.02, 0.08, 0.3]))
    edges[model.points[:, 1] + H - h, model.points[:, 0] + W - w] = True  # at the far corner
    threshold = float(rng.choice([0.0, 1.0]))
    near = hausdorff_search._within(edges, threshold)
    counts = oracle_counts(near, model)
    nv, nu = counts.shape
    for k in range(1, model.n_points + 1):
        nearp = hausdorff_search._within_padded(edges, threshold, top)
        t = hausdorff_adapters.translations(nearp, (H, W), model, k, top)
        assert t is not None
        v, u = np.divmod(t, W + top)
        assert len(set(t.tolist())) == len(t), (k, "a translation twice")
        assert ((v < nv) & (u < nu)).all(), (k, "a translation outside")
        kept = set(zip(v.tolist(), u.tolist(), strict=True))
        assert {tuple(p) for p in np.argwhere(counts >= k).tolist()} <= kept, k


@pytest.mark.parametrize("pad", [1, 4, 16])
def test_the_padded_map_is_the_thresholded_map_in_its_corner_and_zeros_around(pad):
    rng = np.random.default_rng(pad)
    edges = rng.random((37, 53)) < 0.05
    edges[36, 52] = edges[0, 52] = edges[36, 0] = True  # edges on the far border
    for threshold in (0.0, 1.0, 2.0, 3.0):
        got = hausdorff_search._within_padded(edges, threshold, pad)
        assert got.shape == (37 + pad, 53 + pad)
        want = squared_distances(edges) <= math.floor(threshold * threshold + 1e-9)
        assert np.array_equal(got[:37, :53] != 0, want)
        assert not got[37:].any() and not got[:, 53:].any()


# -- h_K from the code sums --------------------------------------------------------------------


@pytest.mark.parametrize("limit", range(13))
def test_the_largest_code_read_off_the_sum_is_the_exact_distance_s(limit):
    """For each pixel, the code of the weighted sum (the number of weights it reaches) equals
    the number of squared lengths up to ``limit`` at or above its exact squared distance to an
    edge (0 beyond): on random maps sparse and dense, through the float32 filter."""
    import cv2

    kernel, weights, dtype = hausdorff_search._code_filter(limit)
    levels = np.array(hausdorff_search._squared_levels(limit))
    most = int(kernel.astype(np.int64).sum())  # every offset on an edge
    assert most < np.iinfo(dtype).max + 1 if dtype != np.float32 else most < 1 << 24
    rng = np.random.default_rng(limit)
    for density in (0.01, 0.1, 0.5, 1.0):
        edges = rng.random((40, 50)) < density
        sums = cv2.filter2D(
            edges.astype(np.float32), -1, kernel, borderType=cv2.BORDER_CONSTANT
        ).astype(dtype)
        code = np.searchsorted(weights, sums, side="right")
        sq = squared_distances(edges)
        want = (levels[None, None, :] >= sq[:, :, None]).sum(axis=2)
        assert np.array_equal(code, want), density


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("threshold", [0.0, 1.0, 2.0, 2.3, 3.0, 3.2, 3.5, 3.7])
def test_h_k_at_any_translations_for_every_k_is_the_oracle_s(seed, threshold):
    """Thresholds of each kind of code sum (uint8 to 2 px, uint16 to 3.1 px, float32 to 3.6
    px) and one past them (the distance transform), at 40 arbitrary translations, every k."""
    rng = np.random.default_rng(900 + seed)
    H, W = int(rng.integers(20, 70)), int(rng.integers(20, 70))
    w, h = int(rng.integers(2, 14)), int(rng.integers(2, 14))
    model = random_model(rng, w, h)
    pts, n = model.points, model.n_points
    edges = rng.random((H, W)) < float(rng.choice([0.03, 0.1, 0.3]))
    near = hausdorff_search._within(edges, threshold)
    nv, nu = H - h + 1, W - w + 1
    chosen = rng.choice(nv * nu, size=min(nv * nu, 40), replace=False)
    v, u = np.divmod(chosen, nu)
    asked = set(zip(u.tolist(), v.tolist(), strict=True))
    for k in range(1, n + 1):
        want = exact_matches(edges, pts, (w, h), k / n, threshold)
        want = {t: (c, hk) for t, (c, hk, _) in want.items() if t in asked}
        gv, gu, gc, ghk = hausdorff_adapters.counts_and_distances(
            edges, near, model, k, threshold, v, u
        )
        got = {
            (a, b): (c, d)
            for b, a, c, d in zip(gv.tolist(), gu.tolist(), gc.tolist(), ghk.tolist(), strict=True)
        }
        assert len(got) == len(gv)
        assert got == want, (k, threshold)


# -- locate's grouping with h_K on demand ------------------------------------------------------


@pytest.mark.parametrize("seed", range(20))
def test_detections_with_h_k_on_demand_are_group_matches_of_every_match(seed):
    """Random clusters of matching translations with few distinct counts and h_K (many ties:
    within a group, a translation with a smaller h_K but a smaller count must not win), with
    and without reverse fractions; h_K is asked for only at each group's largest count."""
    rng = np.random.default_rng(seed)
    n = 50
    grid = np.array([(x, y) for y in range(5) for x in range(10)])
    model = EdgeModel(grid, 4.0, (10, 5), (2.5, 3.0))
    assert model.n_points == n
    cells = set()
    for _ in range(int(rng.integers(1, 5))):
        cu, cv = int(rng.integers(0, 40)), int(rng.integers(0, 40))
        for _ in range(int(rng.integers(1, 12))):
            cells.add((cu + int(rng.integers(-2, 3)), cv + int(rng.integers(-2, 3))))
    u = np.array([c[0] for c in cells]) + 2
    v = np.array([c[1] for c in cells]) + 2
    m = len(u)
    count = rng.integers(45, 51, m)
    hk = rng.choice([0.0, 1.0, 1.4142135381698608, 2.0], m)
    rev = None if seed % 2 else rng.choice([0.5, 0.75, 1.0], m)
    asked: list[int] = []

    def distances(index: np.ndarray) -> np.ndarray:
        asked.extend(index.tolist())
        return hk[index]

    got = vision._detections(v, u, count, distances, rev, model, (7, -3))
    w, h = model.size
    matches = [
        Match(
            int(u[j]) + 7,
            int(v[j]) - 3,
            int(count[j]) / n,
            float(hk[j]),
            None if rev is None else float(rev[j]),
            (int(u[j]) + 7, int(v[j]) - 3, int(u[j]) + 7 + w, int(v[j]) - 3 + h),
            (int(u[j]) + 7 + 2.5, int(v[j]) - 3 + 3.0),
        )
        for j in range(m)
    ]
    assert got == group_matches(matches)
    assert got == vision._detections(v, u, count, hk, rev, model, (7, -3))
    group = components(list(zip(u.tolist(), v.tolist(), strict=True)))
    most = {}
    for j in range(m):
        most[group[j]] = max(most.get(group[j], 0), int(count[j]))
    assert asked, "h_K is needed somewhere"
    assert all(count[j] == most[group[j]] for j in asked), "h_K only at a group's largest count"


def components(cells: list[tuple[int, int]]) -> list[int]:
    """The 8-connected component of each cell, by a plain flood fill."""
    index = {c: j for j, c in enumerate(cells)}
    out = [-1] * len(cells)
    for start in range(len(cells)):
        if out[start] >= 0:
            continue
        out[start] = start
        stack = [start]
        while stack:
            cu, cv = cells[stack.pop()]
            for du in (-1, 0, 1):
                for dv in (-1, 0, 1):
                    j = index.get((cu + du, cv + dv))
                    if j is not None and out[j] < 0:
                        out[j] = start
                        stack.append(j)
    return out


# -- h_K at one or a few translations (locate's case) ------------------------------------------


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("threshold", [1.0, 2.0, 3.0, 3.7])
def test_h_k_at_one_or_a_few_translations_anywhere_is_the_oracle_s(seed, threshold):
    """h_K asked at each match alone (the window one translation wide: the points' offsets
    kept per model, or cut by the image's sides), and at runs of 2 to 12 matches (starts made
    in Python up to ``_FEW`` translations, in numpy past it), against the oracle's h_K (the
    exact distance transform, sorted)."""
    rng = np.random.default_rng(1700 + seed)
    H, W = int(rng.integers(12, 40)), int(rng.integers(12, 40))
    w, h = int(rng.integers(2, 10)), int(rng.integers(2, 10))
    model = random_model(rng, w, h)
    pts, n = model.points, model.n_points
    edges = rng.random((H, W)) < float(rng.choice([0.05, 0.15, 0.4]))
    limit = hausdorff_search._limit(threshold)
    asked = 0
    for k in sorted({1, max(1, n // 2), max(1, (4 * n) // 5), n}):
        want = exact_matches(edges, pts, (w, h), k / n, threshold)
        ts = sorted(want)
        if not ts:
            continue
        us = np.array([t[0] for t in ts], np.int64)
        vs = np.array([t[1] for t in ts], np.int64)
        hk = [want[t][1] for t in ts]
        for i in range(len(ts)):  # one at a time
            got = hausdorff_search._distances(edges, model, k, limit, vs[i : i + 1], us[i : i + 1])
            assert got.tolist() == [hk[i]], (ts[i], k)
            asked += 1
        for size in (2, hausdorff_search._FEW, hausdorff_search._FEW + 1, 12):
            pick = rng.choice(len(ts), size=min(size, len(ts)), replace=False)
            got = hausdorff_search._distances(edges, model, k, limit, vs[pick], us[pick])
            assert got.tolist() == [hk[j] for j in pick], (size, k)
    assert asked > 0


# -- the even pixels of a map (the pyramid's sampling) -----------------------------------------


@pytest.mark.parametrize("seed", range(10))
def test_even_pixels_are_numpy_s_strided_sample(seed):
    """``_even_pixels`` against numpy's ``m[:rows:2, :cols:2]``: any byte values, odd and even
    sizes, maps with and without a column past ``cols`` (a pad), rows that are views of wider
    maps; the result is a new C-contiguous uint8 map."""
    rng = np.random.default_rng(2100 + seed)
    for _ in range(20):
        H, W = int(rng.integers(1, 30)), int(rng.integers(1, 30))
        pad = int(rng.integers(0, 3))
        big = rng.integers(0, 256, (H + pad, W + pad + int(rng.integers(0, 4))), dtype=np.uint8)
        m = big[: H + pad, : W + pad]  # rows contiguous, row stride of the wider map
        rows, cols = int(rng.integers(1, H + 1)), int(rng.integers(1, W + 1))
        got = hausdorff_search._even_pixels(m, rows, cols)
        want = m[:rows:2, :cols:2]
        assert got.dtype == np.uint8 and got.flags.c_contiguous
        assert np.array_equal(got, want), (H, W, pad, rows, cols)
        assert not np.shares_memory(got, m)

"""Thin adapters over the production search of visplan.hausdorff_search, for the oracle tests.

The search works on a zero-padded thresholded map in flat indices and returns 2 x 2 blocks of
translations; the tests state their oracles over plain maps and single translations. These
functions put one in terms of the other without computing anything the product does not:

- :func:`sampled_maps`: ``[S_1, S_2, ..., S_top]``, the maps whose weighted sums bound blocks
  of translations (``S_s[a, b]`` is the max of the thresholded map over the ``(2 s - 1)``
  square at ``(s a, s b)``), as the search builds them;
- :func:`translations`: the translations inside of the blocks :func:`hausdorff_search._blocks`
  keeps, as flat indices in the padded map;
- :func:`pyramid`: the same for an unpadded thresholded map, as rows and columns;
- :func:`counts_and_distances`: the exact counts and ``h_K`` at arbitrary translations.
"""

from __future__ import annotations

import numpy as np

from visplan.edge_model import EdgeModel
from visplan.hausdorff_search import (
    _blocks,
    _coarser,
    _corners,
    _even_pixels,
    _exact,
    _grow,
    _limit,
    _valid,
)


def sampled_maps(near: np.ndarray, top: int) -> list[np.ndarray]:
    """``[S_1, S_2, S_4, ..., S_top]`` of the uint8 0/1 map ``near``: ``S_s[a, b]`` is the max
    of ``near`` over the ``(2 s - 1)``-square ``[s a, s a + 2 s - 2] x [s b, s b + 2 s - 2]``
    (0 past the edge), so ``S_1 = near``; each map is the one before grown by a 3 x 3 max
    anchored at the top-left, sampled every other pixel (as :func:`hausdorff_search._blocks`
    makes them)."""
    if top < 2:
        return [near]
    rows, cols = near.shape
    return [near, *_coarser(_even_pixels(_grow(near), rows, cols), top)]


def translations(
    nearp: np.ndarray, shape: tuple[int, int], model: EdgeModel, k: int, top: int
) -> np.ndarray | None:
    """The translations inside of the blocks of :func:`hausdorff_search._blocks` (None when it
    gives up for a full correlation), as flat indices ``v * Wp + u`` in the padded map
    ``nearp`` of an image of ``shape``."""
    blocks = _blocks(nearp, shape, model, k, top)
    if blocks is None:
        return None
    H, W = shape
    w, h = model.size
    t = (blocks[:, None] + _corners(model, nearp.shape[1]).corners[None, :]).ravel()
    return t[_valid(nearp.shape[0], nearp.shape[1], H - h + 1, W - w + 1)[t]]


def pyramid(
    near: np.ndarray, model: EdgeModel, k: int, top: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`translations` of an unpadded thresholded map ``near`` (a copy is padded by
    ``top``), as rows and columns ``(v, u)``."""
    H, W = near.shape
    nearp = np.zeros((H + top, W + top), np.uint8)
    nearp[:H, :W] = near
    t = translations(nearp, (H, W), model, k, top)
    return None if t is None else np.divmod(t, W + top)


def counts_and_distances(
    edges: np.ndarray,
    near: np.ndarray,
    model: EdgeModel,
    k: int,
    threshold: float,
    v: np.ndarray,
    u: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(v, u, count, h_K)`` at those of the translations ``(v, u)`` (int64 arrays, each
    keeping the model inside the image) of the C-contiguous bool edge map ``edges`` with at
    least ``k`` points within ``threshold`` [px], ``near`` its thresholded map
    (:func:`hausdorff_search._exact`, then ``h_K`` at every one)."""
    if len(v) == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, np.zeros(0)
    found = _exact(near, edges, model, k, _limit(threshold), v * near.shape[1] + u)
    return found.v, found.u, found.count, found.distances()

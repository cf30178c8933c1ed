"""The translation search of the fractional Hausdorff matcher (paper 6.4, :mod:`visplan.vision`).

For a model of ``N`` edge points and an image's edge map, which translations put at least ``K``
model points within ``threshold`` of an edge, with how many, and the ``K``-th smallest distance
``h_K`` there (Huttenlocher, Klanderman and Rucklidge 1993). Exact, computed without the whole
distance transform and without one correlation per frame:

- :func:`_within`: the pixels within ``threshold`` of an edge, a dilation by the exact pixel
  disc (the thresholded Euclidean distance transform, without the distances);
- :func:`_candidates`: a coarse-to-fine search over blocks
  of translations with exact integer bounds (Huttenlocher and Rucklidge's cell
  decomposition; the top blocks' bounds by one small filter, :func:`_bound`), a superset of
  the matches;
- :func:`_counts_and_distances`: the exact counts at those
  translations, and ``h_K`` at those that match.

Private to :mod:`visplan.vision` (its public functions check the input). Frames as there:
image pixels ``(x, y)`` = ``(u, v)``, x right, y down; a translation ``(u, v)`` puts model point
``(x, y)`` on pixel ``(x + u, y + v)``; distances [px].
"""

from __future__ import annotations

import functools
import math
import weakref
from dataclasses import dataclass

import cv2
import numpy as np

from visplan.edge_model import EdgeModel

#: Side [px] of the blocks of translations whose bounds one small correlation gives (a power of
#: two): the pyramid in :func:`_candidates` halves the blocks down to single translations.
_TOP = 4

#: :func:`_candidates` falls back to one full correlation when the blocks that survive the
#: coarse bound would cost more gathered pixels than this many per translation searched (dense
#: clutter, where a correlation is cheaper; either way the candidates are a superset of the
#: matches, so the choice changes no result, only the time).
_GATHER_BUDGET = 4.0

#: The quarters of a block of translations: row and column offsets of their blocks.
_DV = np.array([0, 0, 1, 1])
_DU = np.array([0, 1, 0, 1])

#: :func:`_bound` uses ``cv2.filter2D`` for templates of fewer cells than this, else
#: ``cv2.matchTemplate``: the direct filter's time grows with the cells, the DFT-based
#: ``matchTemplate``'s hardly (on a 60 x 80 map, 13 against 27 us at 88 cells, equal at about
#: 120; from 130 cells ``filter2D`` itself switches to a slower DFT). Either gives the same
#: bounds, so this changes only the time.
_DIRECT_CELLS = 100

#: The 3 x 3 square of :func:`_sampled_maps` (read-only).
_SQUARE = np.ones((3, 3), np.uint8)
_SQUARE.setflags(write=False)

#: Rows of candidate translations whose distances are ranked at once (bounds the memory used).
_CHUNK = 2048

#: Derived data of each model, kept across frames while the model lives: ``{step: _Level}`` and
#: ``{(step, width): flat offsets of its cells}`` (benign if two threads fill one entry at once).
_PYRAMIDS: weakref.WeakKeyDictionary[EdgeModel, dict[object, _Level | np.ndarray]] = (
    weakref.WeakKeyDictionary()
)


def _limit(threshold: float) -> int:
    """The largest squared pixel distance counted as a fit: distances between pixels are
    square roots of integers, so comparisons are made exactly on squared distances."""
    return math.floor(threshold * threshold + 1e-9)


@functools.lru_cache(maxsize=8)
def _disc(limit: int) -> np.ndarray:
    """The offsets ``dx^2 + dy^2 <= limit`` as a uint8 structuring element (read-only).

    Not ``cv2.getStructuringElement(cv2.MORPH_ELLIPSE, ...)``: its 5 x 5 ellipse holds the
    offset (2, 1), at squared distance 5 > 4, so it would count edges beyond a 2 px threshold.
    """
    r = math.isqrt(limit)
    offsets = np.arange(-r, r + 1)
    disc = (offsets[:, None] ** 2 + offsets[None, :] ** 2 <= limit).astype(np.uint8)
    disc.setflags(write=False)
    return disc


def _within(edges: np.ndarray, threshold: float) -> np.ndarray:
    """uint8 0/1: whether each pixel is at most ``threshold`` [px] from an edge pixel
    (Euclidean), for a 0/1 uint8 (or bool) edge map.

    A dilation by the disc of the offsets ``dx^2 + dy^2 <= threshold^2``: exactly the pixels
    whose distance transform is within the threshold, without computing the distances (the
    matcher needs them only at the few translations that match, see
    :func:`_counts_and_distances`).
    """
    src = edges.view(np.uint8) if edges.dtype == np.bool_ else edges
    return cv2.dilate(src, _disc(_limit(threshold)), borderType=cv2.BORDER_CONSTANT, borderValue=0)


def _correlate(image: np.ndarray, template: np.ndarray, *, exact: bool = True) -> np.ndarray:
    """``out[v, u] = sum over (y, x) of image[v + y, u + x] * template[y, x]`` for every
    translation keeping the template inside the image (inputs are 0/1): integers, or with
    ``exact=False`` the float sums themselves (within 0.5 of them, cheaper to threshold)."""
    out = cv2.matchTemplate(image.astype(np.float32), template.astype(np.float32), cv2.TM_CCORR)
    return np.rint(out).astype(np.int64) if exact else out


@dataclass(frozen=True)
class _Level:
    """The model seen at a pyramid step ``s``: its points grouped by the ``s x s`` cell
    ``(x // s, y // s)`` they fall in, ``weights`` points to a cell."""

    x: np.ndarray  # (n_cells,) int64, cell column
    y: np.ndarray  # (n_cells,) int64, cell row
    weights: np.ndarray  # (n_cells,) float32
    template: np.ndarray  # (rows, cols) uint8 image of the weights
    ftemplate: np.ndarray  # the same as float32 (for cv2.filter2D)


def _level(model: EdgeModel, step: int) -> _Level:
    levels = _PYRAMIDS.setdefault(model, {})
    if step not in levels:
        cells, weights = np.unique(model.points // step, axis=0, return_counts=True)
        x, y = cells[:, 0].astype(np.int64), cells[:, 1].astype(np.int64)
        template = np.zeros((int(y.max()) + 1, int(x.max()) + 1), np.uint8)
        template[y, x] = weights  # at most step^2 <= 255 points share a cell
        levels[step] = _Level(
            x, y, weights.astype(np.float32), template, template.astype(np.float32)
        )
    out = levels[step]
    assert isinstance(out, _Level)
    return out


def _sampled_maps(near: np.ndarray, top: int) -> list[np.ndarray]:
    """``[S_1, S_2, S_4, ..., S_top]``: ``S_s[a, b]`` is the max of ``near`` over the
    ``(2 s - 1)``-square ``[s a, s a + 2 s - 2] x [s b, s b + 2 s - 2]`` (0 past the edge), so
    ``S_1 = near``. Each map comes from the one before by a 3 x 3 max anchored at the top-left,
    sampled every other pixel: the three squares of side ``2 s - 1`` at ``s a``, ``s (a + 1)``
    and ``s (a + 2)`` cover ``[s a, s a + 4 s - 2]``, the square of side ``4 s - 1`` at
    ``2 s (a / 2)``; every map is a quarter of the one before, and only ``near`` is full size.
    """
    maps = [near]
    for _ in range(top.bit_length() - 1):
        grown = cv2.dilate(
            maps[-1], _SQUARE, anchor=(0, 0), borderType=cv2.BORDER_CONSTANT, borderValue=0
        )
        maps.append(np.ascontiguousarray(grown[::2, ::2]))
    return maps


def _candidates(
    near: np.ndarray, model: EdgeModel, k: int, top: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The translations, as rows and columns ``(v, u)`` (int64 arrays, no set order), that may
    have at least ``k`` model points on ``near`` (a uint8 0/1 map): a superset of those that
    have, which :func:`_counts_and_distances` counts exactly.

    A branch-and-bound over blocks of translations (Huttenlocher and Rucklidge's
    coarse-to-fine search, with exact integer bounds). Write a model point as ``p = s q + r``
    with its cell ``q = p // s`` and ``0 <= r < s``. For every translation ``t = s J + d``
    (``0 <= d < s``) of the ``s x s`` block ``J``, ``t + p = s (J + q) + (d + r)`` with
    ``0 <= d + r <= 2 s - 2``, so ``near[t + p] <= S_s[J + q]``, the max of ``near`` over the
    ``(2 s - 1)``-square at ``s (J + q)`` (:func:`_sampled_maps`). Summed over the points,
    ``count(t) <= sum over cells q of weight(q) S_s[J + q]`` for the whole block. At the top
    step the bound of every block is one small correlation (``S_top`` against the cells'
    weights, ``top^2`` times fewer pixels than the full correlation); a block whose bound
    reaches ``k`` is split in four and its quarters bounded at step ``s / 2`` by gathering
    ``S_{s/2}`` at their cells, and so on down to single translations. A
    translation with ``k`` points has every block around it bounded by at least ``k``, so none
    is lost; the bounds are sums of small integers (float32 sums exact, and the correlation's
    rounding is below 0.5). ``top=1`` (or dense clutter, :data:`_GATHER_BUDGET`) counts every
    translation by one full correlation instead.
    """
    top = _TOP if top is None else top
    found = _pyramid(near, model, k, top) if top > 1 else None
    if found is None:  # top == 1, or dense clutter
        ok = _correlate(near, model.mask(), exact=False) >= k - 1.5
        found = np.divmod(np.flatnonzero(ok), ok.shape[1])
    return found


def _offsets(model: EdgeModel, step: int, width: int) -> np.ndarray:
    """Flat offsets of the model's cells at ``step`` in a map ``width`` px wide sampled every
    ``step`` pixels (at step 1: of its points in the image); kept across frames."""
    levels = _PYRAMIDS.setdefault(model, {})
    key = (step, width)
    if key not in levels:
        lv = _level(model, step)
        levels[key] = lv.y * width + lv.x
    out = levels[key]
    assert isinstance(out, np.ndarray)
    return out


def _bound(sampled: np.ndarray, level: _Level) -> np.ndarray:
    """``out[J] = sum over q of template[q] sampled[J + q]`` (float32, within 0.5 of the
    integer sum) for every ``J`` keeping the level's template inside ``sampled`` (and, by
    ``cv2.filter2D``, beyond: 0 past the edge), for a uint8 map ``sampled``.

    For a template under :data:`_DIRECT_CELLS` cells a direct ``cv2.filter2D`` (float32 sums
    of small integers, exact), about half the time of ``cv2.matchTemplate`` there; else
    ``cv2.matchTemplate``, whose DFT rounding is far below 0.5.
    """
    if level.template.size < _DIRECT_CELLS:
        return cv2.filter2D(
            sampled.astype(np.float32),
            -1,
            level.ftemplate,
            anchor=(0, 0),
            borderType=cv2.BORDER_CONSTANT,
        )
    return cv2.matchTemplate(sampled, level.template, cv2.TM_CCORR)


def _pyramid(
    near: np.ndarray, model: EdgeModel, k: int, top: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """The translations ``(v, u)`` (int64 arrays) whose bound at step 1 (see
    :func:`_candidates`) is still to be checked, or None when the gathers would cost more than
    one full correlation."""
    H, W = near.shape
    w, h = model.size
    nv, nu = H - h + 1, W - w + 1
    maps = _sampled_maps(near, top)
    bound = _bound(maps[-1], _level(model, top))
    bound = bound[: -(-nv // top), : -(-nu // top)]
    bj, bi = np.divmod(np.flatnonzero(bound >= k - 0.5), bound.shape[1])
    step, level = top, len(maps) - 1
    while step > 1:
        step, level = step // 2, level - 1
        # The four quarters of each block left, those that start on a translation.
        bj, bi = (2 * bj[:, None] + _DV).ravel(), (2 * bi[:, None] + _DU).ravel()
        inside = (bj * step < nv) & (bi * step < nu)
        bj, bi = bj[inside], bi[inside]
        lv = _level(model, step)
        if len(bj) * len(lv.x) > _GATHER_BUDGET * nv * nu:
            return None  # dense clutter: one full correlation costs less than the gathers
        if step > 1:
            width = maps[level].shape[1]
            at = (bj * width + bi)[:, None] + _offsets(model, step, width)[None, :]
            keep = maps[level].ravel()[at].astype(np.float32) @ lv.weights >= k - 0.5
            bj, bi = bj[keep], bi[keep]
    return bj, bi


@functools.lru_cache(maxsize=8)
def _squared_levels(limit: int) -> tuple[int, ...]:
    """The squared lengths ``dx^2 + dy^2 <= limit`` of integer offsets, ascending."""
    r = math.isqrt(limit)
    lengths = {dx * dx + dy * dy for dx in range(r + 1) for dy in range(r + 1)}
    return tuple(sorted(x for x in lengths if x <= limit))


@functools.lru_cache(maxsize=8)
def _lengths_by_code(limit: int) -> np.ndarray:
    """``out[c]`` [px] for a code ``c >= 1`` of :func:`_counts_and_distances`: the length of the
    ``c``-th largest squared length up to ``limit``, as the distance transform's float32 value,
    in float64 (``out[0]``, beyond the threshold, is inf; read-only)."""
    levels = _squared_levels(limit)
    out = np.sqrt(np.array([np.inf, *levels[::-1]])).astype(np.float32).astype(np.float64)
    out.setflags(write=False)
    return out


def _counts_and_distances(
    edges: np.ndarray,
    near: np.ndarray,
    model: EdgeModel,
    k: int,
    threshold: float,
    v: np.ndarray,
    u: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(v, u, count, h_K)`` at the translations ``(v, u)`` (int64 arrays, from
    :func:`_candidates`) with at least ``k`` model points within ``threshold`` of
    an edge: ``count`` exact, ``h_K`` [px] as float32 ``cv2.distanceTransform`` values
    (``DIST_MASK_PRECISE`` gives exactly ``sqrt`` of the integer squared distance, rounded to
    float32), in float64. ``edges`` (bool) and ``near`` (:func:`_within`) are C-contiguous.

    Only the rows the translations' points lie on are used, and ``r = floor(threshold)`` more
    each side (edges farther than ``threshold`` from a point do not matter), in full width, so
    that an offset there is the same as in the image. The counts are one gather of ``near``
    there; the distances are found only at the translations that match (none when nothing
    does). Over those rows a *code* counts, at each pixel, how many of the squared lengths
    ``l <= threshold^2`` of integer offsets reach an edge (a dilation by the disc of squared
    radius ``l`` each, :func:`_within`; the discs are nested, the largest is ``near``):
    ``h_K^2`` is the length of the K-th largest code over a translation's points (points
    beyond the threshold have code 0, which cannot move the K-th largest when ``k`` points are
    within). With more than 8 such lengths (thresholds from ``sqrt(13) = 3.61`` px on),
    ``h_K`` comes from a distance transform of those rows instead.
    """
    H, W = edges.shape
    limit = _limit(threshold)
    r = math.isqrt(limit)
    levels = _squared_levels(limit)
    if len(v) == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, np.zeros(0)
    n = model.n_points
    # The rows of the candidates' points, r more each side. The counts from ``near`` (a sum
    # of n values of 0/1: uint16 holds it up to 65,535 points, and is summed faster).
    a0, a1 = max(0, int(v.min()) - r), min(H, int(v.max()) + model.size[1] + r)
    at = ((v - a0) * W + u)[:, None] + _offsets(model, 1, W)[None, :]
    total = np.uint16 if n < 1 << 16 else np.int64
    count = near[a0:a1].ravel()[at].sum(axis=1, dtype=total).astype(np.int64)
    keep = count >= k
    v, u, count = v[keep], u[keep], count[keep]
    if len(v) == 0:  # no match: no distances to rank
        return v, u, count, np.zeros(0)
    band = edges[a0:a1].view(np.uint8)
    at = at[keep]
    if len(levels) <= 8:
        code = band.copy()
        for level in levels[1:-1]:
            code += _within(band, math.sqrt(level))
        if len(levels) > 1:
            code += near[a0:a1]
        kth = np.partition(code.ravel()[at], n - k, axis=1)[:, n - k]
        return v, u, count, _lengths_by_code(limit)[kth]
    dist = cv2.distanceTransform(
        np.where(band, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
    ).ravel()
    hk = np.empty(len(at))
    for start in range(0, len(at), _CHUNK):
        d = dist[at[start : start + _CHUNK]].astype(np.float64)
        hk[start : start + _CHUNK] = np.partition(d, k - 1, axis=1)[:, k - 1]
    return v, u, count, hk

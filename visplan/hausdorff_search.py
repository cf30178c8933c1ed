"""The translation search of the fractional Hausdorff matcher (paper 6.4, :mod:`visplan.vision`).

For a model of ``N`` edge points and an image's edge map, which translations put at least ``K``
model points within ``threshold`` of an edge, with how many, and the ``K``-th smallest distance
``h_K`` there (Huttenlocher, Klanderman and Rucklidge 1993). Exact, computed without the whole
distance transform and without one correlation per frame:

- :func:`_within`: the pixels within ``threshold`` of an edge, a dilation by the exact pixel
  disc (the thresholded Euclidean distance transform, without the distances);
- :func:`_blocks`: a coarse-to-fine search over blocks of translations with exact integer
  bounds (Huttenlocher and Rucklidge's cell decomposition; the top blocks' bounds by one small
  filter, :func:`_bound`), down to 2 x 2 blocks whose translations are a superset of the
  matches, as flat indices in a zero-padded map (no division, no wrap round a row);
- :func:`_exact_blocks`: the exact counts at those translations, four at a time, and ``h_K``
  at those that match when asked (:func:`_distances`, over the window of the matches only);
- :func:`_search`: the three in turn (one full correlation and :func:`_exact` instead in dense
  clutter).

Private to :mod:`visplan.vision` (its public functions check the input). Frames as there:
image pixels ``(x, y)`` = ``(u, v)``, x right, y down; a translation ``(u, v)`` puts model point
``(x, y)`` on pixel ``(x + u, y + v)``; distances [px].
"""

from __future__ import annotations

import dataclasses
import functools
import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import cv2
import numpy as np

from visplan.edge_model import EdgeModel

#: Side [px] of the blocks of translations whose bounds one small correlation gives (a power of
#: two): the pyramid in :func:`_blocks` halves the blocks down to 2 x 2 translations.
_TOP = 4

#: :func:`_search` falls back to one full correlation when the blocks that survive the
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

#: The 3 x 3 square of :func:`_grow` (read-only).
_SQUARE = np.ones((3, 3), np.uint8)
_SQUARE.setflags(write=False)

#: Rows of candidate translations whose distances are ranked at once (bounds the memory used).
_CHUNK = 2048

#: :func:`_distances` makes the first pixels of at most this many translations in Python (a
#: few numpy calls fewer), of more in numpy (the same values).
_FEW = 8

#: Derived data of each model, kept across frames while the model lives: ``{step: _Level}``,
#: ``{(step, width): flat offsets of its cells}``, ``{("quarters", width): _Quarters}`` and
#: ``{("corners", width): _Corners}``
#: (benign if two threads fill one entry at once).
_PYRAMIDS: weakref.WeakKeyDictionary[EdgeModel, dict[object, object]] = weakref.WeakKeyDictionary()

_D = TypeVar("_D")


def _derived(model: EdgeModel, key: object, kind: type[_D], make: Callable[[], _D]) -> _D:
    """The model's entry ``key`` of :data:`_PYRAMIDS`, made by ``make`` on first use."""
    levels = _PYRAMIDS.setdefault(model, {})
    out = levels.get(key)
    if out is None:
        out = levels[key] = make()
    assert isinstance(out, kind)  # each key holds one kind (see _PYRAMIDS)
    return out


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
    matcher needs them only at the few translations that match, see :func:`_distances`).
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
    def make() -> _Level:
        cells, weights = np.unique(model.points // step, axis=0, return_counts=True)
        x, y = cells[:, 0].astype(np.int64), cells[:, 1].astype(np.int64)
        template = np.zeros((int(y.max()) + 1, int(x.max()) + 1), np.uint8)
        template[y, x] = weights  # at most step^2 <= 255 points share a cell
        return _Level(x, y, weights.astype(np.float32), template, template.astype(np.float32))

    return _derived(model, step, _Level, make)


def _grow(m: np.ndarray) -> np.ndarray:
    """``out[y, x]`` = the max of ``m`` over ``[y, y + 2] x [x, x + 2]`` (0 past the edge)."""
    return cv2.dilate(m, _SQUARE, anchor=(0, 0), borderType=cv2.BORDER_CONSTANT, borderValue=0)


def _even_pixels(m: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """``m[:rows:2, :cols:2]`` as a new C-contiguous uint8 map, for a uint8 map ``m`` whose
    rows are contiguous.

    Every other row, read as little-endian 16-bit pairs of pixels cast to uint8 (the cast
    keeps the low byte: the even pixel), 3 times faster than numpy's strided copy of single
    bytes; an odd ``cols`` reads one pixel past it when ``m`` has it (a padded map), else the
    strided copy is made.
    """
    span = cols + (cols & 1)
    if span > m.shape[1] or m.strides[1] != 1:
        return np.ascontiguousarray(m[:rows:2, :cols:2])
    return m[:rows:2, :span].view(np.dtype("<u2")).astype(np.uint8)


def _coarser(s2: np.ndarray, top: int) -> list[np.ndarray]:
    """``[S_2, S_4, ..., S_top]`` from ``S_2``: each map the one before grown by a 3 x 3 max
    anchored at the top-left (:func:`_grow`) and sampled every other pixel, where ``S_s[a, b]``
    is the max of the thresholded map over the ``(2 s - 1)``-square at ``(s a, s b)`` (see
    :func:`_blocks`)."""
    maps = [s2]
    while len(maps) < top.bit_length() - 1:
        rows, cols = maps[-1].shape
        maps.append(_even_pixels(_grow(maps[-1]), rows, cols))
    return maps


def _within_padded(edges: np.ndarray, threshold: float, pad: int) -> np.ndarray:
    """:func:`_within` of a C-contiguous ``(H, W)`` edge map (bool or uint8) in the top-left
    corner of an ``(H + pad, W + pad)`` uint8 map of zeros: the flat indices ``v * (W + pad) +
    u`` of :func:`_blocks` then never wrap round to the next row, and the blocks past the
    last translation read zeros, in bounds, instead of the next row."""
    H, W = edges.shape
    src = edges.view(np.uint8) if edges.dtype == np.bool_ else edges
    out = np.zeros((H + pad, W + pad), np.uint8)
    view = out[:H, :W]
    got = cv2.dilate(
        src, _disc(_limit(threshold)), dst=view, borderType=cv2.BORDER_CONSTANT, borderValue=0
    )
    if got is not view:  # OpenCV wrote elsewhere (it does not, for a view of the right type)
        view[...] = got
    return out


def _union(
    x: np.ndarray, y: np.ndarray, weights: np.ndarray, width: int
) -> tuple[np.ndarray, np.ndarray]:
    """The positions ``(x + du, y + dv)`` for the four shifts ``(dv, du)`` of :data:`_DV`,
    :data:`_DU`, each once, as flat indices ``row * width + column`` (int64, ascending; a
    ``width`` above every ``x + 1``, as a padded map's is, keeps distinct positions apart), and
    the ``(n, 4)`` float32 matrix whose column ``i`` holds, at each position, the weight of
    the point that shift ``i`` brings there (0 if none): ``sum over points of weight *
    m[s + shift_i + point]`` is then ``m[s + positions] @ matrix[:, i]`` for all four shifts
    at once, with one read of each pixel the four share (about half as many at step 2)."""
    sx = (x[None, :] + _DU[:, None]).ravel()
    sy = (y[None, :] + _DV[:, None]).ravel()
    keys, inverse = np.unique(sy * width + sx, return_inverse=True)
    matrix = np.zeros((len(keys), 4), np.float32)
    np.add.at(matrix, (inverse.ravel(), np.repeat(np.arange(4), len(x))), np.tile(weights, 4))
    keys.setflags(write=False)
    matrix.setflags(write=False)
    return keys, matrix


@dataclass(frozen=True)
class _Quarters:
    """The four 2 x 2 quarters of a 4 x 4 block of translations, bounded at step 2 in a padded
    map ``G`` of row stride ``Wp`` (see :func:`_blocks`): quarter ``i``'s bound is
    ``G[t + offsets] @ weights[:, i]`` for the block's first translation ``t``."""

    offsets: np.ndarray  # (n,) int64: 2 ((y + dv) Wp + (x + du)), cells (x, y), quarters (dv, du)
    weights: np.ndarray  # (n, 4) float32: the points of the cell quarter i reads there, or 0
    starts: np.ndarray  # (4,) int64: the quarters' first translations, 2 (dv Wp + du)


def _quarters(model: EdgeModel, width: int) -> _Quarters:
    def make() -> _Quarters:
        lv = _level(model, 2)
        cells, weights = _union(lv.x, lv.y, lv.weights, width)
        return _Quarters(2 * cells, weights, 2 * (_DV * width + _DU))

    return _derived(model, ("quarters", width), _Quarters, make)


@dataclass(frozen=True)
class _Corners:
    """The four translations of a 2 x 2 block, counted in a map of row stride ``Wp`` (see
    :func:`_exact_blocks`): the count at corner ``i`` is ``near[t + offsets] @ hits[:, i]``
    for the block's first translation ``t``."""

    offsets: np.ndarray  # (n,) int64: (y + dv) Wp + (x + du), points (x, y), corners (dv, du)
    hits: np.ndarray  # (n, 4) float32: 1 where corner i puts a model point, else 0
    corners: np.ndarray  # (4,) int64: the corners' translations from the first, dv Wp + du


def _corners(model: EdgeModel, width: int) -> _Corners:
    def make() -> _Corners:
        lv = _level(model, 1)
        points, hits = _union(lv.x, lv.y, lv.weights, width)
        return _Corners(points, hits, _DV * width + _DU)

    return _derived(model, ("corners", width), _Corners, make)


@functools.lru_cache(maxsize=16)
def _valid(rows: int, width: int, nv: int, nu: int) -> np.ndarray:
    """Flat bool map over a ``rows x width`` padded map: True at the translations ``(v, u)``,
    ``v < nv`` and ``u < nu``, that keep the model inside the image (read-only)."""
    out = np.zeros((rows, width), bool)
    out[:nv, :nu] = True
    flat = out.ravel()
    flat.setflags(write=False)
    return flat


def _blocks(
    nearp: np.ndarray, shape: tuple[int, int], model: EdgeModel, k: int, top: int
) -> np.ndarray | None:
    """The 2 x 2 blocks of translations that may hold one with at least ``k`` model points on
    the thresholded map, as the flat index ``v * Wp + u`` of each block's first translation
    (int64, no set order) in ``nearp``, the map of :func:`_within_padded` of an image of
    ``shape`` ``(H, W)`` padded by ``top`` (a power of two, at least 2; ``Wp = W + top``):
    their translations inside (``v < H - h + 1``, ``u < W - w + 1``) are a superset of those
    with ``k`` points, which :func:`_exact_blocks` counts exactly. None when the gathers would
    cost more than one full correlation (dense clutter, :data:`_GATHER_BUDGET`).

    A branch-and-bound over blocks of translations (Huttenlocher and Rucklidge's
    coarse-to-fine search, with exact integer bounds). Write a model point as ``p = s q + r``
    with its cell ``q = p // s`` and ``0 <= r < s``. For every translation ``t = s J + d``
    (``0 <= d < s``) of the ``s x s`` block ``J``, ``t + p = s (J + q) + (d + r)`` with
    ``0 <= d + r <= 2 s - 2``, so ``near[t + p] <= S_s[J + q]``, where ``S_s[a, b]`` is the
    max of ``near`` over the ``(2 s - 1)``-square ``[s a, s a + 2 s - 2] x [s b, s b + 2 s -
    2]`` (0 past the edge). Summed over the points, ``count(t) <= sum over cells q of
    weight(q) S_s[J + q]`` for the whole block. ``S_1 = near``; each ``S_2s`` comes from
    ``S_s`` by a 3 x 3 max anchored at the top-left (:func:`_grow`) sampled every other pixel
    (the three squares of side ``2 s - 1`` at ``s a``, ``s (a + 1)``, ``s (a + 2)`` cover the
    square of side ``4 s - 1`` at ``2 s (a / 2)``). At the top step the bound of every block
    is one small correlation (:func:`_bound`, ``top^2`` times fewer pixels than the full
    correlation); a block whose bound reaches ``k`` is split in four and its quarters bounded
    at step ``s / 2`` by gathering ``S_{s/2}`` at their cells, and so on down to blocks of
    2 x 2 translations, the result. A translation with ``k`` points has every block around it
    bounded by at least ``k``, so none is lost; the bounds are sums of small integers (float32
    sums exact, and the correlation's rounding is below 0.5).

    The last gather (step 2) is made in the padded full-size map ``G = _grow(nearp)``, where
    ``S_2[a, b] = G[2 a, 2 b]``: a quarter starting at translation ``(v, u)`` reads
    ``G[v + 2 y, u + 2 x]`` for its cells ``(x, y)``, at flat index ``(v Wp + u) + 2 (y Wp +
    x)``, so its index is its first translation's plus a fixed offset per cell, and the
    quarters come out as flat indices with no division. The four quarters of a block are
    bounded together from one read of the pixels their cells share (:func:`_union`: 296
    pixels instead of 576 for LILY at 2.5 m). Quarters past the last translation are bounded
    too (they read the zeros of the pad: every index stays within ``H + top - 3`` rows and
    ``W + top - 3`` columns) and their translations are dropped by :func:`_exact_blocks`; a
    quarter with a translation inside reads only the image.
    """
    H, W = shape
    Wp = nearp.shape[1]
    w, h = model.size
    nv, nu = H - h + 1, W - w + 1
    budget = _GATHER_BUDGET * nv * nu
    grown = _grow(nearp)  # S_2 is its even pixels in the image
    maps = _coarser(_even_pixels(grown, H, W), top)  # S_2, S_4, ..., S_top
    bound = _bound(maps[-1], _level(model, top))
    over = bound[: -(-nv // top), : -(-nu // top)] >= k - 0.5
    if top <= 4:  # the blocks' first translations, by one lookup
        t: np.ndarray | None = _starts(over.shape, top, Wp)[over]
    else:
        bj, bi = np.nonzero(over)
        t = _blocks_of_four(maps, model, k, bj, bi, top, (nv, nu), budget, Wp)
    if t is None:
        return None
    if top > 2:  # the quarters of the blocks of 4 x 4, bounded in the padded full-size map
        q = _quarters(model, Wp)
        if len(t) * len(q.offsets) > budget:
            return None
        gathered = grown.ravel()[t[:, None] + q.offsets[None, :]]
        keep = gathered.astype(np.float32) @ q.weights >= k - 0.5
        t = (t[:, None] + q.starts[None, :])[keep]
    if len(t) * len(_corners(model, Wp).offsets) > budget:
        return None
    return t


def _blocks_of_four(
    maps: list[np.ndarray],
    model: EdgeModel,
    k: int,
    bj: np.ndarray,
    bi: np.ndarray,
    top: int,
    size: tuple[int, int],
    budget: float,
    width: int,
) -> np.ndarray | None:
    """The blocks of 4 x 4 translations inside the blocks ``(bj, bi)`` of ``top x top``
    (``top`` at least 8) whose bounds reach ``k``, as their first translations' flat indices
    in a map of row stride ``width``; by the steps of :func:`_blocks` on the sampled
    maps ``[S_2, S_4, ..., S_top]``, blocks as (row, column). None past the ``budget``."""
    nv, nu = size
    step = top
    while step > 4:
        step //= 2
        # The four quarters of each block left, those that start on a translation.
        bj, bi = (2 * bj[:, None] + _DV).ravel(), (2 * bi[:, None] + _DU).ravel()
        inside = (bj * step < nv) & (bi * step < nu)
        bj, bi = bj[inside], bi[inside]
        lv = _level(model, step)
        if len(bj) * len(lv.x) > budget:
            return None  # dense clutter: one full correlation costs less than the gathers
        sampled = maps[step.bit_length() - 2]
        cols = sampled.shape[1]
        at = (bj * cols + bi)[:, None] + _offsets(model, step, cols)[None, :]
        keep = sampled.ravel()[at].astype(np.float32) @ lv.weights >= k - 0.5
        bj, bi = bj[keep], bi[keep]
    return bj * (4 * width) + bi * 4


@functools.lru_cache(maxsize=16)
def _starts(shape: tuple[int, int], step: int, width: int) -> np.ndarray:
    """``out[J]``: the first translation of the ``step x step`` block ``J``, as a flat index
    in a map of row stride ``width`` (int64, read-only)."""
    rows, cols = shape
    out = (step * width * np.arange(rows))[:, None] + (step * np.arange(cols))[None, :]
    out.setflags(write=False)
    return out


def _offsets(model: EdgeModel, step: int, width: int) -> np.ndarray:
    """Flat offsets of the model's cells at ``step`` in a map ``width`` px wide sampled every
    ``step`` pixels (at step 1: of its points in the image); kept across frames."""

    def make() -> np.ndarray:
        lv = _level(model, step)
        return lv.y * width + lv.x

    return _derived(model, (step, width), np.ndarray, make)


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


def _search(
    edges: np.ndarray, model: EdgeModel, k: int, threshold: float, top: int | None = None
) -> _Found:
    """Every translation ``(v, u)`` keeping the model inside the C-contiguous bool edge map
    ``edges`` with at least ``k`` model points within ``threshold`` [px] of an edge, with its
    count, and ``h_K`` on demand (:class:`_Found`).

    The translations that may match come from :func:`_blocks` (``top``, by default
    :data:`_TOP`, the side of its top blocks) and are counted by :func:`_exact_blocks`;
    ``top=1``, or dense clutter, bounds every translation by one full correlation instead and
    counts those that may match by :func:`_exact` (the same matches).
    """
    top = _TOP if top is None else top
    H, W = edges.shape
    nearp = _within_padded(edges, threshold, max(top, 1))
    blocks = _blocks(nearp, (H, W), model, k, top) if top > 1 else None
    if blocks is not None:
        return _exact_blocks(nearp, edges, model, k, _limit(threshold), blocks)
    # top == 1, or dense clutter
    ok = _correlate(nearp[:H, :W], model.mask(), exact=False) >= k - 1.5
    v, u = np.nonzero(ok)
    return _exact(nearp, edges, model, k, _limit(threshold), v * nearp.shape[1] + u)


@functools.lru_cache(maxsize=8)
def _squared_levels(limit: int) -> tuple[int, ...]:
    """The squared lengths ``dx^2 + dy^2 <= limit`` of integer offsets, ascending."""
    r = math.isqrt(limit)
    lengths = {dx * dx + dy * dy for dx in range(r + 1) for dy in range(r + 1)}
    return tuple(sorted(x for x in lengths if x <= limit))


@functools.lru_cache(maxsize=8)
def _lengths_by_code(limit: int) -> np.ndarray:
    """``out[c]`` [px] for a code ``c >= 1`` of :func:`_distances`: the length of the
    ``c``-th largest squared length up to ``limit``, as the distance transform's float32 value,
    in float64 (``out[0]``, beyond the threshold, is inf; read-only)."""
    levels = _squared_levels(limit)
    out = np.sqrt(np.array([np.inf, *levels[::-1]])).astype(np.float32).astype(np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class _Found:
    """Matching translations ``(v, u)`` (int64 arrays) with their exact ``count`` of model
    points within the threshold, whose ``h_K`` is computed on demand (:meth:`distances`):
    :func:`visplan.vision.locate` needs it only where it decides a group's best."""

    v: np.ndarray
    u: np.ndarray
    count: np.ndarray  # int64
    edges: np.ndarray  # bool (H, W)
    model: EdgeModel
    k: int
    limit: int

    def subset(self, keep: np.ndarray) -> _Found:
        """The matches selected by ``keep`` (a bool mask or indices)."""
        return dataclasses.replace(self, v=self.v[keep], u=self.u[keep], count=self.count[keep])

    def distances(self, index: np.ndarray | None = None) -> np.ndarray:
        """``h_K`` [px] (float64) at every match, or at the matches ``index`` (int array)."""
        v, u = (self.v, self.u) if index is None else (self.v[index], self.u[index])
        return _distances(self.edges, self.model, self.k, self.limit, v, u)


def _exact(
    near: np.ndarray,
    edges: np.ndarray,
    model: EdgeModel,
    k: int,
    limit: int,
    t: np.ndarray,
) -> _Found:
    """Those of the translations ``t`` (flat indices ``v * Wn + u`` in the C-contiguous uint8
    0/1 map ``near`` of row stride ``Wn``, every one keeping the model inside the image) with
    at least ``k`` model points on ``near``, the pixels within ``sqrt(limit)`` of an edge of
    ``edges`` (bool ``(H, W)``, in ``near``'s top-left corner): the counts exact (one gather
    of ``near``), ``h_K`` by :func:`_distances` when asked."""
    width = near.shape[1]
    n = model.n_points
    at = t[:, None] + _offsets(model, 1, width)[None, :]
    # A sum of n values of 0/1: uint16 holds it up to 65,535 points, and is summed faster.
    total = np.uint16 if n < 1 << 16 else np.int64
    count = near.ravel()[at].sum(axis=1, dtype=total)
    keep = count >= k
    v, u = np.divmod(t[keep], width)
    return _Found(v, u, count[keep].astype(np.int64), edges, model, k, limit)


def _exact_blocks(
    near: np.ndarray,
    edges: np.ndarray,
    model: EdgeModel,
    k: int,
    limit: int,
    blocks: np.ndarray,
) -> _Found:
    """:func:`_exact` at the translations inside of the 2 x 2 blocks of translations whose
    first translations are ``blocks`` (flat indices in ``near``, as :func:`_blocks` gives
    them; every index the model's points reach from them inside ``near``).

    The four translations of a block are counted together from one read of the pixels their
    points share (:func:`_union`: 366 instead of 708 for LILY at 4 m, 578 at 2.5 m) and one
    product with the points' 0/1 matrix (float32 sums of at most ``N < 2^24`` ones, exact);
    the translations past the last one inside are dropped by one lookup (:func:`_valid`).
    """
    H, W = edges.shape
    w, h = model.size
    width = near.shape[1]
    c = _corners(model, width)
    assert model.n_points < 1 << 24, "float32 counts exact"
    count = near.ravel()[blocks[:, None] + c.offsets[None, :]].astype(np.float32) @ c.hits
    t = blocks[:, None] + c.corners[None, :]
    keep = (count >= k - 0.5) & _valid(near.shape[0], width, H - h + 1, W - w + 1)[t]
    v, u = np.divmod(t[keep], width)
    return _Found(v, u, count[keep].astype(np.int64), edges, model, k, limit)


@functools.lru_cache(maxsize=8)
def _code_filter(limit: int) -> tuple[np.ndarray, np.ndarray, type]:
    """``(kernel, weights, dtype)`` of the code sum of :func:`_distances`, for at most 8
    squared lengths up to ``limit``: ``weights[c - 1]`` (int64, ascending) is the weight of
    code ``c``, given to the offsets of the ``c``-th largest squared length, each weight one
    more than the most the lower codes can add up to (so the sum at a pixel names its largest
    code); ``kernel`` (float32, read-only) holds them by offset; ``dtype`` is the smallest
    that holds every sum exactly (uint8 up to a 2 px threshold, uint16 up to 3.1 px, float32
    below 2^24: the sums are integers, exact in float32)."""
    r = math.isqrt(limit)
    offsets = np.arange(-r, r + 1)
    lengths = offsets[:, None] ** 2 + offsets[None, :] ** 2
    kernel = np.zeros(lengths.shape, np.float32)
    weights = []
    most = 0  # the largest sum of the codes so far
    for level in _squared_levels(limit)[::-1]:
        weight = most + 1
        weights.append(weight)
        kernel[lengths == level] = weight
        most += int((lengths == level).sum()) * weight
    assert most < 1 << 24, "float32 sums exact"
    dtype = np.uint8 if most < 1 << 8 else np.uint16 if most < 1 << 16 else np.float32
    kernel.setflags(write=False)
    return kernel, np.array(weights, np.int64), dtype


def _distances(
    edges: np.ndarray,
    model: EdgeModel,
    k: int,
    limit: int,
    v: np.ndarray,
    u: np.ndarray,
) -> np.ndarray:
    """``h_K`` [px] at the translations ``(v, u)``, each with at least ``k`` model points
    within ``sqrt(limit)`` of an edge of ``edges`` (bool ``(H, W)``), as float32
    ``cv2.distanceTransform`` values (``DIST_MASK_PRECISE`` gives exactly ``sqrt`` of the
    integer squared distance, rounded to float32), in float64.

    Only the window the translations' points lie in is used, and ``r = isqrt(limit)`` pixels
    more each side (edges farther than the threshold from a point do not matter). The *code*
    of a pixel is how many of the squared lengths ``l <= limit`` of integer offsets reach an
    edge from it; ``h_K^2`` is the length of the K-th largest code over a translation's points
    (points beyond the threshold have code 0, which cannot move the K-th largest when ``k``
    points are within; codes are small integers, so a stable sort of them is a radix sort).
    The codes of the window come from one weighted sum over the disc (``cv2.filter2D`` with
    :func:`_code_filter`'s kernel): each weight exceeds what all lower codes can add up to, so
    the sum is at least the weight of the pixel's largest code and below the next, and the
    sums rank the points as their codes do; the K-th largest sum's code is found by a binary
    search of the weights. (Reading the codes point by point, the disc around each point
    gathered, cost as much even for one translation: 41 against 39 us after Canny.) With more
    than 8 squared lengths (thresholds from ``sqrt(13) = 3.61`` px on), ``h_K`` comes from a
    distance transform of the window instead.
    """
    if len(v) == 0:
        return np.zeros(0)
    H, W = edges.shape
    w, h = model.size
    n = model.n_points
    r = math.isqrt(limit)
    rows, cols = v.tolist(), u.tolist()
    a0, a1 = max(0, min(rows) - r), min(H, max(rows) + h + r)
    c0, c1 = max(0, min(cols) - r), min(W, max(cols) + w + r)
    window = edges[a0:a1, c0:c1].view(np.uint8)
    width = c1 - c0
    # The points' flat offsets in the window: kept for the usual width, one column of
    # translations away from the image's sides (w + 2 r), else made here; the translations'
    # first pixels from Python ints when they are few (fewer numpy calls).
    if width == w + 2 * r:
        offsets = _offsets(model, 1, width)
    else:
        lv = _level(model, 1)
        offsets = lv.y * width + lv.x
    if len(rows) <= _FEW:
        starts = [(row - a0) * width + (col - c0) for row, col in zip(rows, cols, strict=True)]
        at = np.array(starts, np.int64)[:, None] + offsets[None, :]
    else:
        at = ((v - a0) * width + (u - c0))[:, None] + offsets[None, :]
    if len(_squared_levels(limit)) <= 8:
        kernel, weights, dtype = _code_filter(limit)
        # In float32, the filter's fastest depth here; gathered, the sums are cast to the
        # small integers they are, which a stable sort ranks by radix.
        sums = cv2.filter2D(window.astype(np.float32), -1, kernel, borderType=cv2.BORDER_CONSTANT)
        kth = np.sort(sums.ravel()[at].astype(dtype), axis=1, kind="stable")[:, n - k]
        return _lengths_by_code(limit)[np.searchsorted(weights, kth, side="right")]
    dist = cv2.distanceTransform(
        np.where(window, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
    ).ravel()
    hk = np.empty(len(at))
    for start in range(0, len(at), _CHUNK):
        d = dist[at[start : start + _CHUNK]].astype(np.float64)
        hk[start : start + _CHUNK] = np.partition(d, k - 1, axis=1)[:, k - 1]
    return hk

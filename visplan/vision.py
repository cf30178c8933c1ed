"""Locating the target in camera images: Canny edges and fractional Hausdorff matching (paper 6.4).

The paper's vision loop, in its own words:

    "We first built a calibrated visual model of LILY. We used the Panasonic CCD camera mounted
    on TOMMY to take a picture of LILY from a known fixed distance (4 m). We then computed the
    intensity edges for that image using an implementation of Canny's edge detection algorithm
    ... We did not alter the intensity edges that Canny's algorithm output ... the model edges
    are scaled to the expected size of LILY's image as seen from this configuration, using the
    fact that the image size is inversely proportional to the distance." Then, until a match is
    found: 1. grab a frame; 2. crop it, keeping only the portion of the image where LILY is
    expected to be; 3. compute intensity edges for the cropped image; 4. run the matcher.
    "The particular matcher used here is a translation-only matcher that uses a fractional
    measure of the Hausdorff distance ... A match occurs when the Hausdorff distance of a
    certain fraction of the points is below some specified threshold. All translations of the
    model that fit the image are returned."

Here:

- :func:`intensity_edges` (Canny), :func:`build_model` (an :class:`EdgeModel` from one image at
  a known distance), :func:`scale_model` (size inversely proportional to distance), in
  :mod:`visplan.edge_model` and importable from here;
- :func:`find_matches`: the translation-only partial Hausdorff matcher of Huttenlocher,
  Klanderman and Rucklidge (1993). For a translation ``t`` of the model point set ``M`` (``N``
  points) over the image edge set ``I``, the *forward partial distance* is
  ``h_K(t) = K-th smallest over m in M of min over i in I of |m + t - i|`` with
  ``K = ceil(fraction * N)``; ``t`` is a match when ``h_K(t) <= threshold``, that is, when at
  least ``K`` translated model points lie within ``threshold`` of an image edge. Computed for
  every translation at once: the Euclidean distance transform of the image edges, thresholded,
  correlated with the model's point image. An optional *reverse* check (the fraction of the
  image edge points inside the translated model's box that lie within ``threshold`` of a model
  point) rejects translations where the model only fits inside clutter;
- :func:`group_matches`: adjacent matching translations are one sighting (a
  :class:`Detection`, its best translation and the pixel its anchor lands on);
- :func:`expected_box` and :func:`crop_to_expected` (step 2), :func:`locate` (steps 2-4 on
  one frame) and :func:`bearing_of` (the rotational correction that centres the target: "An
  estimated value for the focal length of the camera was used to perform a rotation").

Pure numpy and OpenCV (``cv2.Canny``, ``cv2.distanceTransform``, ``cv2.matchTemplate``).

Frames and units: image pixel coordinates ``(x, y)`` (also written ``(u, v)``) with x to the
right and y down; integer coordinates name pixels (column, row), continuous ones treat pixel
``(i, j)`` as covering ``[i, i+1) x [j, j+1)`` (as :mod:`sim.sensors` does), so the centre of
pixel ``(i, j)`` is ``(i + 0.5, j + 0.5)``. Boxes are ``(x0, y0, x1, y1)``, half-open
``[x0, x1) x [y0, y1)``. Distances in the scene are metres, angles radians.
"""

from __future__ import annotations

import functools
import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from visplan.edge_model import (
    EdgeModel,
    _box,
    _edge_map,
    _image,
    _number,
    build_model,
    foreground_mask,
    intensity_edges,
    scale_model,
)
from visplan.errors import VisionError

__all__ = [
    "Detection",
    "EdgeModel",
    "Match",
    "bearing_of",
    "build_model",
    "crop_to_expected",
    "expected_box",
    "find_matches",
    "foreground_mask",
    "group_matches",
    "intensity_edges",
    "locate",
    "scale_model",
]

#: Side [px] of the blocks of translations that the one coarse correlation bounds (a power of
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

#: Rows of candidate translations whose distances are ranked at once (bounds the memory used).
_CHUNK = 2048

#: Derived data of each model, kept across frames: {step: (x, y, weights, coarse template)}.
_PYRAMIDS: weakref.WeakKeyDictionary[EdgeModel, dict[object, _Level | np.ndarray]] = (
    weakref.WeakKeyDictionary()
)


# -- matching ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Match:
    """One translation of the model that fits the image.

    Attributes
    ----------
    u, v : int
        Translation [px]: model point ``(x, y)`` lands on image pixel ``(x + u, y + v)``.
    fraction : float
        Fraction of the model's points within ``threshold`` of an image edge point.
    distance : float
        The forward partial Hausdorff distance ``h_K`` [px] at this translation.
    reverse : float or None
        Fraction of the image edge points in :attr:`box` within ``threshold`` of a model
        point (None when the reverse check was not asked for).
    box : tuple of int
        The translated model box ``(x0, y0, x1, y1)`` in the image [px].
    centre : tuple of float
        Where the model's anchor lands in the image (continuous pixel coordinates).
    """

    u: int
    v: int
    fraction: float
    distance: float
    reverse: float | None
    box: tuple[int, int, int, int]
    centre: tuple[float, float]

    def _shifted(self, dx: int, dy: int) -> Match:
        x0, y0, x1, y1 = self.box
        # Built directly, not with dataclasses.replace: locate shifts every match it returns.
        return Match(
            self.u + dx,
            self.v + dy,
            self.fraction,
            self.distance,
            self.reverse,
            (x0 + dx, y0 + dy, x1 + dx, y1 + dy),
            (self.centre[0] + dx, self.centre[1] + dy),
        )


def _rank(match: Match) -> tuple[float, float, float, int, int]:
    """Sort key, best first: most points within threshold, smallest h_K, best reverse."""
    rev = -1.0 if match.reverse is None else match.reverse
    return (-match.fraction, match.distance, -rev, match.v, match.u)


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


def _distances(edges: np.ndarray, window: tuple[int, int, int, int], margin: int) -> np.ndarray:
    """Exact Euclidean distance [px] to the nearest edge pixel over ``window`` ``(v0, v1, u0,
    u1)`` of ``edges``, correct wherever it is at most ``margin`` (edges up to ``margin``
    outside the window are included); returned as the window's ``(v1 - v0, u1 - u0)`` array."""
    v0, v1, u0, u1 = window
    h, w = edges.shape
    a0, a1 = max(0, v0 - margin), min(h, v1 + margin)
    b0, b1 = max(0, u0 - margin), min(w, u1 + margin)
    part = edges[a0:a1, b0:b1]
    dist = cv2.distanceTransform(
        np.where(part, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
    )
    return dist[v0 - a0 : v1 - a0, u0 - b0 : u1 - b0]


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


def _level(model: EdgeModel, step: int) -> _Level:
    levels = _PYRAMIDS.setdefault(model, {})
    if step not in levels:
        cells, weights = np.unique(model.points // step, axis=0, return_counts=True)
        x, y = cells[:, 0].astype(np.int64), cells[:, 1].astype(np.int64)
        template = np.zeros((int(y.max()) + 1, int(x.max()) + 1), np.uint8)
        template[y, x] = weights  # at most step^2 <= 255 points share a cell
        levels[step] = _Level(x, y, weights.astype(np.float32), template)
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
    square = np.ones((3, 3), np.uint8)
    for _ in range(top.bit_length() - 1):
        grown = cv2.dilate(
            maps[-1], square, anchor=(0, 0), borderType=cv2.BORDER_CONSTANT, borderValue=0
        )
        maps.append(np.ascontiguousarray(grown[::2, ::2]))
    return maps


def _candidates(near: np.ndarray, model: EdgeModel, k: int, top: int = _TOP) -> np.ndarray:
    """The translations, as flat pixel indices ``v W + u`` (int64, no set order), that may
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
    W = near.shape[1]
    found = _pyramid(near, model, k, top) if top > 1 else None
    if found is None:  # top == 1, or dense clutter
        ok = _correlate(near, model.mask(), exact=False) >= k - 1.5
        v, u = np.divmod(np.flatnonzero(ok), ok.shape[1])
        found = v * W + u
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


def _pyramid(near: np.ndarray, model: EdgeModel, k: int, top: int) -> np.ndarray | None:
    """The translations (flat pixel indices ``v W + u``) whose bound at step 1 (see
    :func:`_candidates`) is still to be checked, or None when the gathers would cost more than
    one full correlation."""
    H, W = near.shape
    w, h = model.size
    nv, nu = H - h + 1, W - w + 1
    maps = _sampled_maps(near, top)
    bound = cv2.matchTemplate(maps[-1], _level(model, top).template, cv2.TM_CCORR)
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
    return bj * W + bi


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
    found: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(v, u, count, h_K)`` at the translations of ``found`` (flat indices, from
    :func:`_candidates`) with at least ``k`` model points within ``threshold`` of an edge:
    ``count`` exact, ``h_K`` [px] as float32 ``cv2.distanceTransform`` values
    (``DIST_MASK_PRECISE`` gives exactly ``sqrt`` of the integer squared distance, rounded to
    float32), in float64. ``edges`` (bool) and ``near`` (:func:`_within`) are C-contiguous.

    Only the rows the translations' points lie on are used, and ``r = floor(threshold)`` more
    each side (edges farther than ``threshold`` from a point do not matter), in full width, so
    that an offset there is the same as in the image. Over them a *code* counts, at each
    pixel, how many of the squared lengths ``l <= threshold^2`` of integer offsets reach an
    edge (a dilation by the disc of squared radius ``l`` each, :func:`_within`; the discs are
    nested, the largest is ``near``): a point is within the threshold when its code is not 0,
    and ``h_K^2`` is the length of the K-th largest code over a translation's points (points
    beyond the threshold have code 0, which cannot move the K-th largest when ``k`` points are
    within). One gather gives both. With more than 8 such lengths (thresholds from
    ``sqrt(13) = 3.61`` px on), the count comes from ``near`` and ``h_K`` from a distance
    transform of those rows instead.
    """
    H, W = edges.shape
    limit = _limit(threshold)
    r = math.isqrt(limit)
    levels = _squared_levels(limit)
    v, u = np.divmod(found, W)
    if len(v) == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, np.zeros(0)
    a0, a1 = max(0, int(v.min()) - r), min(H, int(v.max()) + model.size[1] + r)
    band = edges[a0:a1].view(np.uint8)
    at = ((v - a0) * W + u)[:, None] + _offsets(model, 1, W)[None, :]
    n = model.n_points
    if len(levels) <= 8:
        code = band.copy()
        for level in levels[1:-1]:
            code += _within(band, math.sqrt(level))
        if len(levels) > 1:
            code += near[a0:a1]
        got = code.ravel()[at]
        count = np.count_nonzero(got, axis=1)
        keep = count >= k
        kth = np.partition(got[keep], n - k, axis=1)[:, n - k]
        return v[keep], u[keep], count[keep], _lengths_by_code(limit)[kth]
    count = near[a0:a1].ravel()[at].sum(axis=1, dtype=np.int64)
    keep = count >= k
    at = at[keep]
    dist = cv2.distanceTransform(
        np.where(band, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
    ).ravel()
    hk = np.empty(len(at))
    for start in range(0, len(at), _CHUNK):
        d = dist[at[start : start + _CHUNK]].astype(np.float64)
        hk[start : start + _CHUNK] = np.partition(d, k - 1, axis=1)[:, k - 1]
    return v[keep], u[keep], count[keep], hk


def _match_arrays(
    edges: np.ndarray,
    model: EdgeModel,
    fraction: float,
    threshold: float,
    reverse_fraction: float | None,
    top: int = _TOP,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The matches of :func:`find_matches` as arrays ``(v, u, count, h_K, reverse)`` over a
    bool edge map that holds the model's box, in no set order (``reverse`` None unless asked).

    The translations that may match come from :func:`_candidates` on the thresholded map (a
    dilation, :func:`_within`); their counts and ``h_K`` from :func:`_counts_and_distances`;
    the reverse fraction is computed at the matches alone.
    """
    edges = np.ascontiguousarray(edges)
    W = edges.shape[1]
    w, h = model.size
    k = max(1, math.ceil(fraction * model.n_points - 1e-9))
    near = _within(edges, threshold)
    found = _candidates(near, model, k, top)
    v, u, count, hk = _counts_and_distances(edges, near, model, k, threshold, found)
    rev = None
    if reverse_fraction is not None:
        e8 = edges.view(np.uint8)
        integral = cv2.integral(e8).astype(np.int64)  # [r, c]: edge pixels above-left of (r, c)
        inside = integral[v + h, u + w] - integral[v, u + w] - integral[v + h, u] + integral[v, u]
        ys, xs = np.nonzero(_within(model.mask(), threshold))
        at = (v * W + u)[:, None] + (ys.astype(np.int64) * W + xs)[None, :]
        close = e8.ravel()[at].sum(axis=1, dtype=np.int64)
        rev = np.where(inside > 0, close / np.maximum(inside, 1), 1.0)
        keep = rev >= reverse_fraction - 1e-12
        v, u, count, hk, rev = v[keep], u[keep], count[keep], hk[keep], rev[keep]
    return v, u, count, hk, rev


def _arguments(
    model: object,
    fraction: object,
    threshold: object,
    reverse_fraction: object,
    what: str,
) -> tuple[float, float, float | None]:
    """The matcher's checked arguments ``(fraction, threshold, reverse_fraction)``."""
    if not isinstance(model, EdgeModel):
        raise VisionError(f"{what}: expected an EdgeModel, got {type(model).__name__}")
    f = _number(fraction, f"{what}: fraction", low=0.0, high=1.0, low_open=True)
    t = _number(threshold, f"{what}: threshold", low=0.0)
    rf = None
    if reverse_fraction is not None:
        rf = _number(
            reverse_fraction, f"{what}: reverse_fraction", low=0.0, high=1.0, low_open=True
        )
    return f, t, rf


def find_matches(
    edges: np.ndarray,
    model: EdgeModel,
    *,
    fraction: float = 0.8,
    threshold: float = 2.0,
    reverse_fraction: float | None = None,
    roi: Sequence[float] | None = None,
) -> list[Match]:
    """Every translation of the model that fits the edge image (paper 6.4).

    Translation-only fractional Hausdorff matching (Huttenlocher, Klanderman and Rucklidge):
    with ``N`` model points and ``K = ceil(fraction * N)``, translation ``(u, v)`` matches when
    the K-th smallest distance from a translated model point to the nearest image edge pixel
    is at most ``threshold`` (equivalently: at least a ``fraction`` of the model's points lie
    within ``threshold`` of an edge). Translations are those that keep the model's box inside
    the image (or inside ``roi``).

    Parameters
    ----------
    edges : numpy.ndarray
        ``(H, W)`` edge map, bool or integer (nonzero = edge), e.g. :func:`intensity_edges`.
    model : EdgeModel
        The (scaled) model.
    fraction : float
        In (0, 1].
    threshold : float
        Largest distance [px] counted as a fit, >= 0.
    reverse_fraction : float, optional
        In (0, 1]: also require that at least this fraction of the image edge pixels inside
        the translated model's box lie within ``threshold`` of a model point (a box with no
        edge pixels passes). Rejects a model that fits inside dense clutter.
        A model larger than the image (or ``roi``) has no translation, hence no match.
    roi : (x0, y0, x1, y1), optional
        Search only here: image edges outside are ignored and the model's box must lie inside.

    Returns
    -------
    list of Match
        In image coordinates, best first (largest fraction, then smallest ``h_K``).

    Raises
    ------
    VisionError
        Bad input.

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[0, 0], [1, 0], [2, 0], [0, 1], [0, 2]])  # (x, y) pixels of an L
    >>> model = EdgeModel(L, 4.0, (3, 3), (0.5, 0.5))
    >>> img = np.zeros((10, 10), bool); img[4, 5:8] = True; img[5:7, 5] = True
    >>> [(m.u, m.v, m.fraction) for m in find_matches(img, model, fraction=1.0, threshold=0.0)]
    [(5, 4, 1.0)]
    """
    e = _edge_map(edges, "find_matches: edges")
    f, t, rf = _arguments(model, fraction, threshold, reverse_fraction, "find_matches")
    x0, y0, x1, y1 = (
        (0, 0, e.shape[1], e.shape[0]) if roi is None else _box(roi, "find_matches: roi", e.shape)
    )
    sub = e[y0:y1, x0:x1]
    w, h = model.size
    if w > sub.shape[1] or h > sub.shape[0] or not sub.any():
        return []
    vs, us, counts, hks, revs = _match_arrays(sub, model, f, t, rf)
    n = model.n_points
    ax, ay = model.anchor
    out: list[Match] = []
    rev_list = [None] * len(vs) if revs is None else revs.tolist()
    for v, u, c, hk, rev in zip(
        vs.tolist(), us.tolist(), counts.tolist(), hks.tolist(), rev_list, strict=True
    ):
        out.append(
            Match(
                u + x0,
                v + y0,
                c / n,
                hk,
                rev,
                (u + x0, v + y0, u + x0 + w, v + y0 + h),
                (u + x0 + ax, v + y0 + ay),
            )
        )
    out.sort(key=_rank)
    return out


@dataclass(frozen=True)
class Detection:
    """One sighting: a group of adjacent matching translations (8-connected).

    Attributes
    ----------
    best : Match
        Its best translation (largest fraction, then smallest ``h_K``).
    n_translations : int
        How many translations the group has.
    extent : tuple of int
        ``(u0, v0, u1, v1)``: the smallest half-open range of translations holding the group.
    """

    best: Match
    n_translations: int
    extent: tuple[int, int, int, int]

    @property
    def centre(self) -> tuple[float, float]:
        """Where the target's reference point (the model's anchor) is seen [px]."""
        return self.best.centre

    @property
    def box(self) -> tuple[int, int, int, int]:
        """The best translation's model box in the image [px]."""
        return self.best.box


def group_matches(matches: Sequence[Match]) -> list[Detection]:
    """Group 8-adjacent matching translations into detections, best first.

    Examples
    --------
    >>> ms = [Match(u, 0, fr, 1.0, None, (u, 0, u + 3, 3), (u + 1.5, 1.5))
    ...       for u, fr in ((0, 0.9), (1, 0.95), (5, 0.85))]
    >>> [(d.best.u, d.n_translations, d.extent) for d in group_matches(ms)]
    [(1, 2, (0, 0, 2, 1)), (5, 1, (5, 0, 6, 1))]
    """
    by_t: dict[tuple[int, int], Match] = {}
    for m in matches:
        if not isinstance(m, Match):
            raise VisionError(f"group_matches: expected Match objects, got {type(m).__name__}")
        by_t[(m.u, m.v)] = m
    seen: set[tuple[int, int]] = set()
    out: list[Detection] = []
    for start in sorted(by_t, key=lambda t: (t[1], t[0])):
        if start in seen:
            continue
        seen.add(start)
        stack, group = [start], []
        while stack:
            u, v = stack.pop()
            group.append(by_t[(u, v)])
            for du in (-1, 0, 1):
                for dv in (-1, 0, 1):
                    q = (u + du, v + dv)
                    if q in by_t and q not in seen:
                        seen.add(q)
                        stack.append(q)
        us = [m.u for m in group]
        vs = [m.v for m in group]
        best = min(group, key=_rank)
        out.append(Detection(best, len(group), (min(us), min(vs), max(us) + 1, max(vs) + 1)))
    out.sort(key=lambda d: _rank(d.best))
    return out


# -- the loop's other steps --------------------------------------------------------------------


def expected_box(
    points: Sequence[Sequence[float]], *, margin: float = 0.0
) -> tuple[float, float, float, float]:
    """The box ``(x0, y0, x1, y1)`` [px] around image points, grown by ``margin`` [px].

    For paper 6.4's step 2: project the corners of the goal region (at the floor and at the
    target's height) with the camera model and crop to the box around them, grown by the
    scaled model's size so that the whole target fits when it stands at the region's edge.

    Raises
    ------
    VisionError
        No points, or a point that is not finite (e.g. behind the camera).

    Examples
    --------
    >>> expected_box([(10, 20), (30, 5.5)], margin=2)
    (8.0, 3.5, 32.0, 22.0)
    """
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise VisionError(f"expected_box: points {points!r} are not (u, v) pairs") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0:
        raise VisionError(f"expected_box: expected (u, v) pairs, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise VisionError("expected_box: a point is not finite (behind the camera?)")
    m = _number(margin, "expected_box: margin", low=0.0)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (float(lo[0] - m), float(lo[1] - m), float(hi[0] + m), float(hi[1] + m))


def crop_to_expected(image: np.ndarray, box: Sequence[float]) -> tuple[np.ndarray, tuple[int, int]]:
    """Keep only the part of the image where the target is expected (paper 6.4, step 2).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W)`` or ``(H, W, C)`` array.
    box : (x0, y0, x1, y1)
        Continuous pixel box (for instance around the projected goal region); clipped to the
        image, rounded outwards.

    Returns
    -------
    crop : numpy.ndarray
        A view of the image inside the box.
    offset : tuple of int
        ``(x0, y0)``: pixel ``(x, y)`` of the crop is pixel ``(x + x0, y + y0)`` of the image.

    Raises
    ------
    VisionError
        The box is malformed or lies outside the image.

    Examples
    --------
    >>> import numpy as np
    >>> crop, offset = crop_to_expected(np.zeros((240, 320), np.uint8), (300.5, -10, 400, 20))
    >>> crop.shape, offset
    ((20, 20), (300, 0))
    """
    if not isinstance(image, np.ndarray) or image.ndim not in (2, 3):
        raise VisionError("crop_to_expected: image must be an (H, W) or (H, W, C) numpy array")
    x0, y0, x1, y1 = _box(box, "crop_to_expected: box", (image.shape[0], image.shape[1]))
    return image[y0:y1, x0:x1], (x0, y0)


def locate(
    frame: np.ndarray,
    model: EdgeModel,
    *,
    expected: Sequence[float] | None = None,
    fraction: float = 0.8,
    threshold: float = 2.0,
    reverse_fraction: float | None = None,
    low: float = 50.0,
    high: float = 150.0,
    blur: float = 0.0,
) -> list[Detection]:
    """One pass of the paper's loop on a grabbed frame: crop, edges, match, group (6.4, 2-4).

    Parameters
    ----------
    frame : numpy.ndarray
        ``(H, W)`` or ``(H, W, 3)`` uint8 camera image.
    model : EdgeModel
        Already scaled to the expected distance (:func:`scale_model`).
    expected : (x0, y0, x1, y1), optional
        Where the target is expected [px]; the whole frame by default.
    fraction, threshold, reverse_fraction
        See :func:`find_matches`.
    low, high, blur
        See :func:`intensity_edges`.

    Returns
    -------
    list of Detection
        In frame coordinates, best first; empty when the target is not seen.
    """
    img = _image(frame, "locate: frame")
    f, t, rf = _arguments(model, fraction, threshold, reverse_fraction, "locate")
    assert isinstance(model, EdgeModel)
    if expected is None:
        crop, (ox, oy) = img, (0, 0)
    else:
        crop, (ox, oy) = crop_to_expected(img, expected)
    edges = intensity_edges(crop, low=low, high=high, blur=blur)
    w, h = model.size
    if w > edges.shape[1] or h > edges.shape[0] or not edges.any():
        return []
    return _detections(*_match_arrays(edges, model, f, t, rf), model, (ox, oy))


def _detections(
    v: np.ndarray,
    u: np.ndarray,
    count: np.ndarray,
    hk: np.ndarray,
    rev: np.ndarray | None,
    model: EdgeModel,
    offset: tuple[int, int],
) -> list[Detection]:
    """:func:`group_matches` of the matches given as arrays (:func:`_match_arrays`), shifted
    by ``offset`` ``(dx, dy)`` [px]: the 8-connected components of the matching translations
    (``cv2.connectedComponents`` on their window), each with its best match by :func:`_rank`
    (only the best of each group is made a :class:`Match`)."""
    if len(v) == 0:
        return []
    # Rank order, best first: the keys of _rank, the last one given the primary (the reverse
    # fraction is a key only when it was computed).
    keys = (u, v, hk, -count) if rev is None else (u, v, -rev, hk, -count)
    order = np.lexsort(keys)
    v0, u0 = int(v.min()), int(u.min())
    mask = np.zeros((int(v.max()) - v0 + 1, int(u.max()) - u0 + 1), np.uint8)
    mask[v - v0, u - u0] = 1
    n_labels, labels, stats, _ = cv2.connectedComponentsWithStats(
        mask, connectivity=8, ltype=cv2.CV_32S
    )
    label = labels[v - v0, u - u0].tolist()
    # Each group's best is its first translation in rank order; groups go by their best.
    bests: dict[int, int] = {}
    for j in order.tolist():
        if label[j] not in bests:
            bests[label[j]] = j
            if len(bests) == n_labels - 1:  # label 0 is the background
                break
    dx, dy = offset
    w, h = model.size
    ax, ay = model.anchor
    n = model.n_points
    out = []
    for group, j in bests.items():
        left, top, width, height, size = stats[group].tolist()
        bu, bv = int(u[j]), int(v[j])
        best = Match(
            bu + dx,
            bv + dy,
            int(count[j]) / n,
            float(hk[j]),
            None if rev is None else float(rev[j]),
            (bu + dx, bv + dy, bu + dx + w, bv + dy + h),
            (bu + ax + dx, bv + ay + dy),
        )
        x0, y0 = u0 + left + dx, v0 + top + dy
        out.append(Detection(best, size, (x0, y0, x0 + width, y0 + height)))
    return out


def bearing_of(
    u: float,
    image_width: int,
    hfov: float,
    *,
    offset: float = 0.0,
    distance: float | None = None,
) -> float:
    """The rotation [rad, counter-clockwise] that brings image column ``u`` to the centre.

    Pinhole camera with square pixels and the principal point at the image centre: focal
    length ``f = (W / 2) / tan(hfov / 2)`` [px], and a point seen at column ``u`` lies at
    ``atan((W / 2 - u) / f)`` to the left of the optical axis (paper 6.4: "An estimated value
    for the focal length of the camera was used to perform a rotation"). A robot turns about
    its axle, not the optical centre: with the camera ``offset`` [m] ahead of the axle and the
    target ``distance`` [m] from the camera, the exact turn is returned instead.

    Parameters
    ----------
    u : float
        Continuous column [px] (e.g. :attr:`Detection.centre` ``[0]``).
    image_width : int
        [px].
    hfov : float
        Horizontal field of view [rad], in (0, pi).
    offset : float
        Distance of the optical centre ahead of the rotation axis [m].
    distance : float, optional
        Distance from the camera to the target [m]; needed when ``offset`` is not 0.

    Examples
    --------
    >>> import math
    >>> bearing_of(160.0, 320, math.radians(60))
    0.0
    >>> round(math.degrees(bearing_of(0.0, 320, math.radians(60))), 6)  # left edge: 30 deg left
    30.0
    """
    col = _number(u, "bearing_of: u", low=-math.inf)
    width = _number(image_width, "bearing_of: image_width", low=0.0, low_open=True)
    fov = _number(hfov, "bearing_of: hfov", low=0.0, high=math.pi, low_open=True)
    if fov >= math.pi:
        raise VisionError(f"bearing_of: hfov {hfov!r} must be below pi")
    f = 0.5 * width / math.tan(0.5 * fov)
    b = math.atan2(0.5 * width - col, f)
    off = _number(offset, "bearing_of: offset", low=-math.inf)
    if off == 0.0:
        return b
    if distance is None:
        raise VisionError("bearing_of: a camera offset needs the target's distance")
    r = _number(distance, "bearing_of: distance", low=0.0, low_open=True)
    return math.atan2(r * math.sin(b), off + r * math.cos(b))

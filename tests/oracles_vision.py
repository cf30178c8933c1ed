"""Oracles for the vision matcher (visplan.vision, paper 6.4): the exact distance transform path.

:func:`exact_matches` is the fractional Hausdorff matcher written the plain way, sharing no code
with :mod:`visplan.vision`: the exact Euclidean distance transform of the whole edge map
(``cv2.distanceTransform``, ``DIST_MASK_PRECISE``: exact for a binary image), its squared
values rounded to the integers they are, thresholded; the count of model points within the
threshold at every translation by adding one shifted copy of that map per model point (no
correlation, no bound, no pyramid); ``h_K`` as the K-th value of the sorted distances at each
matching translation; the reverse fraction from the distance transform of the model's own
points inside its box. :func:`lily_frame` draws the synthetic frames the tests and the
benchmark use (a LILY-like "T" amid random clutter and noise).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from visplan.testing import draw_lily, draw_person

GREY = (120, 120, 118)


def squared_distances(mask: np.ndarray) -> np.ndarray:
    """Exact squared Euclidean distance [px^2] from each pixel to the nearest True pixel of
    ``mask`` (int64; a huge value when ``mask`` has no True pixel)."""
    if not mask.any():
        return np.full(mask.shape, 1 << 40, np.int64)
    dist = cv2.distanceTransform(
        np.where(mask, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
    )
    return np.rint(dist.astype(np.float64) ** 2).astype(np.int64)


def exact_matches(
    edges: np.ndarray,
    points: np.ndarray,
    size: tuple[int, int],
    fraction: float,
    threshold: float,
    reverse_fraction: float | None = None,
) -> dict[tuple[int, int], tuple[int, float, float | None]]:
    """``{(u, v): (count, h_K, reverse)}`` over the translations keeping the model's box
    ``size`` ``(w, h)`` inside the edge map: ``count`` model points within ``threshold`` of an
    edge (at least ``K = ceil(fraction * N)``), ``h_K`` [px] as the float32 distance transform
    gives it, ``reverse`` the fraction of the box's edge pixels within ``threshold`` of a model
    point (None unless ``reverse_fraction`` is given, 1.0 for a box without edges)."""
    e = np.asarray(edges) != 0
    pts = np.asarray(points)
    xs, ys = pts[:, 0], pts[:, 1]
    w, h = size
    H, W = e.shape
    if w > W or h > H or not e.any():
        return {}
    limit = math.floor(threshold * threshold + 1e-9)
    sq = squared_distances(e)
    near = (sq <= limit).astype(np.int64)
    n = len(pts)
    k = max(1, math.ceil(fraction * n - 1e-9))
    nv, nu = H - h + 1, W - w + 1
    counts = np.zeros((nv, nu), np.int64)
    for x, y in zip(xs.tolist(), ys.tolist(), strict=True):
        counts += near[y : y + nv, x : x + nu]
    model_near = None
    if reverse_fraction is not None:
        mask = np.zeros((h, w), bool)
        mask[ys, xs] = True
        model_near = squared_distances(mask) <= limit
    out: dict[tuple[int, int], tuple[int, float, float | None]] = {}
    for v, u in np.argwhere(counts >= k).tolist():
        d = np.sort(np.sqrt(sq[v + ys, u + xs]).astype(np.float32))
        rev = None
        if model_near is not None and reverse_fraction is not None:
            box = e[v : v + h, u : u + w]
            inside = int(box.sum())
            rev = int((box & model_near).sum()) / inside if inside else 1.0
            if rev < reverse_fraction - 1e-12:
                continue
        out[(u, v)] = (int(counts[v, u]), float(d[k - 1]), rev)
    return out


# -- synthetic frames --------------------------------------------------------------------------


def lily_frame(
    seed: int,
    scale: float = 1.0,
    *,
    size: tuple[int, int] = (240, 320),
    clutter: int = 12,
    noise: float = 6.0,
    person: bool = False,
) -> tuple[np.ndarray, tuple[int, int]]:
    """A grey ``size`` ``(H, W)`` frame with random clutter (lines, rectangles, circles) and
    noise, LILY drawn at a random place at ``scale`` (and a person beside her if asked):
    ``(frame, ref)``."""
    rng = np.random.default_rng(seed)
    H, W = size
    img = np.empty((H, W, 3), np.uint8)
    img[:] = GREY
    for _ in range(clutter):
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        kind = int(rng.integers(3))
        a = (int(rng.integers(0, W)), int(rng.integers(0, H)))
        b = (int(rng.integers(0, W)), int(rng.integers(0, H)))
        if kind == 0:
            cv2.line(img, a, b, colour, int(rng.integers(1, 4)))
        elif kind == 1:
            corner = (a[0] + int(rng.integers(5, 60)), a[1] + int(rng.integers(5, 60)))
            cv2.rectangle(img, a, corner, colour, -1)
        else:
            cv2.circle(img, a, int(rng.integers(3, 25)), colour, -1)
    margin = int(30 * scale) + 2
    ref = (int(rng.integers(margin, W - margin)), int(rng.integers(margin, H - margin)))
    if person:
        draw_person(img, (ref[0] + int(45 * scale), ref[1]), scale)
    draw_lily(img, ref, scale)
    noisy = img.astype(float) + rng.normal(0.0, noise, img.shape)
    return np.clip(noisy, 0, 255).astype(np.uint8), ref


def lily_model_image() -> np.ndarray:
    """LILY alone at 4 m on the grey floor, her reference point at (60, 50): crop (30, 20, 90,
    80) for the model."""
    img = np.empty((100, 120, 3), np.uint8)
    img[:] = GREY
    draw_lily(img, (60, 50))
    return img

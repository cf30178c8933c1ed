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
  least ``K`` translated model points lie within ``threshold`` of an image edge. The map of
  pixels within ``threshold`` of an edge is a dilation by the exact pixel disc (the
  thresholded Euclidean distance transform, without the distances); the translations with
  ``K`` points on it are found by a coarse-to-fine search over blocks of translations with
  exact integer bounds (Huttenlocher and Rucklidge's cell decomposition: one small
  correlation bounds every 4 x 4 block, gathers refine the few that may match, see
  :func:`visplan.hausdorff_search._blocks`), and their counts and ``h_K`` are exact
  (one full correlation in dense clutter instead, the same result). An optional *reverse*
  check (the fraction of the image edge points inside the translated model's box that lie
  within ``threshold`` of a model point) rejects translations where the model only fits
  inside clutter;
- :func:`group_matches`: adjacent matching translations are one sighting (a
  :class:`Detection`, its best translation and the pixel its anchor lands on);
- :func:`expected_box` and :func:`crop_to_expected` (step 2), :func:`locate` (steps 2-4 on
  one frame) and :func:`bearing_of` (the rotational correction that centres the target: "An
  estimated value for the focal length of the camera was used to perform a rotation").

Pure numpy and OpenCV (``cv2.Canny``, ``cv2.dilate``, ``cv2.filter2D``, ``cv2.matchTemplate``,
``cv2.connectedComponentsWithStats``; ``cv2.distanceTransform`` for thresholds above 3.6 px).
Models keep derived data (their points by cell, offsets) across frames in a weak cache.

Frames and units: image pixel coordinates ``(x, y)`` (also written ``(u, v)``) with x to the
right and y down; integer coordinates name pixels (column, row), continuous ones treat pixel
``(i, j)`` as covering ``[i, i+1) x [j, j+1)`` (as :mod:`sim.sensors` does), so the centre of
pixel ``(i, j)`` is ``(i + 0.5, j + 0.5)``. Boxes are ``(x0, y0, x1, y1)``, half-open
``[x0, x1) x [y0, y1)``. Distances in the scene are metres, angles radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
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
from visplan.hausdorff_search import _Found, _search, _within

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


def _found(
    edges: np.ndarray,
    model: EdgeModel,
    fraction: float,
    threshold: float,
    reverse_fraction: float | None,
    top: int | None = None,
) -> tuple[_Found, np.ndarray | None]:
    """The matches of :func:`find_matches` over a bool edge map that holds the model's box,
    in no set order, ``h_K`` on demand (:class:`visplan.hausdorff_search._Found`), and their
    reverse fractions (None unless asked).

    The translations that match and their counts come from
    :func:`visplan.hausdorff_search._search` (a dilation, a coarse-to-fine bound, exact counts
    where it may match); the reverse fraction is computed at the matches alone.
    """
    edges = np.ascontiguousarray(edges)
    W = edges.shape[1]
    w, h = model.size
    k = max(1, math.ceil(fraction * model.n_points - 1e-9))
    found = _search(edges, model, k, threshold, top)
    rev = None
    if reverse_fraction is not None:
        v, u = found.v, found.u
        e8 = edges.view(np.uint8)
        integral = cv2.integral(e8).astype(np.int64)  # [r, c]: edge pixels above-left of (r, c)
        inside = integral[v + h, u + w] - integral[v, u + w] - integral[v + h, u] + integral[v, u]
        ys, xs = np.nonzero(_within(model.mask(), threshold))
        at = (v * W + u)[:, None] + (ys.astype(np.int64) * W + xs)[None, :]
        close = e8.ravel()[at].sum(axis=1, dtype=np.int64)
        rev = np.where(inside > 0, close / np.maximum(inside, 1), 1.0)
        keep = rev >= reverse_fraction - 1e-12
        found, rev = found.subset(keep), rev[keep]
    return found, rev


def _match_arrays(
    edges: np.ndarray,
    model: EdgeModel,
    fraction: float,
    threshold: float,
    reverse_fraction: float | None,
    top: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The matches of :func:`_found` as arrays ``(v, u, count, h_K, reverse)``, ``h_K`` at
    every one."""
    found, rev = _found(edges, model, fraction, threshold, reverse_fraction, top)
    return found.v, found.u, found.count, found.distances(), rev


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
    if w > edges.shape[1] or h > edges.shape[0]:
        return []  # (a frame without edges needs no test: its bounds are 0, below any K)
    found, rev = _found(edges, model, f, t, rf)
    return _detections(found.v, found.u, found.count, found.distances, rev, model, (ox, oy))


def _detections(
    v: np.ndarray,
    u: np.ndarray,
    count: np.ndarray,
    hk: np.ndarray | Callable[[np.ndarray], np.ndarray],
    rev: np.ndarray | None,
    model: EdgeModel,
    offset: tuple[int, int],
) -> list[Detection]:
    """:func:`group_matches` of the matches given as arrays (:func:`_match_arrays`), shifted
    by ``offset`` ``(dx, dy)`` [px]: the 8-connected components of the matching translations
    (``cv2.connectedComponents`` on their window), each with its best match by :func:`_rank`
    (only the best of each group is made a :class:`Match`).

    ``hk`` is ``h_K`` at every match, or a function giving it at the matches of an index
    array: a group's best has the group's largest count, so ``h_K`` is needed only at the
    translations with their group's largest count (:func:`locate` computes it only there).
    """
    if len(v) == 0:
        return []
    rows, cols = v.tolist(), u.tolist()  # (Python's min and max of a few values are cheaper)
    v0, u0 = min(rows), min(cols)
    span = max(cols) - u0 + 1
    # Flat indices into the window (one 1-D scatter and gather: cheaper than two 2-D ones).
    flat = v * span + u - (v0 * span + u0)
    mask = np.zeros((max(rows) - v0 + 1, span), np.uint8)
    mask.ravel()[flat] = 1
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8, ltype=cv2.CV_32S)
    label = labels.ravel()[flat].tolist()
    counts = count.tolist()
    most: dict[int, int] = {}  # each group's largest count
    for group, c in zip(label, counts, strict=True):
        if c > most.get(group, -1):
            most[group] = c
    need = [j for j, group in enumerate(label) if counts[j] == most[group]]
    distances = (hk[need] if isinstance(hk, np.ndarray) else hk(np.array(need, np.int64))).tolist()
    revs = None if rev is None else rev.tolist()
    # Each group's best by the keys of _rank (the same count within the group: from h_K on).
    bests: dict[int, tuple[tuple[int, float, float, int, int], int, float]] = {}
    for j, d in zip(need, distances, strict=True):
        key = (-counts[j], d, -1.0 if revs is None else -revs[j], rows[j], cols[j])
        group = label[j]
        if group not in bests or key < bests[group][0]:
            bests[group] = (key, j, d)
    dx, dy = offset
    w, h = model.size
    ax, ay = model.anchor
    n = model.n_points
    out = []
    for group in sorted(bests, key=lambda g: bests[g][0]):  # groups go by their best
        _, j, d = bests[group]
        left, top, width, height, size = stats[group].tolist()
        bu, bv = cols[j], rows[j]
        best = Match(
            bu + dx,
            bv + dy,
            counts[j] / n,
            d,
            None if revs is None else revs[j],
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

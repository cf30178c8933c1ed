"""The target's edge model: Canny edges, and the model built from one picture (paper 6.4).

"We first built a calibrated visual model of LILY ... took a picture of LILY from a known fixed
distance (4 m). We then computed the intensity edges for that image using an implementation of
Canny's edge detection algorithm ... the model edges are scaled to the expected size of LILY's
image as seen from this configuration, using the fact that the image size is inversely
proportional to the distance."

:func:`intensity_edges` (Canny), :func:`foreground_mask`, :func:`build_model` (an
:class:`EdgeModel` from one image at a known distance) and :func:`scale_model`; and the input
checks the matcher in :mod:`visplan.vision` shares. Frames and units as in :mod:`visplan.vision`:
image pixels ``(x, y)`` with x right and y down, boxes ``(x0, y0, x1, y1)`` half-open, metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from visplan.errors import VisionError

__all__ = [
    "EdgeModel",
    "build_model",
    "foreground_mask",
    "intensity_edges",
    "scale_model",
    "scaled_box",
]

Box = tuple[int, int, int, int]


# -- input checks ------------------------------------------------------------------------------


def _image(image: object, what: str) -> np.ndarray:
    """A uint8 image ``(H, W)``, ``(H, W, 1)`` or ``(H, W, 3)`` as a contiguous array."""
    if not isinstance(image, np.ndarray):
        raise VisionError(f"{what}: expected a numpy array, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise VisionError(f"{what}: expected dtype uint8, got {image.dtype}")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 3)):
        raise VisionError(f"{what}: expected shape (H, W) or (H, W, 3), got {tuple(image.shape)}")
    if image.shape[0] < 1 or image.shape[1] < 1:
        raise VisionError(f"{what}: empty image of shape {tuple(image.shape)}")
    return np.ascontiguousarray(image)


def _edge_map(edges: object, what: str) -> np.ndarray:
    """A boolean ``(H, W)`` edge map from a bool or integer array (nonzero = edge)."""
    if not isinstance(edges, np.ndarray):
        raise VisionError(f"{what}: expected a numpy array, got {type(edges).__name__}")
    if edges.ndim != 2:
        raise VisionError(f"{what}: an edge map has shape (H, W), got {tuple(edges.shape)}")
    if edges.dtype != np.bool_ and not np.issubdtype(edges.dtype, np.integer):
        raise VisionError(
            f"{what}: an edge map is bool or integer (nonzero = edge), got {edges.dtype}"
        )
    if edges.shape[0] < 1 or edges.shape[1] < 1:
        raise VisionError(f"{what}: empty edge map of shape {tuple(edges.shape)}")
    # A bool map is used as it is (no copy unless it is not contiguous).
    return np.ascontiguousarray(edges if edges.dtype == np.bool_ else edges != 0)


def _number(
    value: object, what: str, *, low: float, high: float = math.inf, low_open: bool = False
) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise VisionError(f"{what}: expected a number, got {value!r}") from None
    ok = math.isfinite(x) and (x > low if low_open else x >= low) and x <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise VisionError(f"{what}: {value!r} is not in {bracket}{low:g}, {high:g}]")
    return x


def _box(box: object, what: str, shape: tuple[int, int]) -> Box:
    """A pixel box clipped to an image of ``shape`` ``(H, W)``; continuous corners are rounded
    outwards (the box keeps every pixel it touches)."""
    try:
        x0, y0, x1, y1 = (float(c) for c in box)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise VisionError(f"{what}: expected a box (x0, y0, x1, y1), got {box!r}") from None
    if not all(math.isfinite(c) for c in (x0, y0, x1, y1)):
        raise VisionError(f"{what}: box {box!r} is not finite")
    if x1 <= x0 or y1 <= y0:
        raise VisionError(f"{what}: box {box!r} is empty (need x0 < x1 and y0 < y1)")
    h, w = shape
    out = (
        max(0, math.floor(x0)),
        max(0, math.floor(y0)),
        min(w, math.ceil(x1)),
        min(h, math.ceil(y1)),
    )
    if out[2] <= out[0] or out[3] <= out[1]:
        raise VisionError(f"{what}: box {box!r} lies outside the {w}x{h} image")
    return out


# -- edges -------------------------------------------------------------------------------------


def intensity_edges(
    image: np.ndarray, *, low: float = 50.0, high: float = 150.0, blur: float = 0.0
) -> np.ndarray:
    """Canny's intensity edges of an image (paper 6.4, step 3).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W)`` grayscale or ``(H, W, 3)`` colour, uint8. A colour image is not converted to
        gray: OpenCV's Canny takes, at every pixel, the channel with the strongest gradient, so
        the channel order (RGB or BGR) does not matter and a yellow robot on a grey floor of
        the same brightness still has its outline.
    low, high : float
        Hysteresis thresholds on the gradient magnitude (L2 norm of the 3x3 Sobel gradient),
        ``0 <= low <= high``.
    blur : float
        Standard deviation [px] of a Gaussian smoothing applied first; 0 for none.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool, True on edge pixels.

    Raises
    ------
    VisionError
        Wrong type, dtype or shape, or bad thresholds.

    Examples
    --------
    >>> import numpy as np
    >>> img = np.zeros((20, 20), np.uint8); img[5:15, 5:15] = 200
    >>> e = intensity_edges(img)
    >>> e.dtype, e.shape, bool(e[10, 10]), int(e.sum()) > 20
    (dtype('bool'), (20, 20), False, True)
    """
    img = _image(image, "intensity_edges: image")
    lo = _number(low, "intensity_edges: low", low=0.0)
    hi = _number(high, "intensity_edges: high", low=0.0)
    if lo > hi:
        raise VisionError(f"intensity_edges: low {low!r} must not exceed high {high!r}")
    sigma = _number(blur, "intensity_edges: blur", low=0.0)
    if sigma > 0.0:
        img = cv2.GaussianBlur(img, (0, 0), sigma)
    return cv2.Canny(img, lo, hi, L2gradient=True) != 0


def foreground_mask(
    image: np.ndarray, background: np.ndarray, *, tolerance: int = 12, grow: int = 2
) -> np.ndarray:
    """Pixels where ``image`` differs from ``background`` (the same view without the target).

    A helper for calibrating a model (:func:`build_model`'s ``mask``): the target's own Canny
    edges lie on or next to the pixels that changed, while the room behind it does not change.

    Parameters
    ----------
    image, background : numpy.ndarray
        uint8 images of the same shape.
    tolerance : int
        Largest per-channel difference (0-255) still counted as unchanged.
    grow : int
        Dilate the changed pixels by this many pixels (a square), so that edges on the
        target's outline, which Canny may place on the background side, are kept.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool.
    """
    a = _image(image, "foreground_mask: image")
    b = _image(background, "foreground_mask: background")
    if a.shape != b.shape:
        raise VisionError(
            f"foreground_mask: image {a.shape} and background {b.shape} differ in shape"
        )
    tol = _number(tolerance, "foreground_mask: tolerance", low=0.0, high=255.0)
    g = int(_number(grow, "foreground_mask: grow", low=0.0, high=1000.0))
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16))
    changed = (diff.max(axis=2) if diff.ndim == 3 else diff) > tol
    if g > 0:
        kernel = np.ones((2 * g + 1, 2 * g + 1), np.uint8)
        changed = cv2.dilate(changed.astype(np.uint8), kernel) != 0
    return np.asarray(changed, dtype=bool)


# -- the model ---------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class EdgeModel:
    """A target's edge model: the Canny edge points of one image taken at a known distance.

    Attributes
    ----------
    points : numpy.ndarray
        ``(N, 2)`` int32 pixel coordinates ``(x, y)`` of the edge points, origin at the top-left
        pixel of the model's bounding box (read-only).
    distance : float
        Distance from the camera to the target at which the model was taken [m].
    size : tuple of int
        ``(width, height)`` of the model's box [px]; every point lies inside it.
    anchor : tuple of float
        Continuous pixel coordinates, in the model's box, of the image of the target's
        reference point (where :class:`Detection` places the target); the box centre unless
        :func:`build_model` was told otherwise.
    """

    points: np.ndarray
    distance: float
    size: tuple[int, int]
    anchor: tuple[float, float]

    def __post_init__(self) -> None:
        pts = np.asarray(self.points)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1:
            raise VisionError(f"EdgeModel: points must have shape (N, 2), N >= 1, got {pts.shape}")
        if not np.issubdtype(pts.dtype, np.integer):
            raise VisionError(f"EdgeModel: points must be integer pixels, got {pts.dtype}")
        w, h = (int(s) for s in self.size)
        if w < 1 or h < 1:
            raise VisionError(f"EdgeModel: size {self.size!r} must be positive")
        if (
            pts[:, 0].min() < 0
            or pts[:, 1].min() < 0
            or pts[:, 0].max() >= w
            or pts[:, 1].max() >= h
        ):
            raise VisionError(f"EdgeModel: points leave the {w}x{h} box")
        d = _number(self.distance, "EdgeModel: distance", low=0.0, low_open=True)
        ax, ay = (float(a) for a in self.anchor)
        if not (math.isfinite(ax) and math.isfinite(ay)):
            raise VisionError(f"EdgeModel: anchor {self.anchor!r} is not finite")
        pts = np.unique(pts.astype(np.int32), axis=0)
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "size", (w, h))
        object.__setattr__(self, "anchor", (ax, ay))

    def __repr__(self) -> str:
        return (
            f"EdgeModel(n_points={self.n_points}, size={self.size}, "
            f"distance={self.distance:g}, anchor=({self.anchor[0]:g}, {self.anchor[1]:g}))"
        )

    @property
    def n_points(self) -> int:
        """Number of edge points ``N``."""
        return len(self.points)

    def mask(self) -> np.ndarray:
        """The model as an image: ``(height, width)`` bool, True on its edge points."""
        w, h = self.size
        out = np.zeros((h, w), dtype=bool)
        out[self.points[:, 1], self.points[:, 0]] = True
        return out


def build_model(
    image: np.ndarray,
    distance: float,
    *,
    crop: Sequence[float] | None = None,
    mask: np.ndarray | None = None,
    anchor: Sequence[float] | None = None,
    low: float = 50.0,
    high: float = 150.0,
    blur: float = 0.0,
    min_points: int = 10,
) -> EdgeModel:
    """A calibrated edge model from one image of the target at a known distance (paper 6.4).

    The Canny edges of the whole image are computed (:func:`intensity_edges`) and kept
    unaltered; those inside ``crop`` (and ``mask``) are the model, boxed tightly.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W)`` or ``(H, W, 3)`` uint8, the target in view.
    distance : float
        Distance from the camera to the target [m] (the paper used 4 m).
    crop : (x0, y0, x1, y1), optional
        Pixel box around the target; the whole image by default.
    mask : numpy.ndarray, optional
        ``(H, W)`` bool: keep only edge pixels where True (for instance
        :func:`foreground_mask` against a view without the target, so that the floor line or
        a door frame behind the target is not learnt as part of it).
    anchor : (x, y), optional
        Continuous image coordinates [px] of the target's reference point in ``image`` (for
        instance the camera's projection of its centre); the centre of the model's box by
        default.
    low, high, blur : float
        Canny parameters, see :func:`intensity_edges`.
    min_points : int
        Fewest edge points accepted.

    Returns
    -------
    EdgeModel

    Raises
    ------
    VisionError
        Bad input, or fewer than ``min_points`` edges in the crop (the target is not in view).

    Examples
    --------
    >>> import numpy as np
    >>> img = np.zeros((40, 40), np.uint8); img[10:30, 15:25] = 255
    >>> m = build_model(img, 4.0)  # a 10 x 20 px bright box: its Canny outline
    >>> m.size, m.distance, m.anchor == (m.size[0] / 2, m.size[1] / 2)
    ((11, 21), 4.0, True)
    """
    img = _image(image, "build_model: image")
    dist = _number(distance, "build_model: distance", low=0.0, low_open=True)
    edges = intensity_edges(img, low=low, high=high, blur=blur)
    shape = (img.shape[0], img.shape[1])
    if mask is not None:
        m = _edge_map(mask, "build_model: mask")
        if m.shape != shape:
            raise VisionError(f"build_model: mask {m.shape} and image {shape} differ in shape")
        edges &= m
    x0, y0, x1, y1 = (
        (0, 0, shape[1], shape[0]) if crop is None else _box(crop, "build_model: crop", shape)
    )
    ys, xs = np.nonzero(edges[y0:y1, x0:x1])
    need = int(_number(min_points, "build_model: min_points", low=1.0))
    if len(xs) < need:
        raise VisionError(
            f"build_model: only {len(xs)} edge points in the crop (need {need}): "
            "is the target in view?"
        )
    bx, by = int(xs.min()), int(ys.min())
    size = (int(xs.max()) - bx + 1, int(ys.max()) - by + 1)
    if anchor is None:
        a = (size[0] / 2.0, size[1] / 2.0)
    else:
        try:
            ax, ay = (float(c) for c in anchor)
        except (TypeError, ValueError):
            raise VisionError(f"build_model: anchor {anchor!r} is not a point (x, y)") from None
        a = (ax - x0 - bx, ay - y0 - by)
    pts = np.column_stack([xs - bx, ys - by]).astype(np.int32)
    return EdgeModel(pts, dist, size, a)


def scale_model(model: EdgeModel, distance: float) -> EdgeModel:
    """The model as seen from ``distance`` [m]: image size is inversely proportional to
    distance (paper 6.4), so every coordinate is multiplied by ``model.distance / distance``.

    Each point's pixel centre is scaled about the box's top-left corner and the point moved
    to the pixel containing it; points that land on one pixel merge (a model scaled down has
    fewer points, one scaled up has gaps between them, as Rucklidge's matcher transforms the
    point set and does not resample it). The anchor scales with the points, so it still marks
    the target's reference point (exact for a target facing the camera).

    Examples
    --------
    >>> import numpy as np
    >>> m = EdgeModel(np.array([[0, 0], [3, 1]]), 4.0, (4, 2), (2.0, 1.0))
    >>> s = scale_model(m, 2.0)
    >>> s.points.tolist(), s.size, s.anchor, s.distance
    ([[1, 1], [7, 3]], (8, 4), (4.0, 2.0), 2.0)
    """
    size, anchor = scaled_box(model, distance, "scale_model")
    d = float(distance)
    s = model.distance / d
    pts = np.floor((model.points + 0.5) * s).astype(np.int64)
    pts[:, 0] = np.clip(pts[:, 0], 0, size[0] - 1)
    pts[:, 1] = np.clip(pts[:, 1], 0, size[1] - 1)
    return EdgeModel(pts.astype(np.int32), d, size, anchor)


def scaled_box(
    model: EdgeModel, distance: float, what: str = "scaled_box"
) -> tuple[tuple[int, int], tuple[float, float]]:
    """The box ``(w, h)`` [px] and the anchor ``(x, y)`` [px, in the box] of
    :func:`scale_model` ``(model, distance)``, without scaling the points (they do not depend
    on them): enough to lay out where the scaled model can lie in a frame.

    Examples
    --------
    >>> import numpy as np
    >>> scaled_box(EdgeModel(np.array([[0, 0], [3, 1]]), 4.0, (4, 2), (2.0, 1.0)), 2.0)
    ((8, 4), (4.0, 2.0))
    """
    if not isinstance(model, EdgeModel):
        raise VisionError(f"{what}: expected an EdgeModel, got {type(model).__name__}")
    d = _number(distance, f"{what}: distance", low=0.0, low_open=True)
    s = model.distance / d
    w, h = model.size
    size = (max(1, math.ceil(w * s - 1e-9)), max(1, math.ceil(h * s - 1e-9)))
    return size, (model.anchor[0] * s, model.anchor[1] * s)

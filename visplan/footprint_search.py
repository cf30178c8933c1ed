"""The footprint search: LILY's 3-D edge model and the scoring of every floor position at once.

:class:`TargetModel` is the calibrated edge model with its meaning in the world (the anchor
point's height, the footprint radius, the depth it was taken at). :class:`FootprintSearch`
lays out, for one camera pose, the hypotheses the footprint rule allows: floor positions in
depth levels, the model scaled to each level's depth, and scores each frame's edges at all of
them (forward fraction, contact fraction, reverse fraction, mean distance). The decision rule
that turns the scores into sightings is :func:`visplan.recognition.decide` (paper 6.4).

Frames and units: world (x, y, z) [m], image pixels (u, v) as in :mod:`visplan.camera`, depths
[m] along the optical axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import overload

import cv2
import numpy as np
import shapely

from visplan.camera import CameraSpec
from visplan.edge_model import scaled_box
from visplan.errors import VisionError
from visplan.geometry import Region
from visplan.vision import EdgeModel, intensity_edges, scale_model

__all__ = ["MAX_LEVELS", "FootprintSearch", "Scores", "TargetModel"]

Pose = tuple[float, float, float]

#: Largest number of depth levels one search lays out (bounds the work per frame).
MAX_LEVELS = 400


@dataclass(frozen=True, eq=False)
class TargetModel:
    """A target's edge model with its meaning in 3-D (what the footprint search needs).

    Attributes
    ----------
    edges : EdgeModel
        The calibrated edge model (paper 6.4): Canny edges of one image of the target, its
        reference point ``edges.distance`` [m] ahead of the camera (depth along the optical
        axis), facing it, the anchor at the image of the reference point.
    reference_height : float
        Height of the target's reference point above the floor [m] (on its vertical axis).
    focal : float
        Focal length of the calibration camera [px].
    camera_height : float
        Height of the calibration camera's optical centre above the floor [m]; its axis level.
    footprint_radius : float
        Radius of the target's footprint on the floor [m]: the target is *in the goal* when
        the disc of this radius about its reference point reaches the goal region.
    height : float
        The target's height [m].
    contact_band : float
        Height [m] above its lowest model point within which a model point counts as the
        ground contact (:meth:`contact_mask`).
    """

    edges: EdgeModel
    reference_height: float
    focal: float
    camera_height: float
    footprint_radius: float
    height: float
    contact_band: float = 0.04

    def __post_init__(self) -> None:
        if not isinstance(self.edges, EdgeModel):
            raise VisionError("TargetModel: edges must be an EdgeModel")
        names = ("reference_height", "focal", "camera_height", "footprint_radius", "height")
        for name in (*names, "contact_band"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise VisionError(f"TargetModel: {name} must be a positive number, got {v!r}")
            object.__setattr__(self, name, v)

    def plane_points(self) -> np.ndarray:
        """The model's edge points on the target's plane: ``(N, 2)`` of (lateral offset to the
        right of the reference point, height above the floor) [m] (pinhole back-projection of
        each pixel centre at the calibration depth)."""
        e = self.edges
        s = e.distance / self.focal  # metres per pixel at the calibration depth
        x = (e.points[:, 0] + 0.5 - e.anchor[0]) * s
        z = self.reference_height - (e.points[:, 1] + 0.5 - e.anchor[1]) * s
        return np.column_stack([x, z])

    def contact_mask(self) -> np.ndarray:
        """Which model points are the target's *ground contact*: ``(N,)`` bool, the points
        within :attr:`contact_band` of the lowest one (its outline against the floor). Their
        image row pins the target's distance: of all its points they move the most when it
        moves along the viewing ray (:meth:`lever_arms`)."""
        z = self.plane_points()[:, 1]
        return z <= z.min() + self.contact_band

    def lever_arms(self, camera_height: float) -> np.ndarray:
        """For each model point, how far it moves in the image per unit of inverse depth,
        divided by the focal length: ``|(x, h - z)|`` [m] for a camera at height ``h``
        (level). A point at the camera's height on the target's axis does not move at all when
        the target moves along the viewing ray; the foot of the target moves the most."""
        p = self.plane_points()
        return np.hypot(p[:, 0], camera_height - p[:, 1])

    def matching_extent(
        self, depth: float, camera: CameraSpec, *, threshold: float, fraction: float
    ) -> tuple[float, float]:
        """How far along the viewing ray the footprint hypotheses still fit the target [m].

        The footprint rule needs a ``fraction`` of the ground-contact points within
        ``threshold`` of an edge. A hypothesis at depth ``d'`` shows a contact point at height
        ``z`` ``f * (h - z) * |1/d' - 1/d|`` pixels above or below where the target at depth
        ``d`` has it (its edge is nearly horizontal: it is the vertical motion that counts), so
        the fit holds while ``|1/d' - 1/d| <= w = (threshold + 0.5) / (f * a)`` (half a pixel
        of quantisation added), ``a`` being the ``fraction``-quantile of the contact points'
        ``h - z``. Other edges of the image can only make the fitting set larger: this is the
        extent on the target's own outline.

        Returns
        -------
        (near, far) : tuple of float
            The extent towards the camera and away from it [m]; ``far`` is ``inf`` when the
            whole ray beyond the target fits.
        """
        d = float(depth)
        z = self.plane_points()[self.contact_mask(), 1]
        a_q = float(np.quantile(np.abs(camera.mount_height - z), fraction))
        if a_q <= 0:
            return d, math.inf
        w = (float(threshold) + 0.5) / (camera.focal * a_q)
        near = d - 1.0 / (1.0 / d + w)
        far = math.inf if d * w >= 1.0 else 1.0 / (1.0 / d - w) - d
        return near, far

    @classmethod
    def cylinder(
        cls,
        radius: float,
        height: float,
        camera: CameraSpec,
        *,
        distance: float = 4.0,
        reference_height: float | None = None,
    ) -> TargetModel:
        """A synthetic model: the outline of an upright cylinder seen from the side (its two
        sides, its bottom and top edges), for planning without a calibrated picture."""
        f = camera.focal
        s = f / distance  # px per metre at that depth
        w_px = max(2, round(2 * radius * s))
        h_px = max(2, round(height * s))
        pts = [(x, 0) for x in range(w_px)] + [(x, h_px - 1) for x in range(w_px)]
        pts += [(0, y) for y in range(h_px)] + [(w_px - 1, y) for y in range(h_px)]
        ref = 0.5 * height if reference_height is None else float(reference_height)
        anchor = (0.5 * w_px, (height - ref) * s)
        edges = EdgeModel(np.array(pts, dtype=np.int32), distance, (w_px, h_px), anchor)
        return cls(edges, ref, f, camera.mount_height, radius, height)


@dataclass(frozen=True)
class _Level:
    depth: float
    model: EdgeModel
    py: np.ndarray  # (n,) rows of the model's points in its box
    px: np.ndarray  # (n,) columns
    contact: np.ndarray  # (n,) bool: the ground-contact points
    ry: np.ndarray  # rows of the pixels within threshold of a model point (its box only)
    rx: np.ndarray  # their columns
    top: int  # frame row of the model box's top
    tu0: int  # first frame column of the model box searched
    tu1: int  # one past the last


@dataclass(frozen=True)
class Scores:
    """One frame's test results for every cell (level ``k``, frame column ``c0 + j``).

    Attributes
    ----------
    fraction, contact, reverse : ndarray, shape (levels, width)
        Forward fraction (all model points, ground-contact points) and reverse fraction; NaN
        where the cell was not evaluated (outside the zone, or its box leaves the frame). The
        whole outline is looked up only where the contact points fit: elsewhere ``fraction``
        is 0 (the cell does not match), and ``reverse`` is NaN where the fraction failed.
    distance : ndarray, shape (levels, width)
        Mean distance [px] from the model's points to the nearest edge, each clipped at the
        threshold (where the cell passed the forward tests; NaN elsewhere): among cells that
        fit as many points, the one that fits them closest is the best estimate.
    """

    fraction: np.ndarray
    contact: np.ndarray
    reverse: np.ndarray
    distance: np.ndarray


class FootprintSearch:
    """Footprint hypotheses for one camera pose, laid out once, scored on every frame.

    Parameters
    ----------
    camera : CameraSpec
        The camera.
    robot_pose : (x, y, theta)
        The pose the robot *believes* it has [m, m, rad] (odometry); hypotheses are placed
        on the floor from it.
    target : TargetModel
    zone : Polygon
        Where on the floor to look for the reference point [m]: it must hold the accept zone
        with room around it, so that a component of a target outside can be seen whole.
    threshold, fraction, reverse_fraction : float
        The partial Hausdorff test: at least ``fraction`` of the model's points, and of its
        ground-contact points, within ``threshold`` [px] of an edge, and at least
        ``reverse_fraction`` of the edge pixels in the model's box within ``threshold`` of a
        model point.
    step : float
        Largest image motion [px] of a model point between neighbouring depth levels.
    low, high, blur : float
        Canny settings (:func:`visplan.vision.intensity_edges`).

    Raises
    ------
    VisionError
        Bad settings, or a zone that is not in front of the camera.
    """

    def __init__(
        self,
        camera: CameraSpec,
        robot_pose: Sequence[float],
        target: TargetModel,
        zone: Region,
        *,
        threshold: float = 2.0,
        fraction: float = 0.8,
        reverse_fraction: float = 0.0,
        step: float = 0.5,
        low: float = 50.0,
        high: float = 150.0,
        blur: float = 0.0,
    ) -> None:
        if not (0.0 < fraction <= 1.0) or not (0.0 <= reverse_fraction <= 1.0):
            raise VisionError("FootprintSearch: fractions must lie in (0, 1]")
        if not (math.isfinite(threshold) and threshold >= 0):
            raise VisionError(f"FootprintSearch: threshold {threshold!r} must be >= 0")
        if not (math.isfinite(step) and step > 0):
            raise VisionError(f"FootprintSearch: step {step!r} must be > 0")
        if zone.is_empty:
            raise VisionError("FootprintSearch: the search zone is empty")
        self.camera = camera
        self.pose: Pose = (float(robot_pose[0]), float(robot_pose[1]), float(robot_pose[2]))
        self.target = target
        self.zone = zone
        self.threshold = float(threshold)
        self.fraction = float(fraction)
        self.reverse_fraction = float(reverse_fraction)
        self.canny = (float(low), float(high), float(blur))
        shapely.prepare(zone)

        f = camera.focal
        z_ref = target.reference_height
        hull = np.asarray(zone.convex_hull.exterior.coords)[:-1]
        depths = camera.to_camera(np.column_stack([hull, np.full(len(hull), z_ref)]), self.pose)
        d_lo, d_hi = float(depths[:, 2].min()), float(depths[:, 2].max())
        if d_lo <= camera.near:
            raise VisionError(
                "FootprintSearch: the search zone is not wholly in front of the camera"
            )
        arm = float(target.lever_arms(camera.mount_height).max())
        dinv = step / (f * max(arm, 1e-6))  # inverse-depth spacing: <= step px per point
        # One level beyond either end, so that a component inside the zone is bounded.
        n = math.ceil((1.0 / d_lo - 1.0 / d_hi) / dinv) + 3
        if n > MAX_LEVELS:
            raise VisionError(
                f"FootprintSearch: the zone spans {n} depth levels (at most {MAX_LEVELS}); "
                "search a smaller zone or from farther away"
            )
        inv = 1.0 / d_lo + dinv - dinv * np.arange(n)
        self.depths = 1.0 / inv[inv > 1.0 / camera.far]
        self._dinv = dinv
        # Columns of the anchor where each level's floor line crosses the zone (plus one).
        # Only the scaled box (size and anchor) is needed to lay the levels out and to size
        # the crop; the scaled outline itself is built when a frame first tests the level.
        x0 = math.inf
        x1 = -math.inf
        placed = []
        for d in self.depths:
            span = self._columns_in_zone(float(d))
            size, anchor = scaled_box(target.edges, float(d), "FootprintSearch")
            top = round(self._anchor_row(float(d)) - anchor[1])
            placed.append((float(d), size, anchor, top, span))
            if span is not None:
                x0, x1 = min(x0, span[0]), max(x1, span[1])
        if not math.isfinite(x0):
            raise VisionError("FootprintSearch: the search zone is not in the camera's view")
        self.c0 = int(x0)
        self.width = int(x1 - x0)
        rows = [math.inf, -math.inf]
        cols = [math.inf, -math.inf]
        layout: list[tuple[float, int, int, int]] = []
        for d, size, anchor, top, span in placed:
            if span is None:
                tu0 = tu1 = 0
            else:
                tu0 = math.ceil(span[0] - anchor[0])
                tu1 = math.ceil(span[1] - anchor[0])
                rows = [min(rows[0], top), max(rows[1], top + size[1])]
                cols = [min(cols[0], tu0), max(cols[1], tu1 + size[0])]
            layout.append((d, top, tu0, tu1))
        self.levels = _Levels(target, layout, _disc(self.threshold))
        self.crop = (int(cols[0]), int(rows[0]), int(cols[1]), int(rows[1]))  # frame box
        self._grid_floor()

    # -- camera geometry -------------------------------------------------------------------

    def _anchor_row(self, d: float) -> float:
        """Frame row [px] of the reference point of a target at depth ``d`` [m]."""
        cam = self.camera
        b = self.target.reference_height - cam.mount_height
        sp, cp = math.sin(cam.pitch), math.cos(cam.pitch)
        a = (d + sp * b) / cp  # its horizontal distance ahead of the camera
        return 0.5 * cam.height + cam.focal * (-sp * a - cp * b) / d

    def floor_of(self, depth: np.ndarray, u: np.ndarray) -> np.ndarray:
        """World floor positions ``(N, 2)`` [m] of hypotheses at depths ``depth`` [m] whose
        anchor lands on frame column ``u`` [px] (continuous)."""
        cam = self.camera
        x, y, th = self.pose
        b = self.target.reference_height - cam.mount_height
        sp, cp = math.sin(cam.pitch), math.cos(cam.pitch)
        dep = np.asarray(depth, dtype=float)
        a = (dep + sp * b) / cp
        right = (np.asarray(u, dtype=float) - 0.5 * cam.width) * dep / cam.focal
        ex, ey = x + cam.forward * math.cos(th), y + cam.forward * math.sin(th)
        c, s = math.cos(th), math.sin(th)
        return np.column_stack([ex + a * c + right * s, ey + a * s - right * c])

    def _columns_in_zone(self, d: float) -> tuple[int, int] | None:
        """The frame columns ``[c0, c1)`` of the anchor whose floor point at depth ``d`` lies
        in the zone, grown by two columns either way; None if none does."""
        cam = self.camera
        span = cam.far * 2.0
        ends = self.floor_of(np.array([d, d]), np.array([-span, cam.width + span]))
        cut = self.zone.intersection(shapely.linestrings(ends))
        if cut.is_empty:
            return None
        pts = shapely.get_coordinates(cut)
        ex = self.floor_of(np.array([d]), np.array([0.5 * cam.width]))[0]
        th = self.pose[2]
        # Column of a floor point on this line: from its offset to the right of the axis.
        right = (pts[:, 0] - ex[0]) * math.sin(th) - (pts[:, 1] - ex[1]) * math.cos(th)
        u = 0.5 * cam.width + right * cam.focal / d
        lo = max(math.floor(u.min()) - 2, -2 * cam.width)
        hi = min(math.ceil(u.max()) + 3, 3 * cam.width)
        return (lo, hi) if hi > lo else None

    def _grid_floor(self) -> None:
        k = len(self.levels)
        cols = self.c0 + np.arange(self.width) + 0.5  # frame column of each cell's centre
        d = self.depths
        self.cell_floor = self.floor_of(np.repeat(d, self.width), np.tile(cols, k)).reshape(
            k, self.width, 2
        )
        # Cell corners: half a level and half a pixel either way.
        inv = 1.0 / d
        corners = []
        for dv in (1.0 / (inv + 0.5 * self._dinv), 1.0 / np.maximum(inv - 0.5 * self._dinv, 1e-9)):
            for du in (-0.5, 0.5):
                corners.append(
                    self.floor_of(np.repeat(dv, self.width), np.tile(cols + du, k)).reshape(
                        k, self.width, 2
                    )
                )
        self.cell_corners = np.stack(corners, axis=2)  # (k, w, 4, 2)
        # A point intersects a closed region exactly when the region covers it; the _xy form
        # tests the coordinates without making a shapely Point of each (~50k corners).
        xy = self.cell_corners.reshape(-1, 2)
        inside = shapely.intersects_xy(self.zone, xy[:, 0], xy[:, 1])
        self.in_zone = inside.reshape(k, self.width, 4).all(axis=2)

    # -- scoring ---------------------------------------------------------------------------

    def edges(self, frame: np.ndarray) -> np.ndarray:
        """Canny edges of the part of ``frame`` the search needs (:attr:`crop`), with no edges
        where the crop leaves the frame: ``(rows, cols)`` bool."""
        h, w = frame.shape[:2]
        x0, y0, x1, y1 = self.crop
        out = np.zeros((max(0, y1 - y0), max(0, x1 - x0)), dtype=bool)
        cx0, cy0, cx1, cy1 = max(0, x0), max(0, y0), min(w, x1), min(h, y1)
        if cx1 > cx0 and cy1 > cy0:
            low, high, blur = self.canny
            e = intensity_edges(frame[cy0:cy1, cx0:cx1], low=low, high=high, blur=blur)
            out[cy0 - y0 : cy1 - y0, cx0 - x0 : cx1 - x0] = e
        return out

    def score(
        self,
        edges: np.ndarray,
        frame_shape: tuple[int, int] | None = None,
        *,
        stride: int = 3,
    ) -> Scores:
        """The tests of the cells on one frame's edges (:meth:`edges`).

        Every ``stride``-th level is tested first; then every level next to a tested level
        where some cell fits the whole model is tested, and so on until each component of the
        matching set is enclosed by tested levels (region growing), so every component found
        is found whole. A component with no cell on the first levels is not found at all: that
        can only lose a detection, never make one. ``stride=1`` tests every level.

        ``frame_shape`` ``(H, W)``: cells whose model box leaves the frame are not evaluated;
        by default the camera's image size. Untested cells are NaN.
        """
        k = len(self.levels)
        frac = np.full((k, self.width), np.nan)
        cont = np.full((k, self.width), np.nan)
        rev = np.full((k, self.width), np.nan)
        fh, fw = frame_shape if frame_shape is not None else (self.camera.height, self.camera.width)
        dist = cv2.distanceTransform(
            np.where(edges, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
        )
        limit = math.floor(self.threshold * self.threshold + 1e-9)
        d64 = np.minimum(dist.astype(np.float64), 1e6)
        near = np.rint(d64 * d64) <= limit
        clipped = np.minimum(dist, np.float32(self.threshold)).astype(np.float32)
        mean_d = np.full((k, self.width), np.nan)
        e8 = edges.astype(np.uint8)
        integral = cv2.integral(e8)  # (rows + 1, cols + 1) counts of edge pixels
        done = np.zeros(k, dtype=bool)
        todo = list(range(0, k, max(1, int(stride))))
        while todo:
            i = todo.pop()
            if done[i]:
                continue
            done[i] = True
            if self._score_level(i, near, e8, integral, (fh, fw), frac, cont, rev, mean_d, clipped):
                todo += [j for j in (i - 1, i + 1) if 0 <= j < k and not done[j]]
        return Scores(frac, cont, rev, mean_d)

    def _score_level(
        self,
        i: int,
        near: np.ndarray,
        e8: np.ndarray,
        integral: np.ndarray,
        frame_shape: tuple[int, int],
        frac: np.ndarray,
        cont: np.ndarray,
        rev: np.ndarray,
        dist: np.ndarray,
        clipped: np.ndarray,
    ) -> bool:
        """Test level ``i``'s cells; True if some cell fits the whole model.

        The model's points are looked up in the near-edge map at every translation of the row
        at once (a gather of ``points x translations``): exact counts, and far cheaper than a
        dense correlation for a sparse outline."""
        lv = self.levels[i]
        fh, fw = frame_shape
        x0, y0, _, _ = self.crop
        w, h = lv.model.size
        if lv.tu1 <= lv.tu0 or lv.top < 0 or lv.top + h > fh:
            return False
        # Translations whose box stays inside the frame.
        tu0, tu1 = max(lv.tu0, 0), min(lv.tu1, fw - w + 1)
        if tu1 <= tu0:
            return False
        r = lv.top - y0
        c0 = tu0 - x0
        shifts = np.arange(tu1 - tu0)
        cols = np.floor(np.arange(tu0, tu1) + lv.model.anchor[0]).astype(int) - self.c0
        ok = (cols >= 0) & (cols < self.width)
        # The ground-contact points first (a sixth of the outline): where they do not fit,
        # the cell cannot match, and the whole outline is looked up only where they do.
        cpy, cpx = lv.py[lv.contact], lv.px[lv.contact]
        c_hits = near[(r + cpy)[:, None], (c0 + cpx)[:, None] + shifts[None, :]]
        c_row = c_hits.sum(axis=0) / max(len(cpy), 1)
        cont[i, cols[ok]] = c_row[ok]
        frac[i, cols[ok]] = 0.0  # not a match where the contact does not fit
        live = np.flatnonzero(c_row >= self.fraction - 1e-12)
        if len(live) == 0:
            return False
        sub = shifts[live]
        rows = (r + lv.py)[:, None]
        cols_at = (c0 + lv.px)[:, None] + sub[None, :]
        n = lv.model.n_points
        f_sub = near[rows, cols_at].sum(axis=0) / n
        frac[i, cols[live][ok[live]]] = f_sub[ok[live]]
        fits = f_sub >= self.fraction - 1e-12
        if not fits.any():
            return False
        good = live[fits]
        cc = c0 + shifts[good]
        # Reverse: the box's edge pixels (from the integral image) against those within the
        # threshold of a model point (a gather over the dilated outline).
        inside = (
            integral[r + h, cc + w] - integral[r, cc + w] - integral[r + h, cc] + integral[r, cc]
        ).astype(np.float64)
        close = e8[(r + lv.ry)[:, None], (c0 + lv.rx)[:, None] + shifts[good][None, :]].sum(axis=0)
        rv = np.where(inside > 0, close / np.maximum(inside, 1.0), 1.0)
        keep = ok[good]
        rev[i, cols[good][keep]] = rv[keep]
        spread = clipped[rows, (c0 + lv.px)[:, None] + shifts[good][None, :]].sum(axis=0) / n
        dist[i, cols[good][keep]] = spread[keep]
        return True

    def matching(self, scores: Scores) -> np.ndarray:
        """The matching set M: ``(levels, width)`` bool."""
        lim = self.fraction - 1e-12
        with np.errstate(invalid="ignore"):
            return (
                (scores.fraction >= lim)
                & (scores.contact >= lim)
                & (scores.reverse >= self.reverse_fraction - 1e-12)
            )

    def evaluated(self, scores: Scores) -> np.ndarray:
        """Cells inside the zone whose test could be run on the frame."""
        return self.in_zone & ~np.isnan(scores.fraction)

    def box(self, k: int, j: int) -> tuple[int, int, int, int]:
        """The frame box ``(x0, y0, x1, y1)`` of level ``k``'s model whose anchor lands on
        grid column ``j`` [px]."""
        lv = self.levels[k]
        tu = math.ceil(self.c0 + j - lv.model.anchor[0])
        w, h = lv.model.size
        return tu, lv.top, tu + w, lv.top + h


class _Levels(Sequence[_Level]):
    """The depth levels of a search, each built on first use (``levels[k]``).

    A frame tests every few levels and grows from those that fit
    (:meth:`FootprintSearch.score`), so a watch that ends after a few frames builds a fraction
    of the scaled models; a level built late is the same as one built at once
    (:func:`_build_level` is pure).
    """

    def __init__(
        self,
        target: TargetModel,
        layout: list[tuple[float, int, int, int]],
        disc: np.ndarray,
    ) -> None:
        self._target = target
        self._layout = layout  # (depth [m], top row, first column, one past the last) per level
        self._disc = disc
        self._contact = target.contact_mask()
        self._built: list[_Level | None] = [None] * len(layout)

    def __len__(self) -> int:
        return len(self._layout)

    @overload
    def __getitem__(self, k: int) -> _Level: ...

    @overload
    def __getitem__(self, k: slice) -> list[_Level]: ...

    def __getitem__(self, k: int | slice) -> _Level | list[_Level]:
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        i = range(len(self._layout))[k]  # negative indices; IndexError past the end
        lv = self._built[i]
        if lv is None:
            lv = self._built[i] = _build_level(
                self._target, self._contact, self._disc, *self._layout[i]
            )
        return lv

    @property
    def built(self) -> int:
        """How many levels have been built so far."""
        return sum(lv is not None for lv in self._built)


def _build_level(
    target: TargetModel,
    contact_mask: np.ndarray,
    disc: np.ndarray,
    d: float,
    top: int,
    tu0: int,
    tu1: int,
) -> _Level:
    """One depth level: the model scaled to depth ``d`` [m], its points, its ground-contact
    points, and the pixels within the threshold (``disc``) of a model point in its box."""
    m = scale_model(target.edges, d)
    tmpl = m.mask().astype(np.uint8)
    # Pixels within threshold of a model point (inside the model's box): the reverse test
    # counts the image edges there.
    reach = cv2.dilate(tmpl, disc, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    contact = _scaled_subset(target.edges, contact_mask, m)
    ry, rx = np.nonzero(reach)
    py, px = m.points[:, 1].astype(np.intp), m.points[:, 0].astype(np.intp)
    return _Level(
        depth=d,
        model=m,
        py=py,
        px=px,
        contact=contact[py, px],
        ry=ry.astype(np.intp),
        rx=rx.astype(np.intp),
        top=top,
        tu0=tu0,
        tu1=tu1,
    )


def _disc(radius: float) -> np.ndarray:
    """A binary disc kernel: pixels whose centre is within ``radius`` of the centre pixel's."""
    r = max(0, math.floor(radius + 1e-9))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return ((xx * xx + yy * yy) <= math.floor(radius * radius + 1e-9)).astype(np.uint8)


def _scaled_subset(model: EdgeModel, keep: np.ndarray, scaled: EdgeModel) -> np.ndarray:
    """The mask, in ``scaled``'s box, of the points of ``model`` where ``keep`` is True,
    scaled exactly as :func:`visplan.vision.scale_model` scaled the whole model."""
    sub = EdgeModel(model.points[keep], model.distance, model.size, model.anchor)
    part = scale_model(sub, scaled.distance)
    assert part.size == scaled.size
    return part.mask()

"""The footprint search: the scoring of every floor position of LILY at once (paper 6.4).

:class:`FootprintSearch` lays out, for one camera pose, the hypotheses the footprint rule
allows: floor positions in depth levels, the target's model scaled to each level's depth
(:mod:`visplan.footprint_levels`), and scores each frame's edges at all of them (forward
fraction, contact fraction, reverse fraction, mean distance). The model is a
:class:`visplan.target_model.TargetModel`: the calibrated edge model with its meaning in the
world. The decision rule that turns the scores into sightings is
:func:`visplan.recognition.decide`.

Frames and units: world (x, y, z) [m], image pixels (u, v) as in :mod:`visplan.camera`, depths
[m] along the optical axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import shapely

from visplan.camera import CameraSpec
from visplan.edge_model import scaled_box
from visplan.errors import VisionError
from visplan.footprint_levels import _disc, _Levels
from visplan.geometry import Region
from visplan.target_model import TargetModel
from visplan.vision import intensity_edges

__all__ = ["MAX_LEVELS", "FootprintSearch", "Scores"]

Pose = tuple[float, float, float]

#: Largest number of depth levels one search lays out (bounds the work per frame).
MAX_LEVELS = 400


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

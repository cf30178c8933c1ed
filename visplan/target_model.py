"""LILY's edge model with its meaning in the world: the target model of the vision loop (6.4).

:class:`TargetModel` is the calibrated edge model (Canny edges of one image of the target at a
known depth, paper 6.4) together with what a footprint search needs to place it on the floor:
the height of its reference point, the calibration camera's focal length and height, the
footprint radius and the target's height. From these it gives the model's points on the
target's plane, its ground-contact points, how far each point moves in the image as the target
moves along the viewing ray, and how far along that ray hypotheses still fit the target.

Frames and units: the target's plane (lateral offset, height) [m], image pixels (u, v) as in
:mod:`visplan.camera`, depths [m] along the optical axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from visplan.camera import CameraSpec
from visplan.edge_model import EdgeModel
from visplan.errors import VisionError

__all__ = ["TargetModel"]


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

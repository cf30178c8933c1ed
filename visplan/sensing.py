"""Viewpoints from which the camera can *recognize* the target in the goal (paper 6.1, 6.5).

Complete visibility (paper 3.1) says the goal is not hidden; it does not say the camera can
tell the target in the goal from the target behind it. The paper's section 2 cites the sensor
planning constraints of Cowan and Kovesi (resolution, field of view, visibility); here the
first two are made exact regions of the floor and intersected with the visibility region
before it is shrunk and a viewpoint chosen (:func:`visplan.plan_viewpoint`):

- **field of view.** Aimed at the goal's centroid ``g`` (the planner's heading), with the
  heading off by up to ``heading_uncertainty``, every point of the goal grown by the target's
  widest radius must lie within the horizontal half-angle ``alpha = hfov/2 -
  heading_uncertainty - margin``. For one point ``v`` the camera positions ``c`` that see the
  segment ``gv`` under an angle above ``alpha`` form the union of two discs of radius
  ``|gv| / (2 sin alpha)`` through ``g`` and ``v`` (the inscribed angle theorem); the region is
  the complement of those discs over the vertices of the (convex) grown goal. Vertically, the
  target's foot at the goal's near edge must be above the image's bottom row and its top below
  the top row: a least distance, so the region also leaves out the grown goal grown by it.
- **recognition range.** The footprint rule of :mod:`visplan.recognition` accepts a sighting only
  if every floor point that fits, grown by the pose error, lies in the accept zone; a target
  wholly inside the goal has ``2 r - e`` of room to the edge of that zone (``r`` its footprint
  radius, ``e`` the pose error at that range). The fitting points reach
  ``TargetModel.matching_extent`` along the viewing ray, which grows with the square of the
  distance: the farthest distance ``d_far`` at which the extent (plus a hypothesis cell) still
  fits is found by bisection, and the region is the set of points within ``d_far`` of every
  vertex of the goal's core (the intersection of discs, exact for a convex core).

Both are computed for the camera; the camera sits ``forward`` ahead of the robot's axle on the
line to the goal, so the robot's region is the camera's eroded by ``forward`` (conservative).
Circles are polygons taken from the safe side: discs that are removed are circumscribed, discs
that are kept inscribed.

Frames and units: world frame, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from visplan.camera import CameraSpec
from visplan.errors import PlanningError
from visplan.geometry import Region, arc_factor, as_region
from visplan.recognition import TargetModel
from visplan.uncertainty import QUAD_SEGMENTS, shrink

#: Outward buffers are polygons with vertices on the arc: growing the radius by this puts every
#: chord outside the true circle (visplan.geometry.arc_factor).
ARC = arc_factor(QUAD_SEGMENTS)

__all__ = ["SensingModel", "SensingRegion", "recognition_range", "sensing_region"]


@dataclass(frozen=True)
class SensingModel:
    """What the planner knows about the camera, the target and the matcher.

    Attributes
    ----------
    camera : CameraSpec
    target : TargetModel
        The target's calibrated model (its size, footprint and edge points).
    threshold, fraction : float
        The matcher's tolerance [px] and fraction (:mod:`visplan.recognition`).
    position_uncertainty : float
        Worst-case position error of the robot at the viewpoint [m].
    heading_uncertainty : float
        Worst-case heading error at the viewpoint [rad].
    margin_px : float
        Pixels kept free between the goal's image and the frame's edges.
    step_px : float
        The footprint search's level spacing [px] (a cell's size along the ray).
    """

    camera: CameraSpec
    target: TargetModel
    threshold: float = 2.0
    fraction: float = 0.8
    position_uncertainty: float = 0.1
    heading_uncertainty: float = 0.02
    margin_px: float = 4.0
    step_px: float = 0.5

    def pose_error(self, distance: float) -> float:
        """How far [m] the believed pose can misplace a floor point ``distance`` [m] away."""
        return self.position_uncertainty + distance * math.sin(self.heading_uncertainty)


@dataclass(frozen=True)
class SensingRegion:
    """The floor positions of the robot that satisfy the sensing constraints, and why.

    Attributes
    ----------
    region : Polygon or MultiPolygon
        Robot positions [m] satisfying all of them.
    field_of_view, near, far : Polygon or MultiPolygon
        Each constraint alone (robot positions) [m].
    recognition_range : (float, float)
        ``(d_near, d_far)``: the least and greatest camera distance to the goal's points [m].
    details : dict
        The numbers the constraints came from (half-angles, the accept margin, the extent).
    """

    region: Region
    field_of_view: Region
    near: Region
    far: Region
    recognition_range: tuple[float, float]
    details: dict[str, Any] = field(default_factory=dict)


def _circumscribed_disc(x: float, y: float, r: float) -> Polygon:
    return Point(x, y).buffer(r * ARC, quad_segs=QUAD_SEGMENTS)


def _inscribed_disc(x: float, y: float, r: float) -> Polygon:
    return Point(x, y).buffer(r, quad_segs=QUAD_SEGMENTS)


def _grown_vertices(goal: Polygon, radius: float) -> np.ndarray:
    """Vertices of a convex polygon holding the goal's hull grown by ``radius``."""
    hull = goal.convex_hull
    grown = hull.buffer(radius * ARC, quad_segs=QUAD_SEGMENTS) if radius > 0 else hull
    return np.asarray(grown.exterior.coords)[:-1]


def _core(goal: Polygon, radius: float) -> Region:
    """Where the target stands wholly inside the goal (its centroid if nowhere)."""
    core = shrink(goal, radius)
    if core.is_empty:
        c = goal.centroid
        return Point(c.x, c.y).buffer(1e-6)
    return core


def recognition_range(sensing: SensingModel, goal: Polygon) -> tuple[float, float, dict[str, Any]]:
    """The least and greatest camera distance [m] from which the target in the goal can be
    recognized (see the module docstring), and the numbers behind them.

    Returns
    -------
    d_near, d_far, details
        ``d_far < d_near`` when no distance works.
    """
    cam = sensing.camera
    tm = sensing.target
    h = cam.mount_height
    half_v = 0.5 * cam.vfov - sensing.margin_px / cam.focal
    alpha = 0.5 * cam.hfov - sensing.heading_uncertainty - sensing.margin_px / cam.focal
    # Near: the foot (floor) must be above the bottom row, the top below the top row; the
    # forward distance of an off-axis point is at least its distance times cos(alpha).
    need = []
    if half_v + cam.pitch > 1e-9:
        need.append(h / math.tan(min(half_v + cam.pitch, 0.5 * math.pi - 1e-9)))
    if tm.height > h and half_v - cam.pitch > 1e-9:
        need.append((tm.height - h) / math.tan(half_v - cam.pitch))
    d_near = max(need, default=0.0) / max(math.cos(alpha), 1e-6)
    d_near = max(d_near, cam.near)
    # Far: the extent of the fitting floor points (plus one hypothesis cell and a column)
    # must stay inside the room a target wholly in the goal has: 2 r - pose error.
    r = tm.footprint_radius
    arm = float(tm.lever_arms(h).max())

    def slack(d: float) -> float:
        _, far = tm.matching_extent(d, cam, threshold=sensing.threshold, fraction=sensing.fraction)
        cell = 1.5 * sensing.step_px * d * d / (cam.focal * max(arm, 1e-6))
        lateral = d * (sensing.threshold + 1.5) / cam.focal
        return 2.0 * r - sensing.pose_error(d) - max(far + cell, lateral)

    lo, hi = d_near, cam.far
    if slack(lo) < 0:
        d_far = -1.0
    elif slack(hi) >= 0:
        d_far = hi
    else:
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if slack(mid) >= 0:
                lo = mid
            else:
                hi = mid
        d_far = lo
    details = {
        "alpha_rad": alpha,
        "half_vfov_rad": half_v,
        "accept_room_m": 2.0 * r,
        "extent_at_far_m": (
            tm.matching_extent(d_far, cam, threshold=sensing.threshold, fraction=sensing.fraction)[
                1
            ]
            if d_far > 0
            else None
        ),
    }
    return d_near, d_far, details


def sensing_region(env: Any, goal: Polygon, sensing: SensingModel) -> SensingRegion:
    """The robot positions from which the goal fits the field of view and the target in it can
    be recognized (module docstring).

    Parameters
    ----------
    env : Environment
        Only its bounds are used (the regions are clipped to the room's box).
    goal : Polygon
        The goal region [m].
    sensing : SensingModel

    Returns
    -------
    SensingRegion
    """
    if not isinstance(sensing, SensingModel):
        raise PlanningError(f"sensing: expected a SensingModel, got {type(sensing).__name__}")
    cam = sensing.camera
    tm = sensing.target
    g = goal.centroid
    gx, gy = float(g.x), float(g.y)
    x0, y0, x1, y1 = env.boundary.bounds
    pad = 1.0
    box = shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    d_near, d_far, details = recognition_range(sensing, goal)
    alpha = details["alpha_rad"]

    # Field of view: outside the two inscribed-angle discs of every vertex of the grown goal.
    widest = max(tm.footprint_radius, _widest(tm))
    discs = []
    if alpha <= 0:
        fov_cam: Region = Polygon()
    else:
        for vx, vy in _grown_vertices(goal, widest):
            chord = math.hypot(vx - gx, vy - gy)
            if chord < 1e-9:
                continue
            rad = chord / (2.0 * math.sin(alpha))
            mx, my = 0.5 * (gx + vx), 0.5 * (gy + vy)
            off = math.sqrt(max(rad * rad - 0.25 * chord * chord, 0.0))
            nx, ny = -(vy - gy) / chord, (vx - gx) / chord
            discs.append(_circumscribed_disc(mx + off * nx, my + off * ny, rad))
            discs.append(_circumscribed_disc(mx - off * nx, my - off * ny, rad))
        fov_cam = box.difference(shapely.union_all(discs)) if discs else box
    # Near: at least d_near from the goal's footprint zone.
    foot = goal.buffer(tm.footprint_radius * ARC, quad_segs=QUAD_SEGMENTS)
    near_cam = box.difference(foot.buffer(d_near * ARC, quad_segs=QUAD_SEGMENTS))
    # Far: within d_far of every vertex of the core (inscribed discs).
    if d_far <= 0:
        far_cam: Region = Polygon()
    else:
        core = _core(goal, tm.footprint_radius)
        pts = np.asarray(core.convex_hull.exterior.coords)[:-1] if core.area > 1e-9 else [(gx, gy)]
        far_cam = shapely.intersection_all([_inscribed_disc(px, py, d_far) for px, py in pts])
    # The camera is `forward` ahead of the axle, towards the goal: erode for robot positions.
    f = max(cam.forward, 0.0)
    fov = as_region(shrink(as_region(fov_cam), f)) if f > 0 and not fov_cam.is_empty else fov_cam
    near = as_region(shrink(as_region(near_cam), f)) if f > 0 else near_cam
    far = as_region(shrink(as_region(far_cam), f)) if f > 0 and not far_cam.is_empty else far_cam
    region = as_region(shapely.intersection_all([as_region(fov), as_region(near), as_region(far)]))
    details.update({"widest_radius_m": widest, "camera_forward_m": f})
    return SensingRegion(
        region=region,
        field_of_view=as_region(fov),
        near=as_region(near),
        far=as_region(far),
        recognition_range=(d_near, d_far),
        details=details,
    )


def _widest(tm: TargetModel) -> float:
    """The target's widest half-width [m], from its model's points."""
    xs = tm.plane_points()[:, 0]
    return float(np.max(np.abs(xs)))

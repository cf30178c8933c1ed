"""Aim uncertainty from the sensor's side: placements with a whole aim cone on the target (paper 4).

Section 4 defines aim uncertainty as: when the commanded heading is ``psi`` the real heading is
anywhere in the cone ``(psi - eps, psi + eps)``. A placement ``p`` is *aim-robust* for a
stationary target ``A`` if some heading ``psi`` has its whole cone on the target: every ray from
``p`` with a direction in the cone meets ``A`` before any obstacle. The directions from ``p``
whose first hit is ``A`` form angular runs (:func:`visplan.point_visibility.target_directions`);
``p`` is aim-robust iff its widest run is at least ``2 eps`` wide.

The paper's own rule (:mod:`visplan.aim_uncertainty`, kept under its name) drops visibility
polygons narrower than ``eps`` at an obstacle vertex; it is a filter on triangles, not this
definition: a placement can lie in an ``eps``-fat core triangle and still see the target over
less than ``eps``. This module computes the definition's region exactly:

**Where membership can change.** A run's two ends are the directions towards two vertices
``v1``, ``v2`` (target vertices or obstacle corners that graze the sight line). Its width is the
angle ``v1 p v2``, which equals ``2 eps`` exactly on two circular arcs through ``v1`` and ``v2``
(the inscribed angle theorem). Runs appear, vanish, split or merge only where ``p`` is collinear
with two vertices (on the rays that extend the segment ``v1 v2`` beyond its ends). These arcs and
rays cut the stationary partial visibility region into faces, each labelled by the exact test at
one point (:mod:`visplan.curve_arrangement`); the arcs are approximated from inside to a stated
tolerance, so the returned polygon is conservative.

Units: metres and radians, world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Point, Polygon
from shapely.geometry.base import BaseGeometry

from visplan.curve_arrangement import Arrangement, inner_region, label_faces
from visplan.environment import Environment, as_environment
from visplan.errors import SceneError
from visplan.geometry import CHORD_TOLERANCE, Region, as_polygon, chord_tolerance
from visplan.partial_visibility import partial_visibility
from visplan.point_visibility import pass_through_vertices, target_directions
from visplan.stationary_partial import check_aim_uncertainty

__all__ = [
    "AimCone",
    "aim_cone_details",
    "aim_cone_region",
    "best_aim",
]

#: Default arc tolerance as a fraction of the scene size (its bounding-box diagonal).
DEFAULT_TOLERANCE = CHORD_TOLERANCE


@dataclass(frozen=True)
class AimCone:
    """The aim-robust placements of a stationary target and how they were built (paper 4).

    Attributes
    ----------
    region : Polygon or MultiPolygon
        Conservative: placements from which some heading's whole cone ``(psi - eps, psi + eps)``
        meets the target first [m].
    merged : Polygon or MultiPolygon
        The inside faces merged, before the band along circular arcs is cut away [m].
    aim_uncertainty : float
        ``eps`` [rad].
    tolerance : float
        How far the polygon may stay inside a circular arc [m].
    frame : Polygon or MultiPolygon
        The stationary partial visibility region that was cut into faces [m].
    circles : ndarray, shape (C, 3)
        The candidate circles ``(cx, cy, r)`` [m] whose arcs met the frame.
    n_faces : int
        Faces of the arrangement.
    """

    region: Region
    merged: Region
    aim_uncertainty: float
    tolerance: float
    frame: Region = field(default_factory=Polygon)
    circles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    n_faces: int = 0


def best_aim(env: Environment, target: Any, p: Any) -> tuple[float, float]:
    """The heading from ``p`` with the widest clear cone on the target.

    Parameters
    ----------
    env
        The environment.
    target
        The stationary target in world coordinates [m].
    p
        The placement ``(x, y)`` [m], in free space outside the target.

    Returns
    -------
    psi : float
        The heading [rad], counter-clockwise from +x (nan when the target is hidden).
    half_width : float
        The largest ``eps`` [rad] for which ``(psi - eps, psi + eps)`` meets the target first.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [10, 0], [10, 6], [0, 6]], [])
    >>> psi, half = best_aim(env, [[4, 2], [6, 2], [6, 4], [4, 4]], (1, 3))
    >>> round(psi, 6), round(math.degrees(2 * half), 2)
    (0.0, 36.87)
    """
    env = as_environment(env)
    poly = env.validate_target(as_polygon(target, "target"), "target")
    pv = _placement(env, poly, p)
    d = target_directions(env, poly, pv)
    return (d.aim if d.widest > 0 else math.nan), 0.5 * d.widest


def _placement(env: Environment, target: Polygon, p: Any) -> np.ndarray:
    try:
        pv = np.asarray([float(v) for v in p], dtype=float)
    except (TypeError, ValueError):
        pv = np.zeros(0)
    if pv.shape != (2,) or not np.isfinite(pv).all():
        raise SceneError(f"p: expected a placement (x, y) in metres, got {p!r:.60}")
    if not env.is_free(*pv) or target.covers(Point(pv)):
        raise SceneError(f"p: {tuple(pv)} is not in free space outside the target")
    return pv


def _vertices(env: Environment, target: Polygon, frame: Region) -> tuple[np.ndarray, np.ndarray]:
    """Target vertices and the obstacle corners that can end a run, with each one's cone.

    An obstacle corner ``w`` ends a run seen from ``p`` only if it lies in front of the target,
    in the hull of ``p`` and the target: ``p`` is in the cone at ``w`` spanned by the directions
    ``w - a`` (``a`` a target vertex). Returns the vertices, shape (V, 2), and each one's cone
    as ``(start, width)`` [rad], shape (V, 2); target vertices get the whole circle.
    """
    tv = np.asarray(target.exterior.coords, dtype=float)[:-1]
    whole = np.tile([0.0, 2.0 * math.pi], (len(tv), 1))
    w, _, _ = pass_through_vertices(env)
    if len(w) == 0 or frame.is_empty:
        return tv, whole
    hull = target.convex_hull
    d = w[:, None, :] - tv[None, :, :]
    ang = np.arctan2(d[..., 1], d[..., 0])
    cones = []
    keep = []
    reach = 2.0 * env.scale
    for k, v in enumerate(w):
        if hull.covers(Point(v)):
            cones.append((0.0, 2.0 * math.pi))
            keep.append(True)
            continue
        a = np.sort(ang[k] % (2 * math.pi))
        gaps = np.diff(np.concatenate([a, [a[0] + 2 * math.pi]]))
        j = int(np.argmax(gaps))  # the cone is the complement of the widest gap
        start = a[(j + 1) % len(a)]
        width = 2 * math.pi - gaps[j]
        far = [v + reach * np.array([math.cos(t), math.sin(t)]) for t in (start, start + width)]
        cone = MultiPoint([tuple(v), *map(tuple, far)]).convex_hull
        cones.append((float(start), float(width)))
        keep.append(bool(cone.intersects(frame)))
    mask = np.asarray(keep, dtype=bool)
    return np.vstack([tv, w[mask]]), np.vstack([whole, np.asarray(cones)[mask]])


def _in_cone(pts: np.ndarray, v: np.ndarray, cone: np.ndarray) -> np.ndarray:
    """Whether each point lies in the cone ``(start, width)`` at ``v`` (closed)."""
    if cone[1] >= 2 * math.pi - 1e-12:
        return np.ones(len(pts), dtype=bool)
    t = (np.arctan2(pts[:, 1] - v[1], pts[:, 0] - v[0]) - cone[0]) % (2 * math.pi)
    return t <= cone[1] + 1e-9


def _runs_of(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges ``[i, j]`` of the runs of True, each grown by one sample at both ends."""
    steps = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    first, last = np.flatnonzero(steps == 1), np.flatnonzero(steps == -1) - 1
    n = len(mask)
    return [(max(i - 1, 0), min(j + 1, n - 1)) for i, j in zip(first, last, strict=True)]


def _circle_arcs(
    vs: np.ndarray,
    cones: np.ndarray,
    eps: float,
    box: tuple[float, float, float, float],
    tol: float,
) -> tuple[list[np.ndarray], np.ndarray]:
    """For each pair of vertices, the arcs where the pair subtends ``2 eps`` (inscribed angle),
    kept where both vertices can end a run (inside both cones) and inside the room's box."""
    alpha = 2.0 * eps
    x0, y0, x1, y1 = box
    lines: list[np.ndarray] = []
    circles = []
    for i, j in zip(*np.triu_indices(len(vs), k=1), strict=True):
        a, b = vs[i], vs[j]
        chord = b - a
        d = math.hypot(chord[0], chord[1])
        if d == 0.0:
            continue
        nn = np.array([-chord[1], chord[0]]) / d
        rad = d / (2.0 * math.sin(alpha))
        h = d / (2.0 * math.tan(alpha))
        step = 2.0 * math.acos(max(-1.0, 1.0 - 0.5 * tol / rad))
        for side in (1.0, -1.0):
            c = 0.5 * (a + b) + side * h * nn
            a0 = math.atan2(a[1] - c[1], a[0] - c[0])
            b0 = math.atan2(b[1] - c[1], b[0] - c[0])
            # Of the two arcs from v1 to v2, the one on this side of the chord.
            ccw = (b0 - a0) % (2 * math.pi)
            probe = c + rad * np.array([math.cos(a0 + 0.5 * ccw), math.sin(a0 + 0.5 * ccw)])
            span = ccw if side * float(np.dot(probe - a, nn)) > 0 else ccw - 2 * math.pi
            k = max(2, math.ceil(abs(span) / max(step, 1e-7)) + 1)
            t = a0 + np.linspace(0.0, span, k)
            pts = c + rad * np.column_stack([np.cos(t), np.sin(t)])
            ok = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
            ok &= _in_cone(pts, a, cones[i]) & _in_cone(pts, b, cones[j])
            for lo, hi in _runs_of(ok):
                if hi > lo:
                    lines.append(pts[lo : hi + 1])
                    circles.append((c[0], c[1], rad))
    return lines, np.asarray(circles, dtype=float).reshape(-1, 3)


def _rays(vs: np.ndarray, cones: np.ndarray, reach: float) -> list[np.ndarray]:
    """Rays extending each segment between two vertices beyond both of its ends, inside both
    vertices' cones (where a run can end at both)."""
    out = []
    for i, j in zip(*np.triu_indices(len(vs), k=1), strict=True):
        a, b = vs[i], vs[j]
        u = b - a
        n = math.hypot(u[0], u[1])
        if n == 0.0:
            continue
        u = u / n
        for start, direction in ((b, u), (a, -u)):
            probe = np.array([start + 1e-6 * reach * direction])
            if _in_cone(probe, a, cones[i])[0] and _in_cone(probe, b, cones[j])[0]:
                out.append(np.array([start, start + reach * direction]))
    return out


def aim_cone_details(
    env: Environment, target: Any, aim_uncertainty: float, *, tolerance: float | None = None
) -> AimCone:
    """The aim-robust placements of a stationary target, with how they were built (paper 4).

    Parameters
    ----------
    env
        The environment.
    target
        The stationary target polygon in world coordinates [m].
    aim_uncertainty
        ``eps`` [rad], ``0 <= eps < pi / 2``: the real heading is anywhere in
        ``(psi - eps, psi + eps)``.
    tolerance
        How far the polygon may stay inside a circular arc [m]; default ``1e-4`` of the scene
        size.

    Returns
    -------
    AimCone

    Raises
    ------
    SceneError
        A malformed target, tolerance or aim uncertainty, or a target that overlaps an obstacle
        or leaves the room.
    """
    env = as_environment(env)
    eps = check_aim_uncertainty(aim_uncertainty)
    if eps >= 0.5 * math.pi:
        raise SceneError(f"aim_uncertainty: must be below pi / 2 rad, got {eps}")
    poly = env.validate_target(as_polygon(target, "target"), "target")
    tol = chord_tolerance(tolerance, env.scale)
    frame = partial_visibility(env, poly)
    if eps == 0.0 or frame.is_empty:
        return AimCone(frame, frame, eps, tol, frame)
    vs, cones = _vertices(env, poly, frame)
    x0, y0, x1, y1 = env.bounds
    arcs, circles = _circle_arcs(vs, cones, eps, (x0, y0, x1, y1), tol)
    rays = _rays(vs, cones, 2.0 * env.scale)
    arcs, circles = _meeting(arcs, circles, frame)
    arr = Arrangement.build(frame, rays, arcs, tol)

    def inside(p: np.ndarray) -> bool:
        return target_directions(env, poly, p).widest >= 2.0 * eps

    labels = label_faces(arr, inside, tol, env.scale)
    region, merged, _ = inner_region(arr, labels, tol)
    return AimCone(region, merged, eps, tol, frame, circles, len(arr.faces))


def _meeting(
    arcs: list[np.ndarray], circles: np.ndarray, frame: BaseGeometry
) -> tuple[list[np.ndarray], np.ndarray]:
    if not arcs:
        return arcs, circles
    lines = np.asarray([shapely.linestrings(a) for a in arcs], dtype=object)
    hit = shapely.intersects(lines, frame)
    return [a for a, h in zip(arcs, hit, strict=True) if h], circles[hit]


def aim_cone_region(
    env: Environment, target: Any, aim_uncertainty: float, *, tolerance: float | None = None
) -> Region:
    """The placements from which some heading's whole aim cone meets the target (paper 4).

    By section 4's definition: with ``eps`` the aim uncertainty, ``p`` is in the region iff for
    some heading ``psi`` every ray from ``p`` with a direction in ``(psi - eps, psi + eps)``
    meets the target before any obstacle. Exact in the arrangement of its boundary curves
    (circular arcs and rays), approximated from inside.

    Parameters
    ----------
    env
        The environment.
    target
        The stationary target polygon in world coordinates [m].
    aim_uncertainty
        ``eps`` [rad], ``0 <= eps < pi / 2``.
    tolerance
        How far the polygon may stay inside a circular arc [m]; default ``1e-4`` of the scene.

    Returns
    -------
    Polygon or MultiPolygon
        The region [m]; with ``eps = 0`` the stationary partial visibility region.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [10, 0], [10, 6], [0, 6]], [])
    >>> square = [[4, 2], [6, 2], [6, 4], [4, 4]]
    >>> region = aim_cone_region(env, square, math.radians(20))
    >>> region.covers(Point(2, 3)), region.covers(Point(1, 3))   # 53.1 and 36.9 degrees wide
    (True, False)
    """
    return aim_cone_details(env, target, aim_uncertainty, tolerance=tolerance).region

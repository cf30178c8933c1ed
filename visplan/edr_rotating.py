"""EDR placements for a target whose orientation is unknown within ranges (paper 7, future work).

The paper's EDR (section 5, :mod:`visplan.edr`) assumes the target's orientation is known. Here
the target ``A`` (body frame, reference point at the origin) ends at the goal point ``g`` with
any orientation ``theta`` in ``goal_angles = [a0, a1]``, or at the failure point ``h`` with any
orientation in ``failure_angles``: the discrete goal and failure of 5.1, with the orientation
free. ``A(q)`` is ``A`` rotated by ``theta`` about its reference point and moved to ``g``.

**Confusion.** The range sensor confuses ``A`` at ``(g, theta)`` with ``A`` at ``(h, theta')``
only along a common piece of an edge ``e_i`` of the one and an edge ``e_j`` of the other with
the same outward normal ``phi`` (paper 5). With ``alpha_i`` the normal of ``e_i`` in the body
frame and ``c_i`` its support distance from the reference point (both fixed under rotation),
``theta = phi - alpha_i``, ``theta' = phi - alpha_j``, and the two edges are collinear iff
``n(phi) . (g - h) = c_j - c_i``: at most two normals ``phi`` per edge pair, in closed form
(:func:`critical_poses`). At every other pair of orientations the overlap is empty, so:

* ``C(G, H)`` is exactly the union over the critical poses of the placements that see part of
  ``A(q)`` but nothing of it outside the overlap segment (both sides, one-sided visibility as
  in :mod:`visplan.edr`): a finite union of exact regions;
* ``R(G) & R(H) - C(G, H)`` is the set of placements that see part of ``A(g, theta)`` for every
  ``theta`` in the goal range and of ``A(h, theta')`` for every ``theta'`` in the failure range,
  and, at the critical poses, a point outside the overlap. It is bracketed: the **inner bound**
  splits each range into intervals ``I`` of width at most ``angle_step`` and asks to see part of
  the *common part* ``K(I)`` (the points inside ``A(q)`` for every ``theta`` in ``I``: the
  intersection of the rotated copies at the interval's ends and samples, eroded by the largest
  distance a point of ``A`` moves between samples); whoever sees a point of ``K(I)`` sees the
  target at every orientation in ``I`` (the sight line crosses the target's boundary first).
  The **outer bound** intersects the exact stationary regions at the sampled orientations. Both
  include the critical poses' exact non-overlap regions. The gap shrinks with ``angle_step``.

Polygonal goal and failure regions with free orientation are not built: there the overlap
regions are two-dimensional and sweep continuously with ``phi``.

Units: metres and radians, world frame; the target in its body frame.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from visplan.environment import Environment, as_environment
from visplan.errors import SceneError
from visplan.geometry import Region, as_point, as_polygon, as_region, polygons_of
from visplan.partial_visibility import partial_visibility
from visplan.visibility_graph import sweep_visibility_triangles

__all__ = ["CriticalPose", "RotatingEDR", "critical_poses", "rotating_edr_placements"]

#: Default orientation step of the bounds [rad].
DEFAULT_ANGLE_STEP = math.radians(2.0)


@dataclass(frozen=True)
class CriticalPose:
    """A pair of orientations at which an edge in the goal and one in the failure coincide.

    Attributes
    ----------
    angle_goal, angle_failure : float
        The target's orientations at ``g`` and at ``h`` [rad].
    normal : float
        The common outward normal ``phi`` of the two edges [rad].
    edge_goal, edge_failure : int
        The edges' indices in the counter-clockwise body polygon (edge ``k`` from vertex ``k``).
    overlap : LineString
        The common piece of the two edges, world frame [m].
    """

    angle_goal: float
    angle_failure: float
    normal: float
    edge_goal: int
    edge_failure: int
    overlap: LineString


@dataclass(frozen=True)
class RotatingEDR:
    """EDR placements for a target of unknown orientation at the goal or failure point.

    Attributes
    ----------
    recognizable : Polygon or MultiPolygon
        Certified inner bound of ``R(G) & R(H) - C(G, H)`` [m].
    recognizable_outer : Polygon or MultiPolygon
        Outer bound of it [m].
    confusable : Polygon or MultiPolygon
        ``C(G, H)``, exact: the union over the critical poses [m].
    critical : tuple of CriticalPose
        The poses where goal and failure readings can coincide.
    angle_step : float
        The largest orientation interval of the bounds [rad].
    """

    recognizable: Region
    recognizable_outer: Region
    confusable: Region
    critical: tuple[CriticalPose, ...] = ()
    angle_step: float = DEFAULT_ANGLE_STEP
    intervals: int = field(default=0)


def _angles(value: Any, what: str) -> tuple[float, float]:
    try:
        a0, a1 = (float(v) for v in value)
    except (TypeError, ValueError):
        raise SceneError(f"{what}: expected an orientation range [a0, a1] in radians") from None
    if not (math.isfinite(a0) and math.isfinite(a1)) or a1 < a0:
        raise SceneError(f"{what}: expected finite a0 <= a1 [rad], got [{a0}, {a1}]")
    if a1 - a0 >= 2 * math.pi:
        a1 = a0 + 2 * math.pi
    return a0, a1


def _in_range(theta: float, rng: tuple[float, float]) -> float | None:
    """``theta`` shifted by a multiple of 2 pi into ``rng``, or None."""
    k = math.ceil((rng[0] - theta) / (2 * math.pi) - 1e-12)
    t = theta + 2 * math.pi * k
    return t if t <= rng[1] + 1e-12 else None


def _edges(a: Polygon) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    c = np.asarray(orient(a, sign=1.0).exterior.coords, dtype=float)[:-1]
    nxt = np.roll(c, -1, axis=0)
    u = nxt - c
    length = np.hypot(u[:, 0], u[:, 1])
    n = np.column_stack([u[:, 1], -u[:, 0]]) / length[:, None]  # outward for a CCW ring
    alpha = np.arctan2(n[:, 1], n[:, 0])
    support = (c * n).sum(axis=1)
    return c, nxt, alpha, support


def _placed(a: Polygon, q: np.ndarray, theta: float) -> Polygon:
    return affinity.translate(affinity.rotate(a, theta, origin=(0, 0), use_radians=True), *q)


def critical_poses(
    body: Any, goal: Any, failure: Any, goal_angles: Any, failure_angles: Any
) -> list[CriticalPose]:
    """The orientation pairs at which an edge in the goal and one in the failure coincide.

    Parameters
    ----------
    body
        The target in its body frame, reference point at the origin [m].
    goal, failure
        The reference point's positions ``(x, y)`` [m].
    goal_angles, failure_angles
        Orientation ranges ``[a0, a1]`` [rad].

    Returns
    -------
    list of CriticalPose
        Those whose two edges share a piece of positive length.

    Examples
    --------
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> poses = critical_poses(square, (4, 2), (4, 2.3), [0, 0.1], [0, 0.1])
    >>> sorted({round(p.overlap.length, 6) for p in poses})
    [0.1]
    """
    a = as_polygon(body, "target")
    g = np.asarray(as_point(goal, "goal"))
    h = np.asarray(as_point(failure, "failure"))
    rg, rh = _angles(goal_angles, "goal_angles"), _angles(failure_angles, "failure_angles")
    c, nxt, alpha, support = _edges(a)
    d = g - h
    rho, beta = math.hypot(*d), math.atan2(d[1], d[0])
    out = []
    for i in range(len(c)):
        for j in range(len(c)):
            # n(phi) . (g - h) = c_j - c_i, i.e. rho cos(phi - beta) = c_j - c_i.
            rhs = support[j] - support[i]
            if rho == 0.0 or abs(rhs) > rho:
                continue
            base = math.acos(max(-1.0, min(1.0, rhs / rho)))
            for phi in {beta + base, beta - base}:
                tg = _in_range(phi - alpha[i], rg)
                th = _in_range(phi - alpha[j], rh)
                if tg is None or th is None:
                    continue
                common = _common_piece(
                    _placed_edge(c[i], nxt[i], g, tg), _placed_edge(c[j], nxt[j], h, th), rho
                )
                if common is not None:
                    out.append(CriticalPose(tg, th, phi, i, j, common))
    return out


def _common_piece(ei: np.ndarray, ej: np.ndarray, rho: float) -> LineString | None:
    """The common piece of two collinear segments, measured along the first one.

    Projected rather than intersected: ``phi`` comes from an arccosine, accurate only to about
    1e-8 rad near a double root, so the segments may be a few nanometres off each other's line.
    """
    u = ei[1] - ei[0]
    length = math.hypot(u[0], u[1])
    u = u / length
    off = [abs(u[0] * (q[1] - ei[0][1]) - u[1] * (q[0] - ei[0][0])) for q in ej]
    if max(off) > 1e-7 * max(1.0, rho, length):
        return None
    s = sorted(float((q - ei[0]) @ u) for q in ej)
    lo, hi = max(0.0, s[0]), min(length, s[1])
    if hi - lo <= 1e-9 * max(1.0, rho):
        return None
    return LineString([ei[0] + lo * u, ei[0] + hi * u])


def _placed_edge(p0: np.ndarray, p1: np.ndarray, q: np.ndarray, theta: float) -> np.ndarray:
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    return np.array([rot @ p0 + q, rot @ p1 + q])


def _seen(env: Environment, body: Polygon, flags: np.ndarray) -> BaseGeometry:
    if not flags.any():
        return Polygon()
    tri = sweep_visibility_triangles(env, body, None if flags.all() else flags, region_only=True)
    if not tri.fans:
        return Polygon()
    arr = tri.region_fans()  # the forward fans add nothing (VisibilityTriangles.region_fans)
    bad = ~shapely.is_valid(arr)
    if bad.any():
        arr[bad] = shapely.make_valid(arr[bad])
    # Pairwise unions: a single union_all over many thin triangles has dropped slivers.
    return shapely.union_all([shapely.union_all(arr[k : k + 64]) for k in range(0, len(arr), 64)])


def _split_at(target: Polygon, seg: LineString) -> tuple[Polygon, np.ndarray]:
    """``target`` with the overlap's ends inserted as vertices, and flags for the edges that do
    not lie on the overlap (the ones to be seen)."""
    ring = np.asarray(orient(target, sign=1.0).exterior.coords, dtype=float)[:-1]
    ends = np.asarray(seg.coords, dtype=float)
    pts: list[np.ndarray] = []
    for k in range(len(ring)):
        p0, p1 = ring[k], ring[(k + 1) % len(ring)]
        pts.append(p0)
        u = p1 - p0
        ll = float(u @ u)
        inner = []
        for e in ends:
            s = float((e - p0) @ u) / ll
            off = abs(u[0] * (e[1] - p0[1]) - u[1] * (e[0] - p0[0])) / math.sqrt(ll)
            if 1e-9 < s < 1 - 1e-9 and off < 1e-9 * max(1.0, math.sqrt(ll)):
                inner.append((s, p0 + s * u))
        pts.extend(p for _, p in sorted(inner, key=lambda t: t[0]))
    poly = Polygon(pts)
    c = np.asarray(poly.exterior.coords, dtype=float)
    mids = 0.5 * (c[:-1] + c[1:])
    on = shapely.distance(seg, shapely.points(mids)) < 1e-9 * max(1.0, seg.length)
    return poly, ~on


def _nonoverlap_seen(env: Environment, target: Polygon, seg: LineString) -> BaseGeometry:
    poly, flags = _split_at(target, seg)
    return _seen(env, poly, flags)


def _common_rotated(a: Polygon, q: np.ndarray, lo: float, hi: float) -> Region:
    """Points inside ``A(q, theta)`` for every ``theta`` in ``[lo, hi]`` (an inner bound)."""
    r = float(np.hypot(*np.asarray(a.exterior.coords).T).max())
    k = max(2, math.ceil((hi - lo) / math.radians(0.5)) + 1)
    ts = np.linspace(lo, hi, k)
    common: BaseGeometry = _placed(a, q, float(ts[0]))
    for t in ts[1:]:
        common = common.intersection(_placed(a, q, float(t)))
    # Between two samples a point of A moves at most r * half the spacing.
    return as_region(common.buffer(-r * 0.5 * (ts[1] - ts[0])))


def _sees_some(env: Environment, k: Region) -> BaseGeometry:
    parts = [partial_visibility(env, p) for p in polygons_of(k) if p.area > 0.0]
    return shapely.union_all(parts) if parts else Polygon()


def _intervals(rng: tuple[float, float], step: float) -> np.ndarray:
    n = max(1, math.ceil((rng[1] - rng[0]) / step - 1e-12))
    return np.linspace(rng[0], rng[1], n + 1)


def rotating_edr_placements(
    env: Environment,
    body: Any,
    goal: Any,
    failure: Any,
    goal_angles: Any,
    failure_angles: Any,
    *,
    angle_step: float = DEFAULT_ANGLE_STEP,
) -> RotatingEDR:
    """EDR placements when the target's orientation at the goal and failure points is unknown.

    Parameters
    ----------
    env
        The environment.
    body
        The target in its body frame, reference point at the origin [m].
    goal, failure
        The reference point's positions ``(x, y)`` [m] (paper 5.1, discrete regions).
    goal_angles, failure_angles
        The orientation ranges ``[a0, a1]`` [rad] the target may have there.
    angle_step
        The largest orientation interval of the bounds [rad].

    Returns
    -------
    RotatingEDR

    Raises
    ------
    SceneError
        A malformed input, or a target that at some orientation in its range overlaps an
        obstacle or leaves the room.
    """
    env = as_environment(env)
    a = as_polygon(body, "target")
    g = np.asarray(as_point(goal, "goal"))
    h = np.asarray(as_point(failure, "failure"))
    rg, rh = _angles(goal_angles, "goal_angles"), _angles(failure_angles, "failure_angles")
    if isinstance(angle_step, bool) or not isinstance(angle_step, (int, float)):
        raise SceneError(f"angle_step: expected radians, got {angle_step!r:.60}")
    if not math.isfinite(angle_step) or angle_step <= 0.0:
        raise SceneError(f"angle_step: must be a finite angle > 0 rad, got {angle_step}")
    swept = []
    for q, rng, what in ((g, rg, "goal"), (h, rh, "failure")):
        # The area the target covers over its orientation range (sampled finely, then grown by
        # what a point moves between samples), validated like any target.
        ts = np.linspace(rng[0], rng[1], max(2, math.ceil((rng[1] - rng[0]) / 0.01) + 1))
        cover = shapely.union_all([_placed(a, q, float(t)) for t in ts])
        r = float(np.hypot(*np.asarray(a.exterior.coords).T).max())
        cover = cover.buffer(r * 0.5 * (ts[1] - ts[0]) if len(ts) > 1 else 0.0)
        env.validate_target(_placed(a, q, rng[0]), f"target (at the {what})")
        outside = cover.difference(env.boundary).area
        blocked = cover.intersection(env.obstacle_union).area if env.obstacles else 0.0
        if outside > 1e-6 * cover.area or blocked > 1e-6 * cover.area:
            raise SceneError(f"target: rotating through its {what} range it leaves free space")
        swept.append(cover)
    critical = tuple(critical_poses(a, g, h, rg, rh))
    confusable_parts = []
    nonoverlap = []
    for pose in critical:
        for q, theta in ((g, pose.angle_goal), (h, pose.angle_failure)):
            placed = _placed(a, q, theta)
            seen_any = partial_visibility(env, placed)
            seen_good = _nonoverlap_seen(env, placed, pose.overlap)
            nonoverlap.append(seen_good)
            confusable_parts.append(as_region(seen_any.difference(seen_good)))
    inner: BaseGeometry = env.free_space
    outer: BaseGeometry = env.free_space
    n_int = 0
    for q, rng in ((g, rg), (h, rh)):
        edges = _intervals(rng, angle_step)
        for lo, hi in itertools.pairwise(edges):
            inner = inner.intersection(_sees_some(env, _common_rotated(a, q, lo, hi)))
            n_int += 1
        for t in edges:
            outer = outer.intersection(partial_visibility(env, _placed(a, q, float(t))))
    for seen_good in nonoverlap:
        inner = inner.intersection(seen_good)
        outer = outer.intersection(seen_good)
    clear = env.free_space.difference(shapely.union_all(swept))
    rec = as_region(inner.intersection(outer).intersection(clear))
    out = as_region(outer.intersection(clear))
    conf = (
        as_region(shapely.union_all(confusable_parts).intersection(clear))
        if critical
        else Polygon()
    )
    return RotatingEDR(rec, out, conf, critical, float(angle_step), n_int)

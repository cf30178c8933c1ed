"""Oracles for touching obstacles (pinch points), written without angular sweeps.

**Partial visibility** (paper 3.2.1), with a point where obstacles touch counted as closed: a
sensor at ``p`` sees the target iff some point ``y`` of the target's boundary has a segment
``[p, y]`` that meets no wall or obstacle edge at all, closed edges included, except on a set
of measure zero. For each target edge ``y(s) = a + s (b - a)``, each environment edge
``[c, d]`` blocks the closed interval of ``s`` for which ``[p, y(s)]`` meets it: ``y(s)`` in
the wedge of directions from ``p`` spanned by ``c`` and ``d``, on the far side of the line
``cd`` (three linear inequalities in ``s``). The sensor sees the target iff, for some target
edge, the closed intervals leave part of ``[0, 1]`` uncovered, which then has positive length.
A line through a pinch point is blocked by the closed edges that meet there; a line grazing a
vertex is blocked too, which changes nothing of positive measure. The target itself never
occludes (a sight line into it meets its boundary first). Floating point decides where the
gaps and overlaps are clear; otherwise the same intervals are computed in
:class:`fractions.Fraction` from the scene's float coordinates.

**Where free space pinches**: near a pinch point ``c`` the free space falls apart: its part in a
small disc around ``c`` has two or more pieces that meet only at ``c`` (:func:`local_pieces`).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from visplan.environment import Environment

#: Gaps and overlaps (in the edge parameter s) that floating point decides without help.
_CLEAR = 1e-7


def wall_and_obstacle_edges(env: Environment) -> np.ndarray:
    """Every edge of the room and the obstacles (holes too), ``(N, 2, 2)``, from shapely."""
    segs = []
    for poly in (env.boundary, *env.obstacles):
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords, dtype=float)
            segs.append(np.stack([c[:-1], c[1:]], axis=1))
    return np.concatenate(segs)


def _cross(ox, oy, ax, ay, bx, by):
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def _intervals_float(p: np.ndarray, segs: np.ndarray, a: np.ndarray, b: np.ndarray):
    """``(lo, hi)`` arrays over the environment edges (empty where ``lo > hi``)."""
    px, py = p
    c, d = segs[:, 0].copy(), segs[:, 1].copy()
    o = _cross(px, py, c[:, 0], c[:, 1], d[:, 0], d[:, 1])
    flip = o < 0
    c[flip], d[flip] = d[flip].copy(), c[flip].copy()
    keep = o != 0  # collinear with p: blocks a single direction at most
    lo = np.zeros(len(segs))
    hi = np.ones(len(segs))

    def half(f0: np.ndarray, f1: np.ndarray) -> None:
        # f(s) = f0 + s (f1 - f0) >= 0 on [0, 1]
        nonlocal lo, hi
        with np.errstate(divide="ignore", invalid="ignore"):
            t = f0 / (f0 - f1)
        lo = np.where((f0 < 0) & (f1 >= 0), np.maximum(lo, t), lo)
        hi = np.where((f0 >= 0) & (f1 < 0), np.minimum(hi, t), hi)
        dead = (f0 < 0) & (f1 < 0)
        lo = np.where(dead, 2.0, lo)

    half(_cross(px, py, c[:, 0], c[:, 1], a[0], a[1]), _cross(px, py, c[:, 0], c[:, 1], b[0], b[1]))
    half(_cross(px, py, a[0], a[1], d[:, 0], d[:, 1]), _cross(px, py, b[0], b[1], d[:, 0], d[:, 1]))
    half(
        -_cross(c[:, 0], c[:, 1], d[:, 0], d[:, 1], a[0], a[1]),
        -_cross(c[:, 0], c[:, 1], d[:, 0], d[:, 1], b[0], b[1]),
    )
    lo = np.where(keep, lo, 2.0)
    return lo, hi


def _uncovered(lo, hi) -> tuple[object, object]:
    """The longest gap of [0, 1] left by the closed intervals, and the smallest overlap
    between consecutive intervals of the cover (both as the inputs' number type)."""
    iv = sorted((lo[i], hi[i]) for i in range(len(lo)) if lo[i] <= hi[i])
    reach = 0 * (lo[0] if len(lo) else 0)
    gap = None
    overlap = None
    for s0, s1 in iv:
        if s0 > reach:
            gap = max(gap, s0 - reach) if gap is not None else s0 - reach
        else:
            ov = min(reach, s1) - s0
            overlap = min(overlap, ov) if overlap is not None else ov
        reach = max(reach, s1)
    if reach < 1:
        gap = max(gap, 1 - reach) if gap is not None else 1 - reach
    return gap, overlap


def _exact_edge_visible(p, segs: np.ndarray, a, b) -> bool:
    Q = Fraction
    px, py = Q(float(p[0])), Q(float(p[1]))
    ax, ay, bx, by = (Q(float(v)) for v in (a[0], a[1], b[0], b[1]))
    lo_all, hi_all = [], []
    for (cx, cy), (dx, dy) in segs:
        cx, cy, dx, dy = Q(float(cx)), Q(float(cy)), Q(float(dx)), Q(float(dy))
        o = _cross(px, py, cx, cy, dx, dy)
        if o == 0:
            continue
        if o < 0:
            cx, cy, dx, dy = dx, dy, cx, cy
        lo, hi = Q(0), Q(1)
        for f0, f1 in (
            (_cross(px, py, cx, cy, ax, ay), _cross(px, py, cx, cy, bx, by)),
            (_cross(px, py, ax, ay, dx, dy), _cross(px, py, bx, by, dx, dy)),
            (-_cross(cx, cy, dx, dy, ax, ay), -_cross(cx, cy, dx, dy, bx, by)),
        ):
            if f0 < 0 and f1 < 0:
                lo, hi = Q(2), Q(1)
                break
            if f0 < 0 <= f1:
                lo = max(lo, f0 / (f0 - f1))
            elif f1 < 0 <= f0:
                hi = min(hi, f0 / (f0 - f1))
        lo_all.append(lo)
        hi_all.append(hi)
    gap, _ = _uncovered(lo_all, hi_all)
    return gap is not None and gap > 0


def sees_partially_closed(env: Environment, target: Polygon, p: tuple[float, float]) -> bool:
    """Whether a sensor at ``p`` (in free space, outside the target) sees part of ``target``,
    pinch points closed (module notes)."""
    pt = Point(p)
    if not env.free_space.covers(pt) or target.covers(pt):
        return False
    segs = wall_and_obstacle_edges(env)
    pv = np.asarray(p, dtype=float)
    tc = np.asarray(target.exterior.coords, dtype=float)
    undecided = []
    for k in range(len(tc) - 1):
        a, b = tc[k], tc[k + 1]
        lo, hi = _intervals_float(pv, segs, a, b)
        gap, overlap = _uncovered(lo, hi)
        if gap is not None and gap > _CLEAR:
            return True
        if gap is None and (overlap is None or overlap > _CLEAR):
            continue  # covered with room to spare
        undecided.append((a, b))
    return any(_exact_edge_visible(pv, segs, a, b) for a, b in undecided)


def local_pieces(env: Environment, c: tuple[float, float], radius: float) -> int:
    """How many pieces the free space falls into within ``radius`` of ``c`` (near a pinch
    point: two or more, meeting only at ``c``)."""
    near = env.free_space.intersection(Point(c).buffer(radius, quad_segs=32))
    # Pieces that only touch at c are separate polygons of a valid result.
    return len([g for g in shapely.get_parts(near) if g.area > 0])

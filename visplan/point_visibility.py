"""What one sensor placement sees: its visibility polygon and the directions that reach a target.

These are the per-placement predicates behind the exact regions of :mod:`visplan.swept_exact`
and :mod:`visplan.aim_cone`: a region is cut into faces by every curve on which the answer can
change, and one point of each face is asked. They are computed by angular sweeps around the
placement ``p``: between two consecutive directions towards vertices, the first edge a ray
from ``p`` meets cannot change (edges of a valid scene do not cross), so one ray per angular
interval decides the whole interval.

Frames and units: world frame, metres, radians counter-clockwise from +x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from visplan.environment import Environment
from visplan.geometry import polygons_of, ring_edges

__all__ = [
    "TargetDirections",
    "first_hits",
    "pass_through_vertices",
    "target_directions",
    "visibility_polygon",
]

#: Angular offset of the rays cast just beside each vertex direction [rad]; the polygon's
#: vertices are off by at most this times the room's size.
_BESIDE = 1e-9
_TWO_PI = 2.0 * math.pi


def pass_through_vertices(env: Environment) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The vertices of free space where a sight line can graze: reflex corners of free space.

    These are the convex corners of obstacles and the reflex corners of the room; only they can
    bound a shadow (paper 3.2.1, the visibility graph's vertices).

    Returns
    -------
    vertex, previous, following : ndarray, shape (V, 2)
        Each vertex and its two neighbours along its ring [m].
    """
    out_v, out_p, out_n = [], [], []
    for part in polygons_of(env.free_space):
        # Oriented so that free space is on the left of every ring (exterior CCW, holes CW).
        part = orient(part, sign=1.0)
        for ring in (part.exterior, *part.interiors):
            c = np.asarray(ring.coords, dtype=float)[:-1]
            prev, nxt = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
            u, w = c - prev, nxt - c
            turn = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
            reflex = turn < 0.0
            out_v.append(c[reflex])
            out_p.append(prev[reflex])
            out_n.append(nxt[reflex])
    if not out_v:
        empty = np.zeros((0, 2))
        return empty, empty, empty
    return np.concatenate(out_v), np.concatenate(out_p), np.concatenate(out_n)


def first_hits(
    p: np.ndarray, angles: np.ndarray, edges: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The first edge each ray from ``p`` meets, and how far along the ray.

    Parameters
    ----------
    p : ndarray, shape (2,)
        The ray origin [m].
    angles : ndarray, shape (R,)
        Ray directions [rad].
    edges : ndarray, shape (E, 2, 2)
        Segments [m].

    Returns
    -------
    distance : ndarray, shape (R,)
        Distance to the first hit [m] (inf where no edge is met).
    edge : ndarray of int, shape (R,)
        Index of the edge hit first (-1 where none).
    """
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    a, f = edges[:, 0], edges[:, 1] - edges[:, 0]
    w = a - p
    den = d[:, None, 0] * f[None, :, 1] - d[:, None, 1] * f[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[None, :, 0] * f[None, :, 1] - w[None, :, 1] * f[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    ok = (np.abs(den) > 1e-300) & (s > 0.0) & (u >= -1e-12) & (u <= 1.0 + 1e-12)
    s = np.where(ok, s, np.inf)
    k = np.argmin(s, axis=1)
    dist = s[np.arange(len(angles)), k]
    return dist, np.where(np.isfinite(dist), k, -1)


def _free_edges(env: Environment) -> np.ndarray:
    return ring_edges(polygons_of(env.free_space))


def visibility_polygon(env: Environment, p: tuple[float, float] | np.ndarray) -> Polygon:
    """The visibility polygon of a placement ``p`` in free space (closed, star-shaped) [m].

    Rays are cast at every vertex direction and just beside it, so the polygon's vertices at
    obstacle corners are off by at most about ``1e-9`` rad times the room's size.
    """
    pv = np.asarray(p, dtype=float)
    edges = _free_edges(env)
    verts = edges[:, 0]
    base = np.arctan2(verts[:, 1] - pv[1], verts[:, 0] - pv[0])
    angles = np.unique(np.concatenate([base - _BESIDE, base, base + _BESIDE]) % _TWO_PI)
    dist, _ = first_hits(pv, angles, edges)
    keep = np.isfinite(dist)
    pts = pv + dist[keep, None] * np.column_stack([np.cos(angles[keep]), np.sin(angles[keep])])
    return Polygon(pts)


@dataclass(frozen=True)
class TargetDirections:
    """The directions in which a ray from a placement reaches the target before any obstacle.

    Attributes
    ----------
    runs : ndarray, shape (K, 2)
        Maximal angular intervals ``[start, end]`` [rad], counter-clockwise, ``start`` in
        ``[0, 2 pi)``, ``end > start`` (a run may pass through angle 0).
    widest : float
        The widest run's width [rad] (0 when the target is hidden; 2 pi cannot occur outside it).
    aim : float
        The middle of the widest run [rad] (nan when hidden): the best heading.
    """

    runs: np.ndarray
    widest: float
    aim: float


def target_directions(
    env: Environment, target: Polygon, p: tuple[float, float] | np.ndarray
) -> TargetDirections:
    """The directions from ``p`` whose first hit is the target (paper section 4's cone test).

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in world coordinates [m], in free space.
    p
        The placement [m], in free space outside the target.

    Returns
    -------
    TargetDirections
    """
    pv = np.asarray(p, dtype=float)
    env_edges = _free_edges(env)
    tgt_edges = ring_edges([target])
    edges = np.concatenate([env_edges, tgt_edges])
    verts = edges[:, 0]
    cuts = np.unique(np.arctan2(verts[:, 1] - pv[1], verts[:, 0] - pv[0]) % _TWO_PI)
    nxt = np.append(cuts[1:], cuts[0] + _TWO_PI)
    mids = 0.5 * (cuts + nxt)
    _, hit = first_hits(pv, mids, edges)
    seen = hit >= len(env_edges)
    runs = _runs(cuts, nxt, seen)
    if len(runs) == 0:
        return TargetDirections(np.zeros((0, 2)), 0.0, math.nan)
    width = runs[:, 1] - runs[:, 0]
    k = int(np.argmax(width))
    return TargetDirections(runs, float(width[k]), float((runs[k, 0] + width[k] / 2) % _TWO_PI))


def _runs(lo: np.ndarray, hi: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """Merge consecutive seen intervals ``[lo, hi]`` (in angular order, cyclic) into runs."""
    n = len(seen)
    if not seen.any():
        return np.zeros((0, 2))
    if seen.all():  # pragma: no cover - only from inside a target that surrounds p
        return np.array([[0.0, _TWO_PI]])
    # Start just after an unseen interval so that no run is cut at the seam.
    s = int(np.argmin(seen))
    idx = (np.arange(n) + s + 1) % n
    wrap = np.where(idx <= s, _TWO_PI, 0.0)
    a, b, on = lo[idx] + wrap, hi[idx] + wrap, seen[idx]
    edges = np.diff(np.concatenate([[0], on.astype(int), [0]]))
    first, last = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    out = np.column_stack([a[first], b[last]])
    return out - (np.floor(out[:, 0] / _TWO_PI) * _TWO_PI)[:, None]

"""Independent collision oracles for disc robots, written without shapely.

A disc of radius ``r`` at ``c`` is free iff ``c`` lies inside the boundary polygon, outside every
(raw, unmerged) obstacle polygon, and at least ``r`` from every edge of all of them. Inside-ness
is an even-odd ray cast and distances are point-to-segment projections, all in numpy; a path is
sampled every ``step`` (1 cm by default). None of this shares code with visplan.motion, which
uses GEOS distances on the merged obstacles and whole segments.
"""

from __future__ import annotations

import itertools

import numpy as np

from visplan.environment import Environment


def _rings(env: Environment) -> list[np.ndarray]:
    rings = [np.asarray(env.boundary.exterior.coords, dtype=float)]
    rings += [np.asarray(o.exterior.coords, dtype=float) for o in env.raw_obstacles]
    return rings


def _inside(ring: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Even-odd ray casting towards +x; ``ring`` closed (first == last)."""
    a, b = ring[:-1], ring[1:]
    px, py = pts[:, 0:1], pts[:, 1:2]
    crosses = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (
            b[None, :, 1] - a[None, :, 1]
        )
    return (np.count_nonzero(crosses & (px < xint), axis=1) % 2) == 1


def clearance(env: Environment, pts: np.ndarray) -> np.ndarray:
    """Signed clearance [m] of each point: distance to the nearest wall or obstacle edge, and
    negative (minus that distance) where the point is outside the room or inside an obstacle."""
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    rings = _rings(env)
    segs = np.concatenate([np.stack([r[:-1], r[1:]], axis=1) for r in rings])
    a, b = segs[:, 0], segs[:, 1]
    d = b - a
    ll = np.maximum((d * d).sum(axis=1), 1e-300)
    out = np.empty(len(pts))
    for lo in range(0, len(pts), 2000):
        p = pts[lo : lo + 2000]
        t = np.clip(((p[:, None, :] - a[None]) * d[None]).sum(axis=2) / ll[None], 0.0, 1.0)
        q = a[None] + t[..., None] * d[None]
        out[lo : lo + 2000] = np.sqrt(((p[:, None, :] - q) ** 2).sum(axis=2)).min(axis=1)
    bad = ~_inside(rings[0], pts)
    for r in rings[1:]:
        bad |= _inside(r, pts)
    out[bad] = -out[bad]
    return out


def sample_path(points: np.ndarray, step: float = 0.01) -> np.ndarray:
    """Points along the polyline every ``step`` [m] at most, both ends of each stretch included."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) == 1:
        return p
    chunks = []
    for a, b in itertools.pairwise(p):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        f = np.linspace(0.0, 1.0, n + 1)[:, None]
        chunks.append(a + f * (b - a))
    return np.concatenate(chunks)


def path_clearance(env: Environment, points: np.ndarray, step: float = 0.01) -> float:
    """The smallest clearance [m] of the centre along the sampled polyline."""
    return float(clearance(env, sample_path(points, step)).min())


def assert_path_free(
    env: Environment, points: np.ndarray, radius: float, step: float = 0.01
) -> None:
    """Fail unless the disc stays in free space at every sample of the path (1e-6 m slack)."""
    c = path_clearance(env, points, step)
    assert c >= radius - 1e-6, f"disc of {radius} m collides along the path (clearance {c:.6f} m)"

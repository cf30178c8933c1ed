"""Sensor aim uncertainty in the partial visibility model (paper section 4).

A sensor whose heading may be off by up to ``epsilon`` cannot rely on angularly narrow wedges of
visibility (the paper's Figure 10). After the visibility triangles of section 3.2.1 are built,
the triangles at each vertex that are adjacent and end on the same polygon are merged into
*visibility polygons*; each one's *core triangle* (the largest triangle inscribed in it with
its apex at the vertex, spanning its whole angle) is kept when its apex angle is at least
``epsilon`` and dropped otherwise. The union of the kept core triangles is a conservative
region: it lies inside the unfiltered partial visibility region.

Units: metres and radians, world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from visplan.triangle_fans import VisibilityTriangles

__all__ = ["VisibilityPolygon", "aim_filtered_triangles", "core_triangle", "visibility_polygons"]

#: A visibility polygon spans less than this [rad], so that its core triangle exists (a
#: triangle's apex angle is below pi); a wider run is split.
MAX_SPAN = math.pi - 1e-6


@dataclass(frozen=True)
class VisibilityPolygon:
    """Adjacent visibility triangles at one apex that end on the same polygon (paper 4).

    Attributes
    ----------
    apex : ndarray, shape (2,)
        The vertex [m].
    angle0, angle1 : float
        The directions of its two outer sides [rad], ``angle0 < angle1``.
    chain : ndarray, shape (K, 2)
        Its far boundary, in angular order [m]: the polygon is ``apex, chain[0], ..., chain[-1]``.
    far_polygon : int
        The polygon it ends on (see :data:`visplan.triangle_fans.TARGET`).
    kind : int
        The kind of its triangles (forward, backward or direct).
    """

    apex: np.ndarray
    angle0: float
    angle1: float
    chain: np.ndarray
    far_polygon: int
    kind: int

    @property
    def apex_angle(self) -> float:
        """The angle it subtends at its apex [rad]."""
        return self.angle1 - self.angle0

    def polygon(self) -> Polygon:
        """The visibility polygon itself (a star-shaped fan around the apex)."""
        return Polygon(np.vstack([self.apex, self.chain]))


def visibility_polygons(tri: VisibilityTriangles) -> list[VisibilityPolygon]:
    """Merge adjacent triangles of one run that end on the same polygon (paper 4, definition 1).

    A merged polygon never spans ``MAX_SPAN`` or more; a wider run of triangles on one polygon
    is cut at a triangle side.
    """
    out: list[VisibilityPolygon] = []
    n = len(tri)
    if n == 0:
        return out
    start = 0
    for k in range(1, n + 1):
        cut = (
            k == n
            or tri.run[k] != tri.run[k - 1]
            or tri.far_polygon[k] != tri.far_polygon[k - 1]
            or tri.angle1[k] - tri.angle0[start] >= MAX_SPAN
        )
        if not cut:
            continue
        chain = np.empty((2 * (k - start), 2))
        chain[0::2] = tri.p0[start:k]
        chain[1::2] = tri.p1[start:k]
        out.append(
            VisibilityPolygon(
                apex=tri.apex[start].copy(),
                angle0=float(tri.angle0[start]),
                angle1=float(tri.angle1[k - 1]),
                chain=chain,
                far_polygon=int(tri.far_polygon[start]),
                kind=int(tri.kind[start]),
            )
        )
        start = k
    return out


def core_triangle(vp: VisibilityPolygon) -> np.ndarray | None:
    """The core triangle of a visibility polygon (paper 4, definition 2), or None if degenerate.

    The triangle has its apex at ``vp.apex``, its sides along the polygon's two outer sides, and
    the largest area among such triangles inscribed in the polygon. With ``u0``, ``u1`` the unit
    vectors of the sides, the base runs from ``s u0`` to ``t u1``; writing every chain point as
    ``a u0 + b u1`` (a, b >= 0), the base stays inside iff ``a / s + b / t >= 1`` for all of
    them (between two chain points both the chain and the base are straight and the span is
    below pi). In ``x = 1/s, y = 1/t`` the constraints are half-planes and ``x y`` is minimised
    at a vertex of their intersection, so the vertices are enumerated.

    Returns
    -------
    ndarray of shape (3, 2) or None
        ``apex, apex + s u0, apex + t u1`` [m].
    """
    span = vp.angle1 - vp.angle0
    if not 0.0 < span < math.pi:
        return None
    u0 = np.array([math.cos(vp.angle0), math.sin(vp.angle0)])
    u1 = np.array([math.cos(vp.angle1), math.sin(vp.angle1)])
    det = u0[0] * u1[1] - u0[1] * u1[0]
    q = vp.chain - vp.apex
    a = np.maximum((q[:, 0] * u1[1] - q[:, 1] * u1[0]) / det, 0.0)
    b = np.maximum((u0[0] * q[:, 1] - u0[1] * q[:, 0]) / det, 0.0)
    if not (a[0] > 0.0 and b[-1] > 0.0):
        return None
    # Candidate vertices: pairs of constraint lines a_i x + b_i y = 1, and the two axis bounds.
    lines = np.column_stack([a, b])
    lines = np.vstack([lines, [a[0], 0.0], [0.0, b[-1]]])
    i, j = np.triu_indices(len(lines), k=1)
    m00, m01 = lines[i, 0], lines[i, 1]
    m10, m11 = lines[j, 0], lines[j, 1]
    d = m00 * m11 - m01 * m10
    good = np.abs(d) > 1e-300
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (m11 - m01) / d
        y = (m00 - m10) / d
    good &= (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if not good.any():
        return None
    x, y = x[good], y[good]
    slack = lines[:, :1] * x[None, :] + lines[:, 1:] * y[None, :]
    feasible = (slack >= 1.0 - 1e-9).all(axis=0)
    if not feasible.any():
        return None
    x, y = x[feasible], y[feasible]
    best = int(np.argmin(x * y))
    # A hair inside, so that rounding never puts the triangle outside its polygon.
    s, t = (1.0 - 1e-9) / x[best], (1.0 - 1e-9) / y[best]
    return np.array([vp.apex, vp.apex + s * u0, vp.apex + t * u1])


def aim_filtered_triangles(tri: VisibilityTriangles, aim_uncertainty: float) -> np.ndarray:
    """The core triangles whose apex angle is at least ``aim_uncertainty`` [rad] (paper 4).

    Returns
    -------
    ndarray of shapely Polygons
        The epsilon-fat core triangles; their union is the aim-filtered region.
    """
    kept = []
    for vp in visibility_polygons(tri):
        if vp.apex_angle < aim_uncertainty:
            continue
        core = core_triangle(vp)
        if core is not None:
            kept.append(core)
    if not kept:
        return np.empty(0, dtype=object)
    arr = np.stack(kept)
    return shapely.polygons(np.concatenate([arr, arr[:, :1]], axis=1))

"""Bodies as data: the parts of a compound body, a prism's mesh, a contact (no pybullet here).

:class:`sim.bullet.BulletClient` builds bodies from :class:`Shape` parts and answers contact
queries with :class:`Contact` records; the rest of :mod:`sim` (people, decoys, tests) describes
bodies with these types without importing pybullet. :func:`prism_mesh` is the flat-shaded
triangle mesh of an extruded convex polygon, :func:`yaw_quat` the quaternion of a yaw.

Frames and units: world or body frame (x east, y north, z up), metres, radians; quaternions
``(x, y, z, w)`` as pybullet takes them; colours ``(r, g, b, a)`` in [0, 1].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["RGBA", "Contact", "Quat", "Shape", "Vec3", "prism_mesh", "yaw_quat"]

RGBA = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class Shape:
    """One rigid part of a compound body, in the body's frame.

    Attributes
    ----------
    kind : str
        ``"box"`` (``size`` = half extents), ``"cylinder"`` (``size`` = (radius, length),
        axis +z), ``"sphere"`` (``size`` = (radius,)) or ``"prism"`` (``footprint`` = convex
        polygon (k, 2) [m] extruded from ``size[0]`` to ``size[1]`` in z).
    size : tuple of float
        See ``kind`` [m].
    offset : tuple of float
        Position of the part in the body frame [m].
    rgba : tuple of float
        Colour, components in [0, 1].
    footprint : tuple of (x, y), optional
        Convex footprint of a prism, counter-clockwise [m].
    """

    kind: str
    size: tuple[float, ...]
    offset: Vec3 = (0.0, 0.0, 0.0)
    rgba: RGBA = (0.5, 0.5, 0.5, 1.0)
    footprint: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Contact:
    """One contact point reported by Bullet.

    Attributes
    ----------
    other : str
        Name of the other body.
    link : int
        Link index on the queried body (-1 is the base).
    other_link : int
        Link index on the other body.
    distance : float
        Signed distance [m]; negative is penetration.
    position : tuple of float
        Contact point on the queried body, world frame [m].
    """

    other: str
    link: int
    other_link: int
    distance: float
    position: Vec3


def prism_mesh(
    footprint: Sequence[tuple[float, float]],
    z0: float,
    z1: float,
    *,
    bottom: bool = True,
) -> tuple[list[list[float]], list[int], list[list[float]]]:
    """Vertices, triangle indices and per-vertex normals of an extruded convex polygon.

    Every face gets its own vertices so that the tiny renderer shades it flat (hard edges are
    what the vision loop's Canny detector sees). The tiny renderer does not cull faces, so
    faces that can never be seen (the bottom of a body standing on the floor) are best left
    out: they cost fill time and z-fight with the floor.
    """
    pts = [(float(x), float(y)) for x, y in footprint]
    k = len(pts)
    verts: list[list[float]] = []
    norms: list[list[float]] = []
    idx: list[int] = []

    def face(poly: list[list[float]], normal: list[float]) -> None:
        base = len(verts)
        verts.extend(poly)
        norms.extend([normal] * len(poly))
        for i in range(1, len(poly) - 1):
            idx.extend((base, base + i, base + i + 1))

    face([[x, y, z1] for x, y in pts], [0.0, 0.0, 1.0])
    if bottom:
        face([[x, y, z0] for x, y in reversed(pts)], [0.0, 0.0, -1.0])
    for i in range(k):
        (xa, ya), (xb, yb) = pts[i], pts[(i + 1) % k]
        length = math.hypot(xb - xa, yb - ya)
        if length <= 1e-12:
            continue
        n = [(yb - ya) / length, -(xb - xa) / length, 0.0]
        face([[xa, ya, z0], [xb, yb, z0], [xb, yb, z1], [xa, ya, z1]], n)
    return verts, idx, norms


def yaw_quat(yaw: float) -> Quat:
    """The quaternion ``(x, y, z, w)`` of a rotation by ``yaw`` [rad] about +z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))

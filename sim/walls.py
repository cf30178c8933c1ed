"""The walls of a simulated lab seen from above: boundary walls, doors and corridors.

:func:`wall_rectangles` gives the rectangles :class:`sim.world.World` extrudes into walls: one
``wall_thickness`` deep outside each boundary edge of the scene (split at every door) and, beyond
every door, a corridor as wide as the door and ``corridor_length`` long, walled on both sides
and closed at its far end. :func:`wall_footprint` is their union outside the room. Coordinates
are world (x, y) in metres.
"""

from __future__ import annotations

import math

import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from visplan.conditions import door_normal
from visplan.scene import Scene

__all__ = ["wall_footprint", "wall_rectangles"]


def wall_rectangles(scene: Scene, wall_thickness: float, corridor_length: float) -> list[Polygon]:
    """The walls as rectangles [m]: one per boundary edge (split at doors) and per corridor wall.

    Each boundary edge gets a rectangle ``wall_thickness`` deep on its outer side, extended by
    the thickness at convex corners so that corners close (at reflex corners the neighbours
    overlap outside the room already). A door on an edge splits its rectangle. Each door gets
    a corridor as wide as the door and ``corridor_length`` long beyond the wall: two side walls
    and an end wall.
    """
    t = wall_thickness
    ring = list(scene.environment.boundary.exterior.coords)[:-1]
    n = len(ring)
    tol = 1e-6 * scene.environment.scale
    out: list[Polygon] = []

    def rect(origin, along, normal, s0, s1, d0, d1) -> Polygon:  # type: ignore[no-untyped-def]
        ox, oy = origin
        pts = [
            (ox + along[0] * s + normal[0] * d, oy + along[1] * s + normal[1] * d)
            for s, d in ((s0, d0), (s1, d0), (s1, d1), (s0, d1))
        ]
        return orient(Polygon(pts), 1.0)

    def convex(i: int) -> bool:
        (ax, ay), (bx, by), (cx, cy) = ring[i - 1], ring[i], ring[(i + 1) % n]
        return (bx - ax) * (cy - by) - (by - ay) * (cx - bx) > 0

    for i in range(n):
        a, b = ring[i], ring[(i + 1) % n]
        length = math.dist(a, b)
        if length <= tol:
            continue
        d = ((b[0] - a[0]) / length, (b[1] - a[1]) / length)
        normal = (d[1], -d[0])  # outward for a counter-clockwise ring
        lo = -t if convex(i) else 0.0
        hi = length + (t if convex((i + 1) % n) else 0.0)
        gaps = []
        for door in scene.doors:
            ss = []
            for q in (door.a, door.b):
                rel = (q[0] - a[0], q[1] - a[1])
                if abs(rel[0] * normal[0] + rel[1] * normal[1]) > tol:
                    break
                ss.append(rel[0] * d[0] + rel[1] * d[1])
            else:
                s0, s1 = sorted(ss)
                if s1 > -tol and s0 < length + tol:
                    gaps.append((s0, s1))
        cursor = lo
        for s0, s1 in sorted(gaps):
            if s0 - cursor > tol:
                out.append(rect(a, d, normal, cursor, s0, 0.0, t))
            cursor = max(cursor, s1)
        if hi - cursor > tol:
            out.append(rect(a, d, normal, cursor, hi, 0.0, t))
    for door in scene.doors:
        nrm = door_normal(scene, door)
        tangent = (-nrm[1], nrm[0])
        half = door.width / 2.0
        depth = t + corridor_length
        mid = door.midpoint
        out.append(rect(mid, tangent, nrm, half, half + t, 0.0, depth + t))
        out.append(rect(mid, tangent, nrm, -half - t, -half, 0.0, depth + t))
        out.append(rect(mid, tangent, nrm, -half, half, depth, depth + t))
    return out


def wall_footprint(
    scene: Scene, wall_thickness: float, corridor_length: float
) -> Polygon | MultiPolygon:
    """The walls seen from above (the union of :func:`wall_rectangles`) [m]."""
    union = shapely.union_all(wall_rectangles(scene, wall_thickness, corridor_length))
    return union.difference(scene.environment.boundary).buffer(0)

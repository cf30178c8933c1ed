"""The target's side of the visibility sweeps: its edges, their flags and its apexes (3.2.1, 5.1).

A sweep of :func:`visplan.visibility_graph.sweep_visibility_triangles` needs, from the target:
its edges in counter-clockwise order and which of them are to be seen (every edge, or the
one-sided segment target ``A'`` of the paper's section 5.1); the ends of the flagged edges and
their hull, towards which the pass-through sweeps are clipped; and the *apexes on the target*:
its own vertices and the environment vertices on its boundary, with the free arcs they are
swept over (as *direct* apexes, whose sweeps are their visibility polygons, and, when some
edges are unflagged, as *grazing* apexes, where a sight line can pass the target's own body).

Frames and units: world frame, metres, radians. Edges have the target's material on their left.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from visplan.direction_arcs import (
    beside,
    free_arcs,
    half_plane,
    intersect_arcs,
    outside_arc,
    pass_through_arcs,
    ring_wedges,
    wedge,
)
from visplan.edge_index import _EnvIndex

__all__: list[str] = []


def _edge_flags(visible: Sequence[bool] | np.ndarray | None, m: int, ccw: bool) -> np.ndarray:
    """Per-edge flags in counter-clockwise order (edge ``k`` from vertex ``k`` to ``k + 1``)."""
    if visible is None:
        return np.ones(m, dtype=bool)
    flags = np.asarray(visible, dtype=bool).reshape(-1)
    if len(flags) != m:
        raise ValueError(f"visible: expected one flag per target edge ({m}), got {len(flags)}")
    if ccw:
        return flags
    # Reversing the ring turns original edge m - 2 - k into edge k.
    return flags[(m - 2 - np.arange(m)) % m]


def _outward_arcs(tseg: np.ndarray) -> list[tuple[float, float]]:
    """Per target edge ``(m, 2, 2)``, the directions towards its outward side (material on its
    left) [rad]: ``half_plane`` of the edge reversed, in plain floats (the same subtractions
    and ``atan2`` on the same numbers, without numpy calls per edge)."""
    out = []
    for (x0, y0), (x1, y1) in tseg.tolist():
        lo = math.atan2(y0 - y1, x0 - x1)
        out.append((lo, lo + math.pi))
    return out


def _target_arcs(
    v: np.ndarray, tseg: np.ndarray, near: np.ndarray, tol: float
) -> list[tuple[float, float]]:
    """Material arcs of the target at a point ``v`` on or next to its boundary."""
    arcs: list[tuple[float, float]] = []
    m = len(tseg)
    for j in near:
        j = int(j)
        a, b = tseg[j]
        if np.hypot(*(a - v)) <= tol:
            arcs.append(wedge(v, tseg[(j - 1) % m], tseg[j]))
        elif np.hypot(*(b - v)) <= tol:
            continue
        else:
            arcs.append(half_plane(tseg[j]))
    return arcs


@dataclass
class _Target:
    """The target's pieces a sweep needs."""

    tc: np.ndarray  # (m, 2) counter-clockwise vertices
    tseg: np.ndarray  # (m, 2, 2) edges
    flags: np.ndarray  # (m,) edges to be seen
    masked: bool
    touching: np.ndarray  # env vertices on the target's boundary
    seen_ends: np.ndarray  # (k, 2) ends of the flagged edges
    seen_hull: BaseGeometry  # their convex hull (a polygon, or a segment)
    outward: list[tuple[float, float]]  # per edge, the directions to its outward side [rad]
    direct: list[tuple[np.ndarray, list[tuple[float, float]]]] = field(default_factory=list)
    grazing: list[tuple[np.ndarray, list[tuple[float, float]]]] = field(default_factory=list)

    @cached_property
    def seen_centroid(self) -> np.ndarray:
        """The hull's centroid [m] (asked for by every pass-through phase)."""
        return np.asarray(self.seen_hull.centroid.coords[0])

    @cached_property
    def seen_box(self) -> tuple[float, float, float, float]:
        """The hull's bounds [m]."""
        x0, y0, x1, y1 = self.seen_hull.bounds
        return float(x0), float(y0), float(x1), float(y1)


def _seen_ends(
    tc: np.ndarray, tseg: np.ndarray, flags: np.ndarray, target: Polygon
) -> tuple[np.ndarray, BaseGeometry]:
    """The ends of the flagged edges and their convex hull (all vertices: the target's)."""
    if flags.all():
        return tc, target.convex_hull
    ends = _unique_rows(tseg[flags].reshape(-1, 2))
    return ends, shapely.multipoints(ends).convex_hull


def _unique_rows(points: np.ndarray) -> np.ndarray:
    """``np.unique(points, axis=0)`` for points ``(k, 2)``: sorted by x, then y, each once.

    ``np.unique`` with an axis sorts the rows as records, which is slow on a few rows; a
    lexsort and a comparison with the previous row give the same rows in the same order. Only
    rows that compare equal but differ in their bits (``-0.0`` beside ``0.0``) could come out
    differently, so a zero coordinate (or a NaN) leaves the work to ``np.unique``.
    """
    if len(points) == 0 or not np.isfinite(points).all() or (points == 0.0).any():
        return np.unique(points, axis=0)
    p = points[np.lexsort((points[:, 1], points[:, 0]))]
    new = np.concatenate(([True], (p[1:, 0] != p[:-1, 0]) | (p[1:, 1] != p[:-1, 1])))
    return p[new]


def _apexes_on_target(
    idx: _EnvIndex, target: Polygon, tgt: _Target, silhouette: bool = False
) -> None:
    """The target's own vertices and the env vertices on its boundary: their free arcs, as
    direct apexes (their visibility polygons) and, with unflagged edges, grazing ones. With
    ``silhouette`` (a convex target, every edge flagged) a vertex's direct arc keeps only the
    directions outward of its incoming edge and not outward of its outgoing one.

    Only the free arcs beside the target's own material count: where the target touches a
    point at which obstacles meet (a pinch point), the other wedges around it are reached from
    the target only through that point, which blocks sight lines.
    """
    tol = idx.tol
    tseg, flags, m = tgt.tseg, tgt.flags, len(tgt.tseg)
    t_lines = shapely.linestrings(tseg)
    for ti in np.flatnonzero(tgt.touching):
        v = idx.ab[ti, 0]
        near_env = idx.tree.query(Point(v), predicate="dwithin", distance=tol)
        blocked = idx.blocked_at(int(ti), near_env)
        near_t = np.flatnonzero(shapely.dwithin(t_lines, Point(v), tol))
        own = _target_arcs(v, tseg, near_t, tol)
        free = beside(free_arcs([*blocked, *own]), own)
        if not tgt.masked:
            tgt.direct.append((v, free))
            continue
        on_seen = [int(j) for j in near_t if flags[j]]
        if on_seen:
            tgt.direct.append((v, intersect_arcs(free, [tgt.outward[j] for j in on_seen])))
        tgt.grazing.append((v, pass_through_arcs(free)))
    # One query for all the target's vertices; most have no environment edge near them.
    qk, qj = idx.tree.query(shapely.points(tgt.tc), predicate="dwithin", distance=tol)
    near_by_vertex: dict[int, list[int]] = {}
    for k, j in zip(qk.tolist(), qj.tolist(), strict=True):
        near_by_vertex.setdefault(k, []).append(j)
    wedges = ring_wedges(tgt.tc)
    for k in range(m):
        v = tgt.tc[k]
        own = [wedges[k]]
        near = k in near_by_vertex
        free = []
        if near:
            near_env = np.asarray(near_by_vertex[k], dtype=np.int64)
            free = beside(free_arcs([*own, *idx.touching_arcs(v, near_env)]), own)
        elif tgt.masked or not silhouette:
            # Nothing else there: the free arc is the complement of the target's wedge. (A
            # silhouette sweep of a fully flagged target replaces it by the end arc below.)
            free = outside_arc(*own[0])
        if not tgt.masked:
            if silhouette:
                # Only towards where the target's silhouette ends at v (see the caller).
                lo, hi = own[0]
                end = [(hi, lo + math.pi)]
                free = intersect_arcs(free, end) if near else end
                if not free or free[0][1] - free[0][0] <= 0.0:
                    continue
            tgt.direct.append((v, free))
            continue
        if silhouette:
            # Only where a walk along flagged edges ends (see the caller); a convex body
            # stops no sight line to its own edges, so nothing grazes its vertices.
            before, after = (k - 1) % m, k
            if not flags[before]:
                continue
            if flags[after]:
                lo, hi = own[0]
                arc = intersect_arcs(free, [(hi, lo + math.pi)])
            else:
                arc = intersect_arcs(free, [tgt.outward[before]])
            if arc:
                tgt.direct.append((v, arc))
            continue
        ends = [j for j in ((k - 1) % m, k) if flags[j]]
        if ends:
            tgt.direct.append((v, intersect_arcs(free, [tgt.outward[j] for j in ends])))
        tgt.grazing.append((v, pass_through_arcs(free)))


def _convex(tc: np.ndarray, nxt: np.ndarray | None = None) -> bool:
    """Whether the counter-clockwise ring ``tc`` turns left (or goes straight) everywhere
    (``nxt``: its vertices rolled by one, if at hand)."""
    d = (np.roll(tc, -1, axis=0) if nxt is None else nxt) - tc
    e = np.concatenate((d[1:], d[:1]))  # np.roll(d, -1, axis=0)
    return bool(np.all(d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0] >= 0.0))

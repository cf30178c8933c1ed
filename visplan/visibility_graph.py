"""Visibility rays and visibility triangles by angular sweeps at vertices (paper section 3.2.1).

The partial visibility region of a stationary target ``A`` is the set of placements ``p`` in free
space, outside ``A``, from which some point of ``A``'s closure is visible. This module computes
it as a union of triangles, each anchored at a vertex, exactly (no sampling):

* at every *pass-through* vertex ``v`` of the environment (a vertex where free space is reflex,
  so a line can graze it), the angular sweep of the visibility rays through ``v``: between two
  adjacent rays the ray from ``v`` towards ``A`` first hits one edge of ``A`` and the ray away
  from ``A`` first hits one environment edge, so the swept set is a *forward* triangle (apex
  ``v``, base on ``A``) and a *backward* triangle (apex ``v``, base on an obstacle or wall);
  every point of the backward triangle sees ``A`` past ``v``. These are the paper's visibility
  triangles;
* at every vertex of ``A`` (and every environment vertex lying on ``A``'s boundary) the sweep
  of its own visibility polygon (*direct* triangles): the points that see that target point.

Why this is all of it: if ``p`` sees a point of an edge ``e`` of ``A`` but no vertex of ``A``,
follow the visible interval of ``e`` to its end ``t1``; the sight line ``p t1`` grazes an
environment vertex ``v`` that stops the interval, so ``p`` lies on the extension of ``t1 v``
beyond ``v``, inside a backward triangle at ``v`` (for points of general position; the region
is closed, so the rest is its boundary). The events of a sweep are the directions of segment
endpoints, a superset of the visibility-graph edges at ``v``: between two consecutive events
the first edge hit cannot change because edges do not cross. Triangles between events that hit
the same edge are merged, which leaves exactly the visibility-graph rays as their sides.

Frames and units: world frame, metres, radians. Edges are stored with the obstacle material
(or the outside of the room, or the target) on their left.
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

from visplan.angular_sweep import (
    ANGLE_EPS,
    TWO_PI,
    Pieces,
    SweepContext,
    VertexAngles,
    beside,
    clip_arcs,
    free_arcs,
    half_plane,
    intersect_arcs,
    merge,
    pass_through_arcs,
    points_on,
    ring_wedges,
    runs,
    vertex_angles,
    wedge,
)
from visplan.environment import Environment

__all__ = [
    "KIND_BACKWARD",
    "KIND_DIRECT",
    "KIND_FORWARD",
    "TARGET",
    "VisibilityTriangles",
    "pinch_points",
    "sweep_visibility_triangles",
]

#: Polygon id of the target's edges (the boundary is 0, obstacle ``i`` is ``i + 1``).
TARGET = -1
#: Triangle kinds: from a pass-through vertex towards the target, from it away from the target,
#: and from a point of the target's boundary (its visibility polygon).
KIND_FORWARD, KIND_BACKWARD, KIND_DIRECT = 0, 1, 2

#: Maps with at least this many edges are swept outwards from a small radius
#: (:mod:`visplan.angular_sweep`); smaller ones are swept whole at once.
_PROGRESSIVE = 300


@dataclass(frozen=True)
class VisibilityTriangles:
    """The visibility triangles of a stationary target, grouped by apex (paper 3.2.1).

    Every array has one row per triangle; the triangles of one apex and one sweep are in
    counter-clockwise order and ``run`` numbers the maximal angularly contiguous runs, so two
    consecutive rows with the same ``run`` share a side (a visibility ray).

    Attributes
    ----------
    apex, p0, p1 : ndarray, shape (T, 2)
        The apex and the two far corners [m]: ``p0`` on the ray at ``angle0``, ``p1`` at
        ``angle1``.
    angle0, angle1 : ndarray, shape (T,)
        Directions of the two sides seen from the apex [rad], ``angle0 < angle1``.
    kind : ndarray of int, shape (T,)
        ``KIND_FORWARD``, ``KIND_BACKWARD`` or ``KIND_DIRECT``.
    far_polygon : ndarray of int, shape (T,)
        The polygon the triangle ends on: ``TARGET`` (-1), 0 for the boundary, ``i + 1`` for
        ``env.obstacles[i]``.
    run : ndarray of int, shape (T,)
        Index of the contiguous run of triangles the row belongs to.
    rays : ndarray, shape (R, 2, 2)
        The visibility rays [m]: sides of the triangles, each from its far end behind the apex
        (or the apex itself for a point of the target) to where it meets the target or the edge
        it ends on.
    fans : list of Polygon
        One star-shaped polygon per run (the union of its triangles).
    """

    apex: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    angle0: np.ndarray
    angle1: np.ndarray
    kind: np.ndarray
    far_polygon: np.ndarray
    run: np.ndarray
    rays: np.ndarray
    fans: list[Polygon] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.kind)

    @property
    def fan_kind(self) -> np.ndarray:
        """The kind of each fan (of its run's triangles), shape (len(fans),)."""
        if len(self) == 0:
            return np.zeros(0, dtype=int)
        first = np.concatenate(([True], self.run[1:] != self.run[:-1]))
        return self.kind[first]

    def region_fans(self) -> np.ndarray:
        """The fans whose union is the region: the direct and backward ones (object array).

        The forward fans add nothing to it. A placement that sees a point ``x`` of a (flagged)
        edge ``e`` but no vertex of the target (no end of a flagged edge) has a visible
        interval of ``e`` around ``x`` whose ends are not vertices; each end is stopped by a
        vertex ``w`` the sight line grazes (of the environment, or of the target's own body
        when edges are unflagged), so the placement lies on the extension beyond ``w`` of a
        ray from the target through ``w``: in a backward triangle at ``w``. Everything else
        sees a vertex: a direct triangle. (For points of general position; the union is
        closed, so the rest is its boundary.) Leaving the forward fans out of the union saves
        a fifth of its time and changes no point of it.
        """
        fans = np.asarray(self.fans, dtype=object)
        return fans[self.fan_kind != KIND_FORWARD]

    def polygons(self) -> np.ndarray:
        """The triangles as an array of shapely Polygons (degenerate ones included)."""
        if len(self) == 0:
            return np.empty(0, dtype=object)
        coords = np.stack([self.apex, self.p0, self.p1, self.apex], axis=1)
        return shapely.polygons(coords)


# -- the environment's edges, kept on the environment ----------------------------------------


class _EnvIndex:
    """Edges with material on the left, their polygon ids, a spatial index, vertex arcs."""

    def __init__(self, env: Environment) -> None:
        chunks: list[np.ndarray] = []
        ids: list[np.ndarray] = []
        rings = [(env.boundary.exterior, 0, False)]
        for i, ob in enumerate(env.obstacles):
            rings.append((ob.exterior, i + 1, True))
            rings.extend((hole, i + 1, False) for hole in ob.interiors)
        prev_chunks = []
        offset = 0
        for ring, pid, want_ccw in rings:
            c = np.asarray(ring.coords, dtype=float)[:-1]
            if bool(ring.is_ccw) != want_ccw:
                c = c[::-1]
            k = len(c)
            nxt = np.roll(c, -1, axis=0)
            chunks.append(np.stack([c, nxt], axis=1))
            ids.append(np.full(k, pid, dtype=int))
            prev_chunks.append(offset + (np.arange(k) - 1) % k)
            offset += k
        self.ab: np.ndarray = np.concatenate(chunks, axis=0)
        self.poly: np.ndarray = np.concatenate(ids)
        self.prev: np.ndarray = np.concatenate(prev_chunks)
        self.n = len(self.ab)
        self.tol = env.tolerance
        self.scale = env.scale
        self.lines = shapely.linestrings(self.ab)
        self.tree = shapely.STRtree(self.lines)
        self.points = shapely.points(self.ab[:, 0])
        self.vertex_tree = shapely.STRtree(self.points)
        self._pass: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._pinches = np.zeros((0, 2))
        self._env = env
        d = self.ab[:, 1] - self.ab[:, 0]
        self.median_edge = float(np.median(np.hypot(d[:, 0], d[:, 1])))

    def blocked_at(self, i: int, extra: np.ndarray) -> list[tuple[float, float]]:
        """Material arcs at env vertex ``i`` (start of edge i), with extra touching edges."""
        v = self.ab[i, 0]
        arcs = [wedge(v, self.ab[self.prev[i]], self.ab[i])]
        arcs.extend(self.touching_arcs(v, extra, exclude=(i, int(self.prev[i]))))
        return arcs

    def touching_arcs(
        self, v: np.ndarray, idx: np.ndarray, exclude: tuple[int, ...] = ()
    ) -> list[tuple[float, float]]:
        """Material arcs at point ``v`` from env edges ``idx`` that pass within tolerance."""
        arcs: list[tuple[float, float]] = []
        for j in idx:
            j = int(j)
            if j in exclude:
                continue
            a, b = self.ab[j]
            if np.hypot(*(a - v)) <= self.tol:
                arcs.append(wedge(v, self.ab[self.prev[j]], self.ab[j]))
            elif np.hypot(*(b - v)) <= self.tol:
                continue  # the wedge is added when the next edge (starting at v) is met
            else:
                arcs.append(half_plane(self.ab[j]))
        return arcs

    def pinch_points(self) -> np.ndarray:
        """The pinch points ``(P, 2)`` [m]: vertices around which free space falls into two or
        more wedges, because material touches itself there (see :func:`pinch_points`)."""
        self.pass_through()
        return self._pinches

    def _free_wedges(self, i: int) -> int:
        """How many separate wedges of free space meet at env vertex ``i``.

        The edges through the vertex (within the tolerance) cut the directions around it into
        sectors; each sector is free or material throughout a disc smaller than the distance to
        every other edge and the incident edges' lengths, so one probe at its bisector, inside
        that disc, decides it. Runs of free sectors that follow one another count once.
        """
        v = self.ab[i, 0]
        near = self.tree.query(Point(v), predicate="dwithin", distance=self.tol)
        dirs: list[float] = []
        reach = math.inf
        for j in near:
            for end in self.ab[int(j)]:
                d = end - v
                r = float(np.hypot(*d))
                if r > self.tol:
                    dirs.append(math.atan2(d[1], d[0]))
                    reach = min(reach, r)
        far = np.setdiff1d(np.arange(self.n), near)
        if len(far):
            reach = min(reach, float(shapely.distance(Point(v), self.lines[far]).min()))
        angles = np.unique(np.mod(dirs, TWO_PI))
        if len(angles) < 2 or not math.isfinite(reach):
            return 1
        ends = np.append(angles[1:], angles[0] + TWO_PI)
        # Directions that coincide (an edge along another) leave sectors of no width: skip them.
        wide = ends - angles > ANGLE_EPS
        mid = 0.5 * (angles[wide] + ends[wide])
        rho = 0.25 * reach
        xy = np.column_stack([v[0] + rho * np.cos(mid), v[1] + rho * np.sin(mid)])
        free = shapely.contains(self._env.free_space, shapely.points(xy))
        if free.all():
            return 1
        # Count the starts of runs of free sectors, circularly.
        return int(np.count_nonzero(free & ~np.roll(free, 1)))

    def pass_through(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Env vertices where a line can graze free space, with their pass-through arcs.

        Returns ``(vertex, lo, hi)``, one row per arc [rad]. A reflex vertex whose free wedge
        ``[a, a + f]`` (``f > pi``) no other edge touches has the two arcs ``[a, a + f - pi]``
        and ``[a + pi, a + f]``, computed for all such vertices at once; vertices that other
        edges touch (within the tolerance) are worked out one by one, and where their free
        directions fall into several wedges (a pinch point) a line may only graze the vertex
        within one wedge (:func:`visplan.angular_sweep.pass_through_arcs`).
        """
        if self._pass is not None:
            return self._pass
        d_in = self.ab[self.prev, 1] - self.ab[self.prev, 0]
        d_out = self.ab[:, 1] - self.ab[:, 0]
        turn = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        cand = np.flatnonzero(turn > 0.0)
        qi, j = self.tree.query(self.points[cand], predicate="dwithin", distance=self.tol)
        i = cand[qi]
        other = (j != i) & (j != self.prev[i])
        touched = np.unique(i[other])
        plain = np.setdiff1d(cand, touched, assume_unique=True)
        lo_m = np.arctan2(d_out[plain, 1], d_out[plain, 0])
        back = -d_in[plain]
        width_m = np.mod(np.arctan2(back[:, 1], back[:, 0]) - lo_m, TWO_PI)
        a = lo_m + width_m
        f = TWO_PI - width_m
        a = np.remainder(a + math.pi, TWO_PI) - math.pi
        rows_v = [plain, plain]
        rows_lo = [a, a + math.pi]
        rows_hi = [a + f - math.pi, a + f]
        extras: dict[int, list[int]] = {}
        for ii, jj in zip(i[other], j[other], strict=True):
            extras.setdefault(int(ii), []).append(int(jj))
        pinches: list[int] = []
        for vi in touched:
            blocked = self.blocked_at(int(vi), np.asarray(extras[int(vi)], dtype=int))
            free = free_arcs(blocked)
            if len(free) > 1:
                pinches.append(int(vi))
            for lo, hi in pass_through_arcs(free):
                rows_v.append(np.array([vi]))
                rows_lo.append(np.array([lo]))
                rows_hi.append(np.array([hi]))
        # A vertex where free space turns by less than pi is never grazed, but it can still be
        # a pinch: a merged obstacle whose pocket (a hole) meets its outside at one point.
        qi, j = self.tree.query(self.points, predicate="dwithin", distance=self.tol)
        near = (j != qi) & (j != self.prev[qi])
        concave = np.setdiff1d(np.unique(qi[near]), cand)
        pinches.extend(int(vi) for vi in concave if self._free_wedges(int(vi)) > 1)
        self._pinches = _distinct(self.ab[pinches, 0].reshape(-1, 2), self.tol)
        v = np.concatenate(rows_v).astype(np.int64)
        lo_all = np.concatenate(rows_lo)
        hi_all = np.concatenate(rows_hi)
        keep = hi_all - lo_all > 0.0
        order = np.lexsort((lo_all[keep], v[keep]))
        self._pass = (v[keep][order], lo_all[keep][order], hi_all[keep][order])
        return self._pass


def _distinct(points: np.ndarray, tol: float) -> np.ndarray:
    """The points ``(k, 2)`` with those within ``tol`` of an earlier one left out, sorted."""
    points = points[np.lexsort((points[:, 1], points[:, 0]))]
    keep: list[np.ndarray] = []
    for q in points:
        if not any(np.hypot(*(q - k)) <= tol for k in keep[-8:]):
            keep.append(q)
    return np.asarray(keep, dtype=float).reshape(-1, 2)


def _env_index(env: Environment) -> _EnvIndex:
    """The environment's edge index, built once and kept on the (immutable) environment."""
    return env.derived("visibility_graph.index", _EnvIndex)


def _vertex_angles(env: Environment) -> VertexAngles:
    """The directions among the vertices and edges of a small map, seen from its vertices,
    kept on the environment: the part of every pass-through sweep (forward and backward) that
    depends on the room alone; each target adds only its own edges' angles."""

    def build(e: Environment) -> VertexAngles:
        idx = _env_index(e)
        return vertex_angles(idx.ab[:, 0], idx.ab)

    return env.derived("visibility_graph.vertex_angles", build)


# -- assembling triangles, fans and rays --------------------------------------------------------


class _Builder:
    """Accumulates the triangles of every run, their fans and the visibility rays.

    With ``region_only`` it keeps only what the union of the region's fans needs: no forward
    triangles and no rays (see :func:`sweep_visibility_triangles`).
    """

    def __init__(self, seg: np.ndarray, poly: np.ndarray, region_only: bool = False) -> None:
        self.seg = seg
        self.poly = poly
        self.region_only = region_only
        self.parts: list[tuple[np.ndarray, ...]] = []
        self.rays: list[np.ndarray] = []
        self.n_runs = 0

    def add(self, apex: np.ndarray, p: Pieces, run: np.ndarray, kind: int) -> None:
        """The pieces of runs (``run`` numbers them from 0, consecutive per run) at ``apex``
        (one row per piece)."""
        if len(p) == 0:
            return
        hs = self.seg[p.hit]
        p0 = points_on(apex, p.b0, hs)
        p1 = points_on(apex, p.b1, hs)
        self.parts.append(
            (
                apex,
                p0,
                p1,
                p.b0,
                p.b1,
                np.full(len(p), kind),
                self.poly[p.hit],
                self.n_runs + run,
            )
        )
        self.n_runs += int(run.max()) + 1

    def result(self) -> VisibilityTriangles:
        rays = np.concatenate(self.rays) if self.rays else np.zeros((0, 2, 2))
        if not self.parts:
            z2 = np.zeros((0, 2))
            z = np.zeros(0)
            zi = np.zeros(0, dtype=int)
            return VisibilityTriangles(z2, z2, z2, z, z, zi, zi, zi, rays, [])
        cols = [np.concatenate([part[c] for part in self.parts]) for c in range(8)]
        apex, p0, p1, run = cols[0], cols[1], cols[2], cols[7].astype(int)
        # One fan per run: the apex, then the far corners of its triangles in angular order.
        first = np.concatenate(([True], run[1:] != run[:-1]))
        starts = np.flatnonzero(first)
        k = len(run)
        coords = np.empty((k * 2 + len(starts), 2))
        ids = np.empty(len(coords), dtype=np.int64)
        # Position of each piece's two corners: after its run's apex and the earlier pieces.
        slot = np.arange(k) * 2 + np.cumsum(first)
        coords[slot] = p0
        coords[slot + 1] = p1
        ids[slot] = run
        ids[slot + 1] = run
        apex_slot = slot[starts] - 1
        coords[apex_slot] = apex[starts]
        ids[apex_slot] = run[starts]
        rings = shapely.linearrings(coords, indices=ids)
        fans = list(shapely.polygons(rings))
        return VisibilityTriangles(
            apex.astype(float),
            p0,
            p1,
            cols[3],
            cols[4],
            cols[5].astype(int),
            cols[6].astype(int),
            run,
            rays,
            fans,
        )


def _run_ends(p: Pieces, run: np.ndarray) -> np.ndarray:
    """For each run, the index of its last piece."""
    return np.concatenate((np.flatnonzero(run[1:] != run[:-1]), [len(run) - 1]))


def _boundaries(p: Pieces, run: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every boundary angle of every run with a piece beside it: ``(piece, angle, run)``."""
    last = _run_ends(p, run)
    piece = np.concatenate([np.arange(len(p)), last])
    angle = np.concatenate([p.b0, p.b1[last]])
    return piece, angle, run[piece]


def _locate(group: np.ndarray, b0: np.ndarray, q_group: np.ndarray, q: np.ndarray) -> np.ndarray:
    """For queries ``(q_group, q)``, the last row of ``group`` (sorted by group, then ``b0``)
    in the same group with ``b0 <= q``, or the group's first row."""
    base = np.full(int(group.max()) + 1, np.inf)
    np.minimum.at(base, group, b0)
    width = 8.0 * math.pi
    key = group * width + (b0 - base[group])
    q_key = q_group * width + (q - base[q_group])
    pos = np.searchsorted(key, q_key + 1e-12, side="right") - 1
    start = np.searchsorted(group, q_group, side="left")
    end = np.searchsorted(group, q_group, side="right") - 1
    return np.clip(pos, start, end)


# -- the phases of the sweep ------------------------------------------------------------------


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


def outside_arc(lo: float, hi: float) -> list[tuple[float, float]]:
    """``free_arcs([(lo, hi)])`` (:mod:`visplan.angular_sweep`) for one open arc, in plain
    floats: the same operations in the same order, so the same numbers, without the numpy
    calls (about a tenth of a sweep at a target with few vertices).

    Examples
    --------
    >>> outside_arc(0.0, 1.0) == free_arcs([(0.0, 1.0)])
    True
    """
    a, b = lo % TWO_PI, hi % TWO_PI
    cuts = [a] if a == b else sorted((a, b))
    ends = [*cuts[1:], cuts[0] + TWO_PI]
    width = hi - lo
    keep = [not ((0.5 * (c + e) - lo) % TWO_PI < width) for c, e in zip(cuts, ends, strict=True)]
    if all(keep):
        return [(cuts[0], cuts[0] + TWO_PI)]
    # As visplan.angular_sweep._arcs_from_mask: scan from just after a dropped piece.
    k = len(cuts)
    start = keep.index(False) + 1
    arcs: list[tuple[float, float]] = []
    cur: list[float] | None = None
    for step in range(k):
        i = (start + step) % k
        c0 = cuts[i] + (TWO_PI if i < start else 0.0)
        c1 = ends[i] + (TWO_PI if i < start else 0.0)
        if keep[i]:
            if cur is None:
                cur = [c0, c1]
            else:
                cur[1] = c1
        elif cur is not None:
            arcs.append((cur[0], cur[1]))
            cur = None
    if cur is not None:
        arcs.append((cur[0], cur[1]))
    return [(math.remainder(x, TWO_PI), math.remainder(x, TWO_PI) + y - x) for x, y in arcs]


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


def _jobs(apexes: list[tuple[np.ndarray, list[tuple[float, float]]]]) -> tuple[np.ndarray, ...]:
    rows = [(v, lo, hi) for v, arcs in apexes for lo, hi in arcs]
    if not rows:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    return (
        np.array([r[0] for r in rows], dtype=float),
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
    )


def _direct(ctx: SweepContext, out: _Builder, tgt: _Target) -> None:
    """Visibility polygons of the points of the target's boundary (direct triangles)."""
    apex, lo, hi = _jobs(tgt.direct)
    if len(apex) == 0:
        return
    p = merge(ctx.sweep(apex, lo, hi))
    sel, run = runs(p, p.hit >= 0)
    if len(sel) == 0:
        return
    v = apex[sel.job]
    out.add(v, sel, run, KIND_DIRECT)
    if out.region_only:
        return
    piece, angle, _ = _boundaries(sel, run)
    pts = points_on(v[piece], angle, out.seg[sel.hit[piece]])
    out.rays.append(np.stack([v[piece], pts], axis=1))


def _forward_and_backward(
    ctx: SweepContext,
    out: _Builder,
    apex: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    seen: np.ndarray,
    vertex: np.ndarray | None = None,
) -> None:
    """Forward sweeps towards the target from pass-through apexes, and behind each run that
    sees a flagged target edge, the backward sweep away from it (paper 3.2.1). ``vertex``:
    the environment vertex at each apex, if every apex is one (see ``SweepContext.sweep``)."""
    if len(apex) == 0:
        return
    p = merge(ctx.sweep(apex, lo, hi, apex_vertex=vertex))
    fwd, run = runs(p, (p.hit >= 0) & seen[np.maximum(p.hit, 0)])
    if len(fwd) == 0:
        return
    v_f = apex[fwd.job]
    if not out.region_only:
        out.add(v_f, fwd, run, KIND_FORWARD)
    # One backward sweep per forward run, over the opposite directions; the forward
    # breakpoints stay as sides (they are rays).
    first = np.concatenate(([0], np.flatnonzero(run[1:] != run[:-1]) + 1))
    last = _run_ends(fwd, run)
    v_r = v_f[first]
    interior = np.flatnonzero(np.concatenate(([False], run[1:] == run[:-1])))
    bw = ctx.sweep(
        v_r,
        fwd.b0[first] + math.pi,
        fwd.b1[last] + math.pi,
        run[interior],
        fwd.b0[interior] + math.pi,
        apex_vertex=None if vertex is None else vertex[fwd.job[first]],
    )
    bw_m = merge(bw)
    back, b_run = runs(bw_m, bw_m.hit >= 0)
    if len(back):
        out.add(v_r[back.job], back, b_run, KIND_BACKWARD)
    if out.region_only:
        return
    # Rays: every side of a forward or backward triangle, from behind v to the target.
    _, f_ang, f_run = _boundaries(fwd, run)
    m_last = _run_ends(bw_m, bw_m.job)
    b_ang = np.concatenate([bw_m.b0, bw_m.b1[m_last]]) - math.pi
    b_job = np.concatenate([bw_m.job, bw_m.job[m_last]])
    side_run = np.concatenate([f_run, b_job])
    side = np.concatenate([f_ang, b_ang])
    order = np.lexsort((side, side_run))
    side_run, side = side_run[order], side[order]
    uniq = np.concatenate(([True], (side_run[1:] != side_run[:-1]) | (side[1:] != side[:-1])))
    side_run, side = side_run[uniq], side[uniq]
    kf = _locate(run, fwd.b0, side_run, side)
    kb = _locate(bw.job, bw.b0, side_run, side + math.pi)
    hit_b = bw.hit[kb]
    ok = hit_b >= 0
    if ok.any():
        vv = v_r[side_run[ok]]
        front = points_on(vv, side[ok], out.seg[fwd.hit[kf[ok]]])
        behind = points_on(vv, side[ok] + math.pi, out.seg[hit_b[ok]])
        out.rays.append(np.stack([behind, front], axis=1))


def _pass_through(
    ctx: SweepContext, out: _Builder, idx: _EnvIndex, tgt: _Target, seen: np.ndarray
) -> None:
    """Forward and backward triangles at the environment's pass-through vertices."""
    vert, a_lo, a_hi = idx.pass_through()
    keep = ~tgt.touching[vert]
    vert, a_lo, a_hi = vert[keep], a_lo[keep], a_hi[keep]
    if len(vert) == 0:
        return
    v = idx.ab[vert, 0]
    s0, s1 = _towards_seen(tgt, v, idx.tol)
    row, lo, hi = clip_arcs(vert, a_lo, a_hi, s0, s1)
    _forward_and_backward(ctx, out, v[row], lo, hi, seen, vert[row])


def _towards_seen(tgt: _Target, v: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """The directions from each point ``v`` (rows) in which a flagged target edge can lie.

    A ray meets a segment only between the directions of its two ends, so a forward piece
    that ends on a flagged edge lies in the angular span of the flagged edges' ends (measured
    from the direction of their hull's centroid), or anywhere from on that hull. Clipping the
    forward sweeps to it drops only pieces that would be thrown away, and its ends are
    directions of target vertices, which are events of the sweep anyway: the kept pieces are
    the same.
    """
    centroid = tgt.seen_centroid
    ref = np.arctan2(centroid[1] - v[:, 1], centroid[0] - v[:, 0])
    rel = tgt.seen_ends[None, :, :] - v[:, None, :]
    ang = np.mod(np.arctan2(rel[..., 1], rel[..., 0]) - ref[:, None] + math.pi, TWO_PI) - math.pi
    s0 = ref + ang.min(axis=1)
    s1 = ref + ang.max(axis=1)
    on_hull = _near_hull(tgt, v, tol)
    s0 = np.where(on_hull, -math.pi, s0)
    s1 = np.where(on_hull, math.pi, s1)
    return s0, s1


def _near_hull(tgt: _Target, v: np.ndarray, tol: float) -> np.ndarray:
    """``shapely.distance(tgt.seen_hull, points(v)) <= tol``, row by row.

    Only the points near the hull's bounding box are measured (with the same GEOS call): a
    point farther than ``2 tol`` and a billionth of the coordinates' size from the box is
    farther than that from the hull, and no rounding of a distance is anywhere near as large.
    """
    x0, y0, x1, y1 = tgt.seen_box
    gap = np.maximum(np.maximum(x0 - v[:, 0], v[:, 0] - x1), np.maximum(y0 - v[:, 1], v[:, 1] - y1))
    size = max(abs(x0), abs(y0), abs(x1), abs(y1), 1.0)
    near = np.flatnonzero(~(gap > 2.0 * tol + 1e-9 * size))  # NaN bounds (empty): measured
    out = np.zeros(len(v), dtype=bool)
    if len(near):
        out[near] = shapely.distance(tgt.seen_hull, shapely.points(v[near])) <= tol
    return out


def _grazing(ctx: SweepContext, out: _Builder, tgt: _Target, seen: np.ndarray) -> None:
    """With unflagged edges: pass-through sweeps at points of the target's own boundary,
    clipped to the directions of the flagged edges (:func:`_towards_seen`)."""
    apex, lo, hi = _jobs(tgt.grazing)
    if len(apex) == 0:
        return
    s0, s1 = _towards_seen(tgt, apex, ctx.tol)
    row, lo, hi = clip_arcs(np.arange(len(apex)), lo, hi, s0, s1)
    _forward_and_backward(ctx, out, apex[row], lo, hi, seen)


def pinch_points(env: Environment) -> np.ndarray:
    """Where blocking material touches itself at a point: the pinch points of ``env`` [m].

    A *pinch point* is a vertex of the boundary or of an obstacle around which free space falls
    into two or more separate wedges: two obstacles touching corner to corner or a corner on
    an edge, an obstacle touching the wall, a merged obstacle's pocket of free space that meets
    the outside at a point (all within ``env.tolerance``). Every sight line through such a
    point from one wedge to another is blocked, in every visibility computation: the touching
    pieces act as one blocker (:func:`visplan.angular_sweep.pass_through_arcs`, and the module
    notes of :mod:`visplan.complete_visibility` for why complete visibility needs nothing).

    Returns
    -------
    ndarray, shape (P, 2)
        The points, sorted by x then y, each once.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> env = Environment([[0, 0], [6, 0], [6, 4], [0, 4]], [box(1, 1, 2, 2), box(2, 2, 3, 3)])
    >>> pinch_points(env).tolist()
    [[2.0, 2.0]]
    """
    return _env_index(env).pinch_points().copy()


def sweep_visibility_triangles(
    env: Environment,
    target: Polygon,
    visible: Sequence[bool] | np.ndarray | None = None,
    *,
    region_only: bool = False,
) -> VisibilityTriangles:
    """The visibility triangles of a stationary target (paper 3.2.1); see the module docstring.

    Parameters
    ----------
    env
        The environment.
    target
        A validated counter-clockwise polygon without holes in free space [m], world frame.
    visible
        Optional flags, one per edge of ``target.exterior`` (edge ``k`` runs from vertex ``k``
        to vertex ``k + 1`` of its coordinates). Only the flagged edges are to be seen, each
        from its outward side; the other edges still occlude, as parts of the opaque body. This
        is the one-sided segment target ``A'`` of the paper's section 5.1 (the target minus its
        overlap segments). None (the default) flags every edge.

    region_only
        Only the triangles the region needs, for callers that take the union of
        :meth:`VisibilityTriangles.region_fans`: for a convex target with every edge flagged
        each vertex ``t`` is swept only over the directions outward of the edge that ends at
        ``t`` and not outward of the edge that starts there (an arc as wide as the turn at
        ``t``). The union is the same. A placement ``p`` that sees a vertex of a convex target
        faces a chain of its edges; walking along the chain from that vertex, in the order of
        the boundary, the visible part either reaches the chain's last vertex (seen from
        ``p``, which lies in exactly that arc of it) or is stopped by a vertex the sight line
        grazes, and then ``p`` lies in a backward triangle there (module notes). With some
        edges unflagged the walk goes along flagged edges only: a vertex is swept only if the
        edge ending there is flagged, over that edge's outward side (and, if the next edge is
        flagged too, not outward of it), and a convex body, which stops no sight line to its
        own edges, needs no grazing sweeps. Environment vertices on the target keep their
        whole arcs. The result then holds no forward triangles (the region's fans leave them
        out) and no rays; its direct and backward triangles are those of the full sweep over
        the same arcs, bit for bit.

    Returns
    -------
    VisibilityTriangles
        Forward, backward and direct triangles; their union, intersected with free space and
        minus the target, is the partial visibility region (of the flagged edges: the placements
        that see a point of one of them from its outward side).

    Notes
    -----
    With some edges unflagged, seeing a target vertex no longer implies seeing a flagged edge,
    so the target's convex vertices (and environment vertices on its boundary) also act as
    pass-through vertices, and the direct sweeps at the ends of flagged edges keep to their
    outward half-planes. With every edge flagged the computation is the plain 3.2.1 one.

    The sweeps of each phase (direct, pass-through, grazing) run together as array operations
    (:mod:`visplan.angular_sweep`).
    """
    idx = _env_index(env)
    tol = idx.tol
    tc = np.asarray(target.exterior.coords, dtype=float)[:-1]
    m = len(tc)
    flags = _edge_flags(visible, m, bool(target.exterior.is_ccw))
    if not target.exterior.is_ccw:
        tc = tc[::-1]
    nxt = np.concatenate((tc[1:], tc[:1]))  # np.roll(tc, -1, axis=0)
    tseg = np.stack([tc, nxt], axis=1)
    seg = np.concatenate([idx.ab, tseg], axis=0)
    poly = np.concatenate([idx.poly, np.full(m, TARGET, dtype=int)])
    seen = np.concatenate([np.zeros(idx.n, dtype=bool), flags])
    tgt = _Target(
        tc,
        tseg,
        flags,
        not bool(flags.all()),
        shapely.dwithin(idx.points, target.exterior, tol),
        *_seen_ends(tc, tseg, flags, target),
        _outward_arcs(tseg),
    )
    reach = 2.0 * idx.scale
    # Small maps are swept whole at once; large ones outwards from a few edge lengths.
    start = reach if idx.n < _PROGRESSIVE else 8.0 * idx.median_edge
    step = 8.0 * idx.median_edge
    ctx = SweepContext(
        idx.ab,
        idx.tree,
        idx.ab[:, 0],
        idx.vertex_tree,
        tseg,
        tol,
        reach,
        start,
        step,
        _vertex_angles(env) if start >= reach else None,
    )
    out = _Builder(seg, poly, region_only)
    silhouette = region_only and _convex(tc, nxt)
    _apexes_on_target(idx, target, tgt, silhouette)
    _direct(ctx, out, tgt)
    _pass_through(ctx, out, idx, tgt, seen)
    if tgt.masked:
        _grazing(ctx, out, tgt, seen)
    return out.result()

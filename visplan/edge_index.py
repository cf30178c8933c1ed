"""The environment's edges for the visibility sweeps: pass-through vertices and pinch points.

Every sweep of :func:`visplan.visibility_graph.sweep_visibility_triangles` (paper 3.2.1) reads
the environment's edges with the obstacle material (or the outside of the room) on their left,
their polygon ids and an STRtree of them; its pass-through sweeps are anchored at the
*pass-through vertices*, the vertices where a line can graze free space (the anchors of the
paper's visibility rays), each with the arcs of directions in which it can be grazed; and where
material touches itself at a point (a *pinch point*) no sight line passes. This module builds
all of that once per environment (:class:`_EnvIndex`, kept on the environment by
``visplan.visibility_graph._env_index``).

Frames and units: world frame, metres, radians.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Point

from visplan.direction_arcs import (
    ANGLE_EPS,
    TWO_PI,
    free_arcs,
    half_plane,
    pass_through_arcs,
    wedge,
)
from visplan.environment import Environment

__all__: list[str] = []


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
        within one wedge (:func:`visplan.direction_arcs.pass_through_arcs`).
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

"""Visibility triangles, their fans and visibility rays: what the sweeps produce (paper 3.2.1).

The result of :func:`visplan.visibility_graph.sweep_visibility_triangles` is a set of
*visibility triangles* (the paper's Figure 8), each anchored at an apex and ending on the
target or on an environment edge: *forward* (from a pass-through vertex towards the target),
*backward* (from it away from the target) and *direct* (from a point of the target's boundary).
Adjacent triangles of one sweep form a *fan* (one star-shaped polygon); their sides are the
paper's *visibility rays*. This module holds that result (:class:`VisibilityTriangles`) and
the builder that assembles it from the sweeps' angular pieces.

Frames and units: world frame, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon

from visplan.angular_sweep import Pieces
from visplan.sweep_rays import points_on

__all__ = ["KIND_BACKWARD", "KIND_DIRECT", "KIND_FORWARD", "TARGET", "VisibilityTriangles"]

#: Polygon id of the target's edges (the boundary is 0, obstacle ``i`` is ``i + 1``).
TARGET = -1
#: Triangle kinds: from a pass-through vertex towards the target, from it away from the target,
#: and from a point of the target's boundary (its visibility polygon).
KIND_FORWARD, KIND_BACKWARD, KIND_DIRECT = 0, 1, 2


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

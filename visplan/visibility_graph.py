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

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from visplan.environment import Environment

__all__ = [
    "KIND_BACKWARD",
    "KIND_DIRECT",
    "KIND_FORWARD",
    "TARGET",
    "VisibilityTriangles",
    "sweep_visibility_triangles",
]

#: Polygon id of the target's edges (the boundary is 0, obstacle ``i`` is ``i + 1``).
TARGET = -1
#: Triangle kinds: from a pass-through vertex towards the target, from it away from the target,
#: and from a point of the target's boundary (its visibility polygon).
KIND_FORWARD, KIND_BACKWARD, KIND_DIRECT = 0, 1, 2

_TWO_PI = 2.0 * math.pi
_ANGLE_EPS = 1e-12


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

    def polygons(self) -> np.ndarray:
        """The triangles as an array of shapely Polygons (degenerate ones included)."""
        if len(self) == 0:
            return np.empty(0, dtype=object)
        coords = np.stack([self.apex, self.p0, self.p1, self.apex], axis=1)
        return shapely.polygons(coords)


# -- angular arcs -----------------------------------------------------------------------------


def _angle(dx: float, dy: float) -> float:
    return math.atan2(dy, dx)


def _in_arcs(theta: np.ndarray, arcs: list[tuple[float, float]]) -> np.ndarray:
    """Whether each angle lies strictly inside one of the arcs ``(lo, hi)`` [rad]."""
    out = np.zeros(theta.shape, dtype=bool)
    for lo, hi in arcs:
        rel = np.mod(theta - lo, _TWO_PI)
        out |= rel < hi - lo
    return out


def _arcs_from_mask(cuts: np.ndarray, keep: np.ndarray) -> list[tuple[float, float]]:
    """Merge the circular pieces ``[cuts[i], cuts[i+1]]`` (last wraps) kept by ``keep``."""
    k = len(cuts)
    if k == 0:
        return []
    if keep.all():
        return [(float(cuts[0]), float(cuts[0]) + _TWO_PI)]
    ends = np.append(cuts[1:], cuts[0] + _TWO_PI)
    arcs: list[tuple[float, float]] = []
    # Start the scan just after a dropped piece so that runs never wrap inside the loop.
    start = int(np.flatnonzero(~keep)[0]) + 1
    cur: list[float] | None = None
    for step in range(k):
        i = (start + step) % k
        lo = float(cuts[i]) + (_TWO_PI if i < start else 0.0)
        hi = float(ends[i]) + (_TWO_PI if i < start else 0.0)
        if keep[i]:
            if cur is None:
                cur = [lo, hi]
            else:
                cur[1] = hi
        elif cur is not None:
            arcs.append((cur[0], cur[1]))
            cur = None
    if cur is not None:
        arcs.append((cur[0], cur[1]))
    return [(math.remainder(lo, _TWO_PI), math.remainder(lo, _TWO_PI) + hi - lo) for lo, hi in arcs]


def _cuts(angles: list[float]) -> np.ndarray:
    if not angles:
        return np.array([0.0])
    return np.unique(np.mod(np.asarray(angles, dtype=float), _TWO_PI))


def _mids(cuts: np.ndarray) -> np.ndarray:
    ends = np.append(cuts[1:], cuts[0] + _TWO_PI)
    return 0.5 * (cuts + ends)


def _free_arcs(blocked: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The complement of a union of open arcs, as closed arcs."""
    if not blocked:
        return [(-math.pi, math.pi)]
    cuts = _cuts([a for arc in blocked for a in arc])
    keep = ~_in_arcs(_mids(cuts), blocked)
    return _arcs_from_mask(cuts, keep)


def _pass_through_arcs(free: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Directions ``theta`` with both ``theta`` and ``theta + pi`` free."""
    if not free:
        return []
    cuts = _cuts([a + s for arc in free for a in arc for s in (0.0, math.pi)])
    mids = _mids(cuts)
    keep = _in_arcs(mids, free) & _in_arcs(mids + math.pi, free)
    return _arcs_from_mask(cuts, keep)


def _intersect_arcs(
    a: list[tuple[float, float]], b: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    if not a or not b:
        return []
    cuts = _cuts([x for arc in (*a, *b) for x in arc])
    mids = _mids(cuts)
    return _arcs_from_mask(cuts, _in_arcs(mids, a) & _in_arcs(mids, b))


def _wedge(v: np.ndarray, incoming: np.ndarray, outgoing: np.ndarray) -> tuple[float, float]:
    """The material wedge at a ring vertex ``v`` (material on the left of both edges)."""
    lo = _angle(*(outgoing[1] - outgoing[0]))
    back = incoming[0] - incoming[1]
    hi = _angle(*back)
    width = (hi - lo) % _TWO_PI
    return (lo, lo + width)


def _half_plane(seg: np.ndarray) -> tuple[float, float]:
    lo = _angle(*(seg[1] - seg[0]))
    return (lo, lo + math.pi)


# -- the environment's edges, cached per environment ------------------------------------------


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
        self._pass: list[tuple[int, list[tuple[float, float]]]] | None = None

    def blocked_at(self, i: int, extra: np.ndarray) -> list[tuple[float, float]]:
        """Material arcs at env vertex ``i`` (start of edge i), with extra touching edges."""
        v = self.ab[i, 0]
        arcs = [_wedge(v, self.ab[self.prev[i]], self.ab[i])]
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
                arcs.append(_wedge(v, self.ab[self.prev[j]], self.ab[j]))
            elif np.hypot(*(b - v)) <= self.tol:
                continue  # the wedge is added when the next edge (starting at v) is met
            else:
                arcs.append(_half_plane(self.ab[j]))
        return arcs

    def pass_through(self) -> list[tuple[int, list[tuple[float, float]]]]:
        """Env vertices where a line can graze free space, with their pass-through arcs."""
        if self._pass is not None:
            return self._pass
        d_in = self.ab[self.prev, 1] - self.ab[self.prev, 0]
        d_out = self.ab[:, 1] - self.ab[:, 0]
        turn = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        cand = np.flatnonzero(turn > 0.0)
        near = self.tree.query(self.points[cand], predicate="dwithin", distance=self.tol)
        extras: dict[int, list[int]] = {}
        for qi, j in zip(near[0], near[1], strict=True):
            i = int(cand[qi])
            if j != i and j != self.prev[i]:
                extras.setdefault(i, []).append(int(j))
        out: list[tuple[int, list[tuple[float, float]]]] = []
        for ci in cand:
            i = int(ci)
            blocked = self.blocked_at(i, np.asarray(extras.get(i, []), dtype=int))
            arcs = _pass_through_arcs(_free_arcs(blocked))
            if arcs:
                out.append((i, arcs))
        self._pass = out
        return out


def _env_index(env: Environment) -> _EnvIndex:
    """The environment's edge index, built once and kept on the (immutable) environment."""
    return env.derived("visibility_graph.index", _EnvIndex)


# -- sweeps -----------------------------------------------------------------------------------


@dataclass
class _Sweep:
    """The pieces of one angular sweep: boundaries ``b`` (K+1) and first-hit edges (K)."""

    b: np.ndarray
    hit: np.ndarray  # global segment index, or -1 when the ray hits nothing


def _sweep(
    v: np.ndarray,
    lo: float,
    hi: float,
    seg: np.ndarray,
    seg_ids: np.ndarray,
    extra: np.ndarray,
    tol: float,
) -> _Sweep:
    """First edge hit from ``v`` between consecutive events of the arc ``[lo, hi]``."""
    width = hi - lo
    ends = seg.reshape(-1, 2) - v
    rel = np.mod(np.arctan2(ends[:, 1], ends[:, 0]) - lo, _TWO_PI)
    rel_x = np.mod(extra - lo, _TWO_PI) if len(extra) else extra
    ev = np.concatenate([rel, rel_x])
    ev = ev[(ev > _ANGLE_EPS) & (ev < width - _ANGLE_EPS)]
    ev = np.unique(np.concatenate([[0.0], ev, [width]]))
    b = lo + ev
    if len(seg) == 0:
        return _Sweep(b, np.full(len(b) - 1, -1, dtype=int))
    mids = 0.5 * (b[:-1] + b[1:])
    d = np.stack([np.cos(mids), np.sin(mids)], axis=1)
    if len(seg) <= _CHUNK:
        t, j = _first_hits(v, d, seg, tol)
        return _Sweep(b, np.where(np.isfinite(t), seg_ids[j], -1))
    # Many edges: test them nearest first, and stop for a ray once its hit is nearer than every
    # edge left (a far edge cannot be hit first).
    near = _distance_to_segments(v, seg)
    order = np.argsort(near, kind="stable")
    best_t = np.full(len(d), np.inf)
    best = np.full(len(d), -1, dtype=int)
    todo = np.arange(len(d))
    for start in range(0, len(seg), _CHUNK):
        chunk = order[start : start + _CHUNK]
        t, j = _first_hits(v, d[todo], seg[chunk], tol)
        better = t < best_t[todo]
        best_t[todo[better]] = t[better]
        best[todo[better]] = chunk[j[better]]
        if start + _CHUNK >= len(seg):
            break
        todo = todo[best_t[todo] > near[order[start + _CHUNK]]]
        if len(todo) == 0:
            break
    return _Sweep(b, np.where(best >= 0, seg_ids[np.maximum(best, 0)], -1))


#: Edges tested against all rays of a sweep at once.
_CHUNK = 192


def _first_hits(
    v: np.ndarray, d: np.ndarray, seg: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance to the first of ``seg`` hit by each unit ray ``v + t d`` (inf if none), index."""
    a = seg[:, 0]
    e = seg[:, 1] - a
    w = a - v
    denom = d[:, :1] * e[None, :, 1] - d[:, 1:] * e[None, :, 0]
    num_t = w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]
    num_s = w[None, :, 0] * d[:, 1:] - w[None, :, 1] * d[:, :1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num_t[None, :] / denom
        s = num_s / denom
    ok = (np.abs(denom) > 1e-300) & (t > tol) & (s >= 0.0) & (s <= 1.0)
    t = np.where(ok, t, np.inf)
    j = np.argmin(t, axis=1)
    return t[np.arange(len(j)), j], j


def _distance_to_segments(v: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Euclidean distance from ``v`` to each segment [m]."""
    a = seg[:, 0]
    e = seg[:, 1] - a
    ee = np.einsum("ij,ij->i", e, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.clip(np.einsum("ij,ij->i", v - a, e) / ee, 0.0, 1.0)
    f = np.where(ee > 0.0, f, 0.0)
    q = a + f[:, None] * e - v
    return np.hypot(q[:, 0], q[:, 1])


def _merge(sw: _Sweep) -> _Sweep:
    """Join consecutive pieces that hit the same edge (their common side is no ray)."""
    if len(sw.hit) <= 1:
        return sw
    keep_b = np.ones(len(sw.b), dtype=bool)
    same = sw.hit[1:] == sw.hit[:-1]
    keep_b[1:-1] = ~same
    keep_h = np.ones(len(sw.hit), dtype=bool)
    keep_h[1:] = ~same
    return _Sweep(sw.b[keep_b], sw.hit[keep_h])


def _points_on(v: np.ndarray, angles: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Where the rays from ``v`` at ``angles`` meet the lines of ``seg`` (one edge each) [m]."""
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    a = seg[:, 0]
    e = seg[:, 1] - a
    w = a - v
    denom = u[:, 0] * e[:, 1] - u[:, 1] * e[:, 0]
    num_s = w[:, 0] * u[:, 1] - w[:, 1] * u[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(denom) > 1e-300, num_s / denom, 0.0)
    s = np.clip(np.nan_to_num(s), 0.0, 1.0)
    return a + s[:, None] * e


class _Collector:
    """Accumulates triangles, rays and fans."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []
        self.rays: list[np.ndarray] = []
        self.fans: list[np.ndarray] = []
        self.n_runs = 0

    def add_run(
        self, v: np.ndarray, sw: _Sweep, seg: np.ndarray, poly: np.ndarray, kind: int
    ) -> None:
        """One contiguous run of pieces that all hit something."""
        k = len(sw.hit)
        if k == 0:
            return
        hs = seg[sw.hit]
        p0 = _points_on(v, sw.b[:-1], hs)
        p1 = _points_on(v, sw.b[1:], hs)
        run = self.n_runs
        self.n_runs += 1
        self.rows.append(
            (
                np.broadcast_to(v, (k, 2)),
                p0,
                p1,
                sw.b[:-1],
                sw.b[1:],
                np.full(k, kind),
                poly[sw.hit],
                np.full(k, run),
            )
        )
        fan = np.empty((2 * k + 1, 2))
        fan[0] = v
        fan[1::2] = p0
        fan[2::2] = p1
        self.fans.append(fan)

    def result(self) -> VisibilityTriangles:
        if not self.rows:
            z2 = np.zeros((0, 2))
            z = np.zeros(0)
            zi = np.zeros(0, dtype=int)
            return VisibilityTriangles(z2, z2, z2, z, z, zi, zi, zi, np.zeros((0, 2, 2)), [])
        cols = [np.concatenate([r[c] for r in self.rows]) for c in range(8)]
        fans = [Polygon(f) for f in self.fans if len(f) >= 3]
        rays = np.concatenate(self.rays) if self.rays else np.zeros((0, 2, 2))
        return VisibilityTriangles(
            cols[0].astype(float),
            cols[1],
            cols[2],
            cols[3],
            cols[4],
            cols[5].astype(int),
            cols[6].astype(int),
            cols[7].astype(int),
            rays,
            fans,
        )


def _runs(sw: _Sweep, good: np.ndarray) -> list[_Sweep]:
    """Split a sweep into maximal runs of consecutive pieces where ``good`` holds."""
    out: list[_Sweep] = []
    idx = np.flatnonzero(good)
    if len(idx) == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[0], breaks + 1])
    stops = np.concatenate([breaks + 1, [len(idx)]])
    for s0, s1 in zip(starts, stops, strict=True):
        i0, i1 = idx[s0], idx[s1 - 1]
        out.append(_Sweep(sw.b[i0 : i1 + 2], sw.hit[i0 : i1 + 1]))
    return out


def _sector(v: np.ndarray, lo: float, hi: float, radius: float) -> Polygon:
    n = max(2, math.ceil((hi - lo) / (math.pi / 8)) + 1)
    ang = np.linspace(lo, hi, n)
    r = radius / math.cos(min(math.pi / 3, (hi - lo) / (2 * (n - 1))))
    pts = v + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return Polygon(np.vstack([v, pts]))


def sweep_visibility_triangles(
    env: Environment, target: Polygon, visible: Sequence[bool] | np.ndarray | None = None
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
    """
    idx = _env_index(env)
    tol = idx.tol
    tc = np.asarray(target.exterior.coords, dtype=float)[:-1]
    m = len(tc)
    flags = _edge_flags(visible, m, bool(target.exterior.is_ccw))
    if not target.exterior.is_ccw:
        tc = tc[::-1]
    masked = not bool(flags.all())
    tseg = np.stack([tc, np.roll(tc, -1, axis=0)], axis=1)
    seg = np.concatenate([idx.ab, tseg], axis=0)
    poly = np.concatenate([idx.poly, np.full(m, TARGET, dtype=int)])
    seen = np.concatenate([np.zeros(idx.n, dtype=bool), flags])
    t_ids = np.arange(idx.n, idx.n + m)
    all_ids = np.arange(len(seg))
    hull = target.convex_hull
    hull_xy = np.asarray(hull.exterior.coords, dtype=float)[:-1]
    centroid = np.asarray(hull.centroid.coords[0])
    out = _Collector()
    radius = 2.0 * idx.scale

    # Environment vertices on the target's boundary are points of the target: direct apexes.
    touching = shapely.dwithin(idx.points, target.exterior, tol)
    direct: list[tuple[np.ndarray, list[tuple[float, float]]]] = []
    # With unflagged edges: points of the target's boundary where a sight line can graze it.
    grazing: list[tuple[np.ndarray, list[tuple[float, float]], np.ndarray]] = []
    t_lines = shapely.linestrings(tseg)
    for ti in np.flatnonzero(touching):
        v = idx.ab[ti, 0]
        near_env = idx.tree.query(Point(v), predicate="dwithin", distance=tol)
        blocked = idx.blocked_at(int(ti), near_env)
        near_t = np.flatnonzero(shapely.dwithin(t_lines, Point(v), tol))
        blocked.extend(_target_arcs(v, tseg, near_t, tol))
        free = _free_arcs(blocked)
        if not masked:
            direct.append((v, free))
            continue
        on_seen = [int(j) for j in near_t if flags[j]]
        if on_seen:
            direct.append((v, _intersect_arcs(free, [_outward(tseg[j]) for j in on_seen])))
        grazing.append((v, _pass_through_arcs(free), np.array([ti, idx.prev[ti]])))
    # The target's own vertices.
    for k in range(m):
        v = tc[k]
        blocked = [_wedge(v, tseg[(k - 1) % m], tseg[k])]
        near_env = idx.tree.query(Point(v), predicate="dwithin", distance=tol)
        blocked.extend(idx.touching_arcs(v, near_env))
        free = _free_arcs(blocked)
        if not masked:
            direct.append((v, free))
            continue
        ends = [j for j in ((k - 1) % m, k) if flags[j]]
        if ends:
            direct.append((v, _intersect_arcs(free, [_outward(tseg[j]) for j in ends])))
        grazing.append((v, _pass_through_arcs(free), np.empty(0, dtype=int)))
    for v, arcs in direct:
        for lo, hi in arcs:
            sw = _merge(_sweep(v, lo, hi, seg, all_ids, np.empty(0), tol))
            for r in _runs(sw, sw.hit >= 0):
                out.add_run(v, r, seg, poly, KIND_DIRECT)
                pts = _points_on(v, r.b, _edge_for_boundaries(r, seg))
                out.rays.append(np.stack([np.broadcast_to(v, pts.shape), pts], axis=1))

    # Pass-through vertices: forward towards the target, backward away from it.
    todo: list[tuple[int, list[tuple[float, float]]]] = []
    for i, arcs in idx.pass_through():
        if touching[i]:
            continue
        v = idx.ab[i, 0]
        if hull.distance(Point(v)) <= tol:
            span = [(-math.pi, math.pi)]
        else:
            rel = tc - v
            ref = _angle(*(centroid - v))
            ang = np.mod(np.arctan2(rel[:, 1], rel[:, 0]) - ref + math.pi, _TWO_PI) - math.pi
            span = [(ref + float(ang.min()), ref + float(ang.max()))]
        fwd = _intersect_arcs(arcs, span)
        if fwd:
            todo.append((i, fwd))
    if todo:
        verts = np.array([idx.ab[i, 0] for i, _ in todo])
        pts = np.concatenate(
            [verts[:, None, :], np.broadcast_to(hull_xy, (len(verts), *hull_xy.shape))], axis=1
        )
        cones = shapely.convex_hull(shapely.multipoints(pts))
        pairs = idx.tree.query(cones, predicate="intersects")
        order = np.argsort(pairs[0], kind="stable")
        q, cand = pairs[0][order], pairs[1][order]
        bounds = np.searchsorted(q, np.arange(len(todo) + 1))
        for n_apex, (i, fwd) in enumerate(todo):
            v = idx.ab[i, 0]
            exclude = np.array([i, idx.prev[i]])
            near = cand[bounds[n_apex] : bounds[n_apex + 1]]
            near = _without(near, exclude)
            ids = np.concatenate([near, t_ids])
            for lo, hi in fwd:
                sw = _merge(_sweep(v, lo, hi, seg[ids], ids, np.empty(0), tol))
                for r in _runs(sw, (sw.hit >= 0) & seen[np.maximum(sw.hit, 0)]):
                    _pass_through_run(out, v, exclude, r, idx, seg, poly, t_ids, tol, radius)
    if grazing:
        # Apexes on the target: every blocking env edge meets the target's hull.
        near_hull = idx.tree.query(hull, predicate="intersects")
        for v, arcs, exclude in grazing:
            near = _without(near_hull, exclude)
            ids = np.concatenate([near, t_ids])
            for lo, hi in arcs:
                sw = _merge(_sweep(v, lo, hi, seg[ids], ids, np.empty(0), tol))
                for r in _runs(sw, (sw.hit >= 0) & seen[np.maximum(sw.hit, 0)]):
                    _pass_through_run(out, v, exclude, r, idx, seg, poly, t_ids, tol, radius)
    return out.result()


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


def _without(ids: np.ndarray, exclude: np.ndarray) -> np.ndarray:
    """``ids`` without the (at most two) edges in ``exclude``."""
    keep = np.ones(len(ids), dtype=bool)
    for j in exclude:
        keep &= ids != j
    return ids[keep]


def _outward(seg: np.ndarray) -> tuple[float, float]:
    """Directions towards the outward side of a target edge (material on its left) [rad]."""
    return _half_plane(seg[::-1])


def _edge_for_boundaries(r: _Sweep, seg: np.ndarray) -> np.ndarray:
    """For each boundary angle of a run, an edge hit next to it (the piece after, or before)."""
    h = np.append(r.hit, r.hit[-1])
    return seg[h]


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
            arcs.append(_wedge(v, tseg[(j - 1) % m], tseg[j]))
        elif np.hypot(*(b - v)) <= tol:
            continue
        else:
            arcs.append(_half_plane(tseg[j]))
    return arcs


def _pass_through_run(
    out: _Collector,
    v: np.ndarray,
    exclude: np.ndarray,
    fwd: _Sweep,
    idx: _EnvIndex,
    seg: np.ndarray,
    poly: np.ndarray,
    t_ids: np.ndarray,
    tol: float,
    radius: float,
) -> None:
    """Forward triangles of a run that sees the target, and the backward sweep behind ``v``.

    ``exclude`` holds the env edges that end at ``v`` (they cannot block rays leaving it).
    """
    out.add_run(v, fwd, seg, poly, KIND_FORWARD)
    lo, hi = float(fwd.b[0]) + math.pi, float(fwd.b[-1]) + math.pi
    near = idx.tree.query(_sector(v, lo, hi, radius), predicate="intersects")
    near = _without(near, exclude)
    ids = np.concatenate([near, t_ids])
    bw = _sweep(v, lo, hi, seg[ids], ids, fwd.b[1:-1] + math.pi, tol)
    # Keep the forward breakpoints as sides (they are rays) but merge hidden events.
    bw_m = _merge(bw)
    for r in _runs(bw_m, bw_m.hit >= 0):
        out.add_run(v, r, seg, poly, KIND_BACKWARD)
    # Rays: every side of a forward or backward triangle, from behind v to the target.
    sides = np.unique(np.concatenate([fwd.b, bw_m.b - math.pi]))
    kf = np.clip(np.searchsorted(fwd.b, sides, side="right") - 1, 0, len(fwd.hit) - 1)
    kb = np.clip(np.searchsorted(bw.b, sides + math.pi, side="right") - 1, 0, len(bw.hit) - 1)
    hit_b = bw.hit[kb]
    okb = hit_b >= 0
    if okb.any():
        front = _points_on(v, sides[okb], seg[fwd.hit[kf[okb]]])
        back = _points_on(v, sides[okb] + math.pi, seg[hit_b[okb]])
        out.rays.append(np.stack([back, front], axis=1))

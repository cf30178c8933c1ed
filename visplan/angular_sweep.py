"""Angular sweeps at many apexes at once: events, pieces and first hits (paper 3.2.1).

A *sweep* at an apex ``v`` over an arc of directions ``[lo, hi]`` splits the arc at its *events*
(the directions of segment endpoints seen from ``v``) into pieces; between two consecutive
events the first segment a ray from ``v`` hits cannot change, because segments do not cross.
:meth:`SweepContext.sweep` runs every sweep of one phase of
:func:`visplan.visibility_graph.sweep_visibility_triangles` together, as array operations:

* events come from the segments near each apex: an STRtree query of the sector of directions,
  truncated at a radius ``r``;
* the first hit of each piece is found by casting its middle ray, of length ``r``, against the
  STRtree of the environment's edges and against the target's edges;
* a piece is *settled* when the segment ``s`` its middle ray hits first is nearer than ``r`` at
  both ends of the piece: the distance from ``v`` to ``s`` along a ray is ``h / cos(angle)``
  over the piece, largest at its ends, so every ray of the piece meets ``s`` within ``r``; any
  segment hit before ``s`` anywhere in the piece would then meet the truncated sector, be a
  candidate and put an event inside the piece. The unsettled pieces are swept again with four
  times the radius, until the radius covers the room.

Far apexes that are walled in near them (most of them in a cluttered room) are thus settled by
the few edges around them, which keeps the work close to linear in the number of vertices.

The arcs a sweep runs over are built in :mod:`visplan.direction_arcs`; the ray arithmetic it
repeats over arrays of rays is in :mod:`visplan.sweep_rays`.

Frames and units: world frame, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from visplan.direction_arcs import ANGLE_EPS, TWO_PI, _directions, mod_two_pi
from visplan.sweep_rays import (
    VertexAngles,
    _first_per_group,
    _ray_params,
    _ray_params_columns,
    _spans,
)

__all__ = ["Pieces", "SweepContext", "merge", "runs"]

#: Sweeps over at most this many segments test every ray against every segment.
_DENSE = 400
#: Rays times segments tested in one array operation at most (memory).
_BLOCK = 1 << 20


@dataclass
class Pieces:
    """Angular pieces of many sweeps, grouped by job and in angular order within each.

    ``hit`` indexes the sweep's segments (the environment's edges, then the target's), or is
    -1 when the middle ray meets nothing.
    """

    job: np.ndarray
    b0: np.ndarray
    b1: np.ndarray
    hit: np.ndarray

    def __len__(self) -> int:
        return len(self.job)

    def take(self, keep: np.ndarray) -> Pieces:
        return Pieces(self.job[keep], self.b0[keep], self.b1[keep], self.hit[keep])


class SweepContext:
    """What every sweep of one call shares: the environment's edges and tree, the target."""

    def __init__(
        self,
        env_seg: np.ndarray,
        tree: shapely.STRtree,
        vertices: np.ndarray,
        vertex_tree: shapely.STRtree,
        target_seg: np.ndarray,
        tol: float,
        reach: float,
        start_radius: float,
        ray_step: float,
        angles: VertexAngles | None = None,
    ) -> None:
        self.env_seg = env_seg
        self.tree = tree
        self.vertices = vertices
        self.vertex_tree = vertex_tree
        self.target_seg = target_seg
        self.seg = np.concatenate([env_seg, target_seg], axis=0)
        self._all_tree: shapely.STRtree | None = None if len(target_seg) else tree
        self.n_env = len(env_seg)
        self.tol = tol
        self.reach = reach
        self.start_radius = min(start_radius, reach)
        self.ray_step = min(ray_step, reach)
        # Few segments: every ray against every segment, as one array operation, is cheaper
        # than any tree.
        self.dense = len(self.seg) <= _DENSE and self.start_radius >= reach
        # Dense sweeps at environment vertices read the environment's part of their angles.
        self.angles = angles if self.dense else None
        # The segments' starts and directions, one contiguous column each (``_ray_params``'s
        # ``a`` and ``e``): gathering columns is several times faster than rows of pairs.
        a, b = self.seg[:, 0], self.seg[:, 1]
        self.columns = (a[:, 0].copy(), a[:, 1].copy(), b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])

    @property
    def all_tree(self) -> shapely.STRtree:
        """The environment's and the target's edges in one tree, for the ray casts of large maps.

        Built on first use: dense sweeps (small maps) test every segment and never ask for it,
        and it holds this call's target, so it cannot be kept on the environment.
        """
        if self._all_tree is None:
            self._all_tree = shapely.STRtree(shapely.linestrings(self.seg))
        return self._all_tree

    def _candidates(
        self, apex: np.ndarray, lo: np.ndarray, hi: np.ndarray, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(interval, env vertex) pairs of the vertices within ``r`` of each apex, in (a box
        around) its sector: the only endpoints that can bound a settled piece (module notes)."""
        width = hi - lo
        k = 5
        t = np.linspace(0.0, 1.0, k)
        ang = lo[:, None] + width[:, None] * t[None, :]
        rr = (r / math.cos(math.pi / 16.0))[:, None]
        arc = apex[:, None, :] + rr[..., None] * np.stack([np.cos(ang), np.sin(ang)], -1)
        x0 = np.minimum(apex[:, 0], arc[..., 0].min(axis=1))
        x1 = np.maximum(apex[:, 0], arc[..., 0].max(axis=1))
        y0 = np.minimum(apex[:, 1], arc[..., 1].min(axis=1))
        y1 = np.maximum(apex[:, 1], arc[..., 1].max(axis=1))
        wide = width > math.pi / 2
        x0 = np.where(wide, apex[:, 0] - r, x0)
        x1 = np.where(wide, apex[:, 0] + r, x1)
        y0 = np.where(wide, apex[:, 1] - r, y0)
        y1 = np.where(wide, apex[:, 1] + r, y1)
        qi, vj = self.vertex_tree.query(shapely.box(x0, y0, x1, y1))
        d = self.vertices[vj] - apex[qi]
        close = np.hypot(d[:, 0], d[:, 1]) <= rr[qi, 0]
        return qi[close], vj[close]

    def _events(
        self,
        apex: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        r: np.ndarray,
        extra_iv: np.ndarray,
        extra_angle: np.ndarray,
        vid: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sorted ``(interval, angle)`` of the piece boundaries of every interval (``vid``:
        the environment vertex at each interval's apex, for the cached angles)."""
        n = len(apex)
        m = len(self.target_seg)
        if vid is not None and self.angles is not None:
            nv = len(self.vertices)
            owner = np.repeat(np.arange(n), nv)
            rel_ang = self.angles.vertex[vid].ravel()
            if m:
                t_owner = np.repeat(np.arange(n), m)
                owner = np.concatenate([owner, t_owner])
                rel_ang = np.concatenate([rel_ang, _directions(apex, self.target_seg[:, 0])])
        else:
            if self.dense:
                # Every apex against every vertex, row by row: as ``arctan2`` of the tiled
                # vertices minus the repeated apexes, without building either.
                nv = len(self.vertices)
                owner = np.repeat(np.arange(n), nv)
                rel_ang = _directions(apex, self.vertices)
                if m:
                    owner = np.concatenate([owner, np.repeat(np.arange(n), m)])
                    rel_ang = np.concatenate([rel_ang, _directions(apex, self.target_seg[:, 0])])
            else:
                qi, vj = self._candidates(apex, lo, hi, r)
                ends = self.vertices[vj]
                owner = qi
                if m:
                    tv = self.target_seg[:, 0]
                    ends = np.concatenate([ends, np.tile(tv, (n, 1))])
                    owner = np.concatenate([owner, np.repeat(np.arange(n), m)])
                rel_ang = np.arctan2(ends[:, 1] - apex[owner, 1], ends[:, 0] - apex[owner, 0])
        rel = mod_two_pi(rel_ang - lo[owner])
        if len(extra_iv):
            owner = np.concatenate([owner, extra_iv])
            rel = np.concatenate([rel, np.mod(extra_angle - lo[extra_iv], TWO_PI)])
        width = hi - lo
        inside = (rel > ANGLE_EPS) & (rel < width[owner] - ANGLE_EPS)
        owner = np.concatenate([owner[inside], np.arange(n), np.arange(n)])
        rel = np.concatenate([rel[inside], np.zeros(n), width])
        order = np.lexsort((rel, owner))
        owner, rel = owner[order], rel[order]
        keep = np.concatenate(([True], (owner[1:] != owner[:-1]) | (rel[1:] != rel[:-1])))
        return owner[keep], rel[keep]

    def _hits(
        self, apex: np.ndarray, theta: np.ndarray, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """First segment met by each ray ``apex + t (cos theta, sin theta)``, ``t <= r``.

        The segments are found with an STRtree a stretch of the ray at a time (the first of
        ``ray_step``, each next one twice as long, so that a long diagonal ray never asks
        for every edge in its bounding box); only rays that met nothing go on. The exact test
        is the arithmetic of ``_ray_params``.
        """
        k = len(apex)
        d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        if self.dense:
            return self._dense_hits(apex, d, r)
        best_t = np.full(k, np.inf)
        best = np.full(k, -1, dtype=np.int64)
        step = self.ray_step
        todo = np.arange(k)
        t0 = np.zeros(k)
        while len(todo):
            t1 = np.minimum(t0[todo] + step, np.minimum(r[todo], best_t[todo]))
            a = apex[todo] + t0[todo, None] * d[todo]
            b = apex[todo] + t1[:, None] * d[todo]
            qi, sj = self.all_tree.query(shapely.linestrings(np.stack([a, b], axis=1)))
            found = np.zeros(len(todo), dtype=bool)
            if len(qi):
                pi = todo[qi]
                t, s, den = _ray_params(apex[pi], d[pi], self.seg[sj])
                ok = (np.abs(den) > 1e-300) & (t > self.tol) & (s >= 0.0) & (s <= 1.0)
                ok &= t <= np.minimum(r[pi], best_t[pi])
                qi, sj, t = qi[ok], sj[ok], t[ok]
                first = _first_per_group(qi, t, len(todo))
                found = first >= 0
                rows = todo[found]
                best_t[rows] = t[first[found]]
                best[rows] = sj[first[found]]
            t0[todo] = t1
            more = ~found & (t1 < np.minimum(r[todo], best_t[todo]))
            todo = todo[more]
            step *= 2.0  # the few rays still going are far from everything: longer stretches
        return best, best_t

    def _angular_hits(
        self,
        apex: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        group: np.ndarray,
        theta: np.ndarray,
        r: np.ndarray,
        vid: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_hits` for few segments: each ray against the segments whose angular span,
        seen from its interval's apex, contains the ray's direction.

        ``apex``, ``lo``, ``hi`` and ``r`` are per interval; ``group`` gives each ray's interval
        (rays sorted by interval, then angle) and ``theta`` its direction. A segment not
        through the apex spans less than pi; a ray can only meet it inside that span, so these
        candidates are a superset of the segments hit (the span is widened by a hair).
        """
        k = len(theta)
        n_iv = len(apex)
        a = self.seg[:, 0]
        if k == 0:
            return np.full(0, -1, dtype=np.int64), np.full(0, np.inf)
        if vid is not None and self.angles is not None:
            # The environment's edges as seen from environment vertices: cached, the same floats.
            start = self.angles.span_start[vid]
            width = self.angles.span_width[vid]
            if len(self.target_seg):
                ts, tw = _spans(apex, self.target_seg[:, 0], self.target_seg[:, 1])
                start = np.concatenate([start, ts], axis=1)
                width = np.concatenate([width, tw], axis=1)
        else:
            start, width = _spans(apex, a, self.seg[:, 1])
        eps = 1e-9
        # Spans in each interval's frame: relative to its lo, widened by eps.
        rel0 = mod_two_pi(start - lo[:, None] - eps)
        rel1 = rel0 + width + 2.0 * eps
        # Rays in the same frame, keyed so that one searchsorted serves every interval.
        span = 4.0 * math.pi
        key = group * span + np.mod(theta - lo[group], TWO_PI)
        # The keys of each interval's rays lie between its first and last ray's (the rays are
        # sorted by interval, then angle, and a middle ray is more than ANGLE_EPS / 2 inside
        # its interval, so the keys are sorted): a query of an (interval, segment) pair outside
        # them finds no ray (the other intervals' keys are more than 2 pi away), so only the
        # other pairs are searched. The searches, and the order of what they find, are those
        # of every pair.
        at = np.arange(n_iv)
        r_lo = np.searchsorted(group, at, side="left")
        r_hi = np.searchsorted(group, at, side="right")
        has = r_hi > r_lo
        k_min = np.where(has, key[np.minimum(r_lo, k - 1)], np.inf)[:, None]
        k_max = np.where(has, key[np.maximum(r_hi - 1, 0)], -np.inf)[:, None]
        base = (at * span)[:, None]
        q_lo = base + rel0
        q_hi = base + np.minimum(rel1, TWO_PI)
        live_iv, live_seg = np.nonzero((q_lo <= k_max) & (q_hi >= k_min))
        first = np.searchsorted(key, q_lo[live_iv, live_seg], side="left")
        last = np.searchsorted(key, q_hi[live_iv, live_seg], side="right")
        # A span past 2 pi wraps round to the start of the interval's frame.
        # (Only the few pairs past 2 pi are looked at: the same pairs, in the same order.)
        wrap_iv, wrap_seg = np.nonzero(rel1 > TWO_PI)
        w_base = base[wrap_iv, 0]
        w_hi = w_base + (rel1[wrap_iv, wrap_seg] - TWO_PI)
        wrap = (w_base <= k_max[wrap_iv, 0]) & (w_hi >= k_min[wrap_iv, 0])
        wrap_iv, wrap_seg, w_base, w_hi = wrap_iv[wrap], wrap_seg[wrap], w_base[wrap], w_hi[wrap]
        first_w = np.searchsorted(key, w_base, side="left")
        last_w = np.searchsorted(key, w_hi, side="right")
        starts = np.concatenate([first, first_w])
        counts = np.concatenate([last - first, last_w - first_w])
        segs = np.concatenate([live_seg, wrap_seg])
        keep = counts > 0
        starts, counts, segs = starts[keep], counts[keep], segs[keep]
        total = int(counts.sum())
        best = np.full(k, -1, dtype=np.int64)
        best_t = np.full(k, np.inf)
        if total == 0:
            return best, best_t
        offs = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
        ray = np.repeat(starts, counts) + offs
        sj = np.repeat(segs, counts)
        ax, ay, ex, ey = self.columns
        t, s, den = _ray_params_columns(
            apex[group, 0][ray],
            apex[group, 1][ray],
            np.cos(theta)[ray],
            np.sin(theta)[ray],
            ax[sj],
            ay[sj],
            ex[sj],
            ey[sj],
        )
        ok = (np.abs(den) > 1e-300) & (t > self.tol) & (s >= 0.0) & (s <= 1.0)
        ok &= t <= r[group][ray]
        ray, sj, t = ray[ok], sj[ok], t[ok]
        first_hit = _first_per_group(ray, t, k)
        has = first_hit >= 0
        best[has] = sj[first_hit[has]]
        best_t[has] = t[first_hit[has]]
        return best, best_t

    def _dense_hits(
        self, apex: np.ndarray, d: np.ndarray, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_hits` by testing every ray against every segment (few segments)."""
        k = len(apex)
        a = self.seg[:, 0]
        e = self.seg[:, 1] - a
        best = np.full(k, -1, dtype=np.int64)
        best_t = np.full(k, np.inf)
        rows = max(1, _BLOCK // max(len(a), 1))
        for s0 in range(0, k, rows):
            v = apex[s0 : s0 + rows, None, :]
            dd = d[s0 : s0 + rows, None, :]
            w = a[None, :, :] - v
            denom = dd[..., 0] * e[None, :, 1] - dd[..., 1] * e[None, :, 0]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / denom
                sp = (w[..., 0] * dd[..., 1] - w[..., 1] * dd[..., 0]) / denom
            ok = (np.abs(denom) > 1e-300) & (t > self.tol) & (sp >= 0.0) & (sp <= 1.0)
            ok &= t <= r[s0 : s0 + rows, None]
            t = np.where(ok, t, np.inf)
            j = np.argmin(t, axis=1)
            tj = t[np.arange(len(j)), j]
            best_t[s0 : s0 + rows] = tj
            best[s0 : s0 + rows] = np.where(np.isfinite(tj), j, -1)
        return best, best_t

    def _reach_at(self, apex: np.ndarray, theta: np.ndarray, hit: np.ndarray) -> np.ndarray:
        """Distance along the rays at ``theta`` to the lines of the hit segments (inf if none)."""
        d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        t, _, den = _ray_params(apex, d, self.seg[np.maximum(hit, 0)])
        t = np.where((np.abs(den) > 1e-300) & (hit >= 0), t, np.inf)
        return np.where(t >= 0.0, t, np.inf)

    def sweep(
        self,
        apex: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        extra_job: np.ndarray | None = None,
        extra_angle: np.ndarray | None = None,
        apex_vertex: np.ndarray | None = None,
    ) -> Pieces:
        """The pieces and first hits of the sweeps ``[lo[j], hi[j]]`` at ``apex[j]``.

        ``extra_job`` / ``extra_angle`` add breakpoints of one's own to a job (kept even where
        the first hit does not change). ``apex_vertex``, when every apex is an environment
        vertex, gives its index in ``vertices``: a dense sweep then reads the environment's
        part of its angles from the context's :class:`VertexAngles` (the same numbers).
        """
        n_jobs = len(apex)
        if n_jobs == 0:
            z = np.zeros(0)
            return Pieces(np.zeros(0, dtype=np.int64), z, z, np.zeros(0, dtype=np.int64))
        ex_job = np.zeros(0, dtype=np.int64) if extra_job is None else np.asarray(extra_job)
        ex_ang = np.zeros(0) if extra_angle is None else np.asarray(extra_angle, dtype=float)
        # Intervals still to sweep: (job, lo, hi, radius).
        iv_job = np.arange(n_jobs)
        iv_lo = np.asarray(lo, dtype=float)
        iv_hi = np.asarray(hi, dtype=float)
        iv_r = np.full(n_jobs, self.start_radius)
        done: list[Pieces] = []
        while len(iv_job):
            v = apex[iv_job]
            # Extra breakpoints of each interval's job.
            if len(ex_job):
                order = np.argsort(iv_job, kind="stable")
                pos = np.searchsorted(iv_job[order], ex_job, side="left")
                cnt = np.searchsorted(iv_job[order], ex_job, side="right") - pos
                rep = np.repeat(np.arange(len(ex_job)), cnt)
                offs = np.arange(len(rep)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
                e_iv = order[pos[rep] + offs]
                e_ang = ex_ang[rep]
            else:
                e_iv, e_ang = np.zeros(0, dtype=np.int64), np.zeros(0)
            vid = None if apex_vertex is None else apex_vertex[iv_job]
            owner, rel = self._events(v, iv_lo, iv_hi, iv_r, e_iv, e_ang, vid)
            same = owner[1:] == owner[:-1]
            k = np.flatnonzero(same)
            p_iv = owner[k]
            b0 = iv_lo[p_iv] + rel[k]
            b1 = iv_lo[p_iv] + rel[k + 1]
            mid = 0.5 * (b0 + b1)
            if self.dense:
                hit, t_mid = self._angular_hits(v, iv_lo, iv_hi, p_iv, mid, iv_r, vid)
            else:
                hit, t_mid = self._hits(v[p_iv], mid, iv_r[p_iv])
            final = iv_r[p_iv] >= self.reach
            if final.all():
                # Swept out to the whole room (always so in a dense sweep): all settled.
                settled = final
            else:
                near = np.maximum(
                    self._reach_at(v[p_iv], b0, hit), self._reach_at(v[p_iv], b1, hit)
                )
                settled = final | ((hit >= 0) & (t_mid <= iv_r[p_iv]) & (near < iv_r[p_iv]))
            done.append(Pieces(iv_job[p_iv[settled]], b0[settled], b1[settled], hit[settled]))
            # Unsettled pieces, joined where contiguous, are swept again farther out.
            un = np.flatnonzero(~settled)
            if len(un) == 0:
                break
            start = np.concatenate(
                ([True], (p_iv[un[1:]] != p_iv[un[:-1]]) | (b0[un[1:]] != b1[un[:-1]]))
            )
            first = un[start]
            last = un[np.concatenate((start[1:], [True]))]
            iv_job = iv_job[p_iv[first]]
            iv_r = np.minimum(iv_r[p_iv[first]] * 4.0, self.reach)
            iv_lo, iv_hi = b0[first], b1[last]
        if len(done) == 1:
            # One pass (every dense sweep): its pieces are already in (job, angle) order, the
            # intervals being the jobs in order and each one's breakpoints sorted (``lo`` plus
            # a sorted ``rel`` never decreases), so the stable sort below would not move them.
            return done[0]
        out = Pieces(
            np.concatenate([p.job for p in done]),
            np.concatenate([p.b0 for p in done]),
            np.concatenate([p.b1 for p in done]),
            np.concatenate([p.hit for p in done]),
        )
        order = np.lexsort((out.b0, out.job))
        return out.take(order)


def merge(p: Pieces) -> Pieces:
    """Join consecutive pieces of a job that hit the same segment (their side is no ray)."""
    if len(p) <= 1:
        return p
    start = np.concatenate(([True], (p.job[1:] != p.job[:-1]) | (p.hit[1:] != p.hit[:-1])))
    first = np.flatnonzero(start)
    last = np.concatenate((first[1:] - 1, [len(p) - 1]))
    return Pieces(p.job[first], p.b0[first], p.b1[last], p.hit[first])


def runs(p: Pieces, good: np.ndarray) -> tuple[Pieces, np.ndarray]:
    """The pieces where ``good`` holds, and for each the index of its maximal run of
    consecutive good pieces of one job (numbered from 0 in order)."""
    idx = np.flatnonzero(good)
    if len(idx) == 0:
        return p.take(idx), np.zeros(0, dtype=np.int64)
    start = np.concatenate(([True], (np.diff(idx) > 1) | (p.job[idx[1:]] != p.job[idx[:-1]])))
    return p.take(idx), np.cumsum(start) - 1

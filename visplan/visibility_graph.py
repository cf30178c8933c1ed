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

This module runs the phases of that computation (direct, pass-through and grazing sweeps) and
is home to its entry points. Its pieces live beside it: the environment's edges, pass-through
vertices and pinch points in :mod:`visplan.edge_index`; the target's edges, flags and apexes in
:mod:`visplan.target_apexes`; the triangles, fans and rays it returns in
:mod:`visplan.triangle_fans`; the batched sweeps in :mod:`visplan.angular_sweep`, built on
:mod:`visplan.direction_arcs` and :mod:`visplan.sweep_rays`.

Frames and units: world frame, metres, radians. Edges are stored with the obstacle material
(or the outside of the room, or the target) on their left.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from visplan.angular_sweep import SweepContext, merge, runs
from visplan.direction_arcs import TWO_PI, clip_arcs
from visplan.edge_index import _EnvIndex
from visplan.environment import Environment
from visplan.sweep_rays import VertexAngles, points_on, vertex_angles
from visplan.target_apexes import (
    _apexes_on_target,
    _convex,
    _edge_flags,
    _outward_arcs,
    _seen_ends,
    _Target,
)
from visplan.triangle_fans import (
    KIND_BACKWARD,
    KIND_DIRECT,
    KIND_FORWARD,
    TARGET,
    VisibilityTriangles,
    _boundaries,
    _Builder,
    _locate,
    _run_ends,
)

__all__ = ["pinch_points", "sweep_visibility_triangles"]

#: Maps with at least this many edges are swept outwards from a small radius
#: (:mod:`visplan.angular_sweep`); smaller ones are swept whole at once.
_PROGRESSIVE = 300


# -- the environment's edges, kept on the environment ----------------------------------------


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


# -- the phases of the sweep ------------------------------------------------------------------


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
    pieces act as one blocker (:func:`visplan.direction_arcs.pass_through_arcs`, and the module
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

"""Shadows cast by obstacle edges with respect to a convex target (paper section 3.1).

The paper's algorithm for complete visibility draws the local inner tangents between the target's
convex hull ``K`` and the obstacles, extends them past the obstacle into *visibility rays*, and
takes the cell of that arrangement that contains the target. This module computes the same cell
through an equivalent, exact formulation that vectorises well:

* A sensor at ``p`` sees ``K`` completely iff ``conv({p} u K)`` stays inside the boundary and
  meets no obstacle interior (paper 3.1.1: every segment from ``p`` to the target is clear).
* Call an edge ``e`` *blocking* with its blocked side (an obstacle's interior, or the outside of
  the room) on its left. The *shadow* of ``e`` is ``S(e) = {p : conv({p} u K) meets e}``, the
  points ``x + t (x - k)`` with ``x`` on ``e``, ``k`` in ``K`` and ``t >= 0``. Its closure is
  ``e (+) W`` with ``W = cone(e - K)``, the cone spanned by the vectors from the vertices of
  ``K`` to the endpoints of ``e`` (write ``x + t (x - k)`` as a convex combination of points of
  ``a + W`` and ``b + W``). So a shadow is convex, bounded by ``e`` and two rays along the
  extreme generators of ``W``: the paper's visibility rays, which leave an obstacle vertex
  along a local inner tangent, away from the target. A convex obstacle ``B`` casts
  ``B (+) cone(B - K)`` as a whole.
* The set of bad placements is the union of the obstacle interiors and the shadows of the
  blocking edges that face the target (a segment from the target into an obstacle enters it
  through such an edge), up to sets of measure zero. So the region is the boundary minus the
  obstacles, minus the shadows, minus ``K``: the single cell of the paper's arrangement.

Each shadow is built as the convex polygon ``conv(e (+) fan)``, where the fan spans ``W`` with
radius ``reach`` beyond the room's diameter: a room point ``x + w`` of the shadow has
``|w| <= diameter``, so within the room the polygon is the exact shadow, its edges are ``e`` and
two tangent rays, and the vertices of the final region are where those rays meet edges, exact
up to floating point.

Culling keeps this near-linear in practice: edges whose target side is empty (back-facing) cast
no shadow of their own, room edges whose shadow lies outside the room are dropped, and obstacles
(or single edges) already covered by the shadows of nearer obstacles are skipped, since
``x in S(e')`` implies ``S(x) subset S(e')`` (conv({x} u K) lies in conv({p} u K) for x in it).

Frames and units: world frame, metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

from visplan.environment import Environment

__all__ = [
    "BlockingEdges",
    "blocking_edges",
    "edge_shadows",
    "inner_tangents",
    "shadow_union",
    "visibility_rays",
]

#: Directions of the fan that spans a shadow's cone W: its two extreme generators (the tangent
#: rays) and three between them, so that no sub-angle exceeds pi / 4 (see ``_reach``).
_CONE_DIRECTIONS = 5

#: Obstacles processed before the first covering test, then doubled every batch.
_FIRST_BATCH = 32


@dataclass(frozen=True)
class BlockingEdges:
    """The edges that can block a line of sight, each with its blocked side on its left.

    Attributes
    ----------
    edges : ndarray, shape (N, 2, 2)
        Segments ``[[ax, ay], [bx, by]]`` [m]. For an obstacle edge the obstacle's interior lies
        to the left of ``a -> b``; for a room edge the outside of the room does (the boundary is
        walked clockwise).
    owner : ndarray, shape (N,), int
        ``-1`` for an edge of the room boundary, ``i`` for an edge of ``env.obstacles[i]``.
    ring : ndarray, shape (N,), int
        Which ring (boundary, obstacle exterior or hole) the edge belongs to; the edges of a ring
        are consecutive and in order, each ending where the next begins.
    """

    edges: np.ndarray
    owner: np.ndarray
    ring: np.ndarray


def blocking_edges(env: Environment) -> BlockingEdges:
    """Every boundary and obstacle edge of ``env`` with its blocked side on the left."""
    rings = [(-1, np.asarray(env.boundary.exterior.coords, dtype=float)[::-1])]
    for i, ob in enumerate(env.obstacles):
        rings.extend((i, np.asarray(r.coords, dtype=float)) for r in (ob.exterior, *ob.interiors))
    edges = [np.stack([c[:-1], c[1:]], axis=1) for _, c in rings]
    owner = [np.full(len(e), o, dtype=int) for (o, _), e in zip(rings, edges, strict=True)]
    ring = [np.full(len(e), j, dtype=int) for j, e in enumerate(edges)]
    return BlockingEdges(np.concatenate(edges), np.concatenate(owner), np.concatenate(ring))


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _hull_vertices(hull: Polygon) -> np.ndarray:
    return np.asarray(hull.exterior.coords, dtype=float)[:-1]


def _facing(edges: np.ndarray, kv: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """For each edge: whether some hull vertex is strictly right of it, and strictly left."""
    d = edges[:, 1] - edges[:, 0]
    length = np.hypot(d[:, 0], d[:, 1])
    side = _cross(d[:, None, :], kv[None, :, :] - edges[:, None, 0, :])  # (N, m), >0 is left
    lim = tol * np.maximum(length, 1e-300)[:, None]
    return (side < -lim).any(axis=1), (side > lim).any(axis=1)


def _tangent_vertices(
    apex: np.ndarray, kv: np.ndarray, centre: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """The two vertices of ``K`` on the tangents from each apex ``v``.

    Returns their indices ``(N, 2)`` (the extreme generators of ``cone(v - K)`` clockwise and
    counter-clockwise) and a flag ``(N,)`` for apices inside ``K`` (no tangent).
    """
    g = apex[:, None, :] - kv[None, :, :]  # (N, m, 2): from each hull vertex to the apex
    r = apex - centre  # an interior direction of the cone: the centre is inside K
    phi = np.arctan2(_cross(r[:, None, :], g), np.einsum("nk,nmk->nm", r, g))
    degenerate = np.hypot(g[..., 0], g[..., 1]) <= tol  # the apex is a hull vertex
    i_lo = np.argmin(np.where(degenerate, np.inf, phi), axis=1)
    i_hi = np.argmax(np.where(degenerate, -np.inf, phi), axis=1)
    rows = np.arange(len(apex))
    span = phi[rows, i_hi] - phi[rows, i_lo]
    inside = (span > math.pi + 1e-9) | (np.hypot(r[:, 0], r[:, 1]) <= tol)
    return np.stack([i_lo, i_hi], axis=1), inside


def _reach(env: Environment) -> float:
    # A room point x + w of a shadow has x in the room, so |w| <= env.scale; a fan of radius
    # reach with sub-angles <= pi/4 covers the sector of radius reach * cos(pi/8).
    return 1.05 * env.scale / math.cos(math.pi / 8.0)


def _group_shadows(
    env: Environment, apex: np.ndarray, group: np.ndarray, n_groups: int, hull: Polygon
) -> np.ndarray:
    """For each group of apices ``A`` (an edge, or a convex obstacle), its shadow polygon.

    The shadow of ``conv(A)`` is ``conv(A) (+) W`` with ``W = cone(A - K)`` (module notes). A
    room point ``p = x + w`` of it has ``x`` in the room too, so ``|w| <= env.scale``, and the
    polygon ``conv(A) (+) fan`` with ``fan = conv(0, reach * u_j)`` over directions ``u_j``
    spanning ``W`` in steps of at most ``pi / 4`` covers every room point of the shadow. The
    first and last ``u_j`` are the extreme generators themselves (exact tangent directions).

    ``apex`` is ``(P, 2)`` [m]; ``group`` ``(P,)`` in ``0 .. n_groups - 1``, sorted, every
    group non-empty.
    """
    if n_groups == 0:
        return np.empty(0, dtype=object)
    kv = _hull_vertices(hull)
    centre = np.asarray(hull.centroid.coords[0], dtype=float)
    tol = env.tolerance
    starts = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
    counts = np.diff(np.r_[starts, len(group)])
    # A direction inside W: from the target's centre to the group's vertex mean.
    ref = np.add.reduceat(apex, starts, axis=0) / counts[:, None] - centre
    g = apex[:, None, :] - kv[None, :, :]  # (P, m, 2) generators of W
    r = ref[group]
    phi = np.arctan2(_cross(r[:, None, :], g), np.einsum("pk,pmk->pm", r, g))
    zero = np.hypot(g[..., 0], g[..., 1]) <= tol  # an apex on a vertex of K: no direction
    lo = np.where(zero, np.inf, phi)
    hi = np.where(zero, -np.inf, phi)
    flat_lo, flat_hi = lo.argmin(axis=1), hi.argmax(axis=1)
    rows = np.arange(len(apex))
    p_lo, p_hi = lo[rows, flat_lo], hi[rows, flat_hi]
    g_lo = np.minimum.reduceat(p_lo, starts)
    g_hi = np.maximum.reduceat(p_hi, starts)
    # The apex (and hull vertex) that attains each group's extreme: the first one in the group.
    first_lo = _first_per_group(np.flatnonzero(p_lo == g_lo[group]), group, n_groups)
    first_hi = _first_per_group(np.flatnonzero(p_hi == g_hi[group]), group, n_groups)
    span = g_hi - g_lo
    inside = (span > math.pi + 1e-9) | (np.hypot(ref[:, 0], ref[:, 1]) <= tol)
    base = np.arctan2(ref[:, 1], ref[:, 0])
    t = np.linspace(0.0, 1.0, _CONE_DIRECTIONS)
    ang = base[:, None] + g_lo[:, None] + np.where(inside, 0.0, span)[:, None] * t[None, :]
    u = np.stack([np.cos(ang), np.sin(ang)], axis=-1)  # (G, D, 2)
    for col, pick, which in ((0, first_lo, flat_lo), (-1, first_hi, flat_hi)):
        gen = g[pick, which[pick]]
        n = np.hypot(gen[:, 0], gen[:, 1])
        ok = n > tol
        u[ok, col] = gen[ok] / n[ok, None]
    far = apex[:, None, :] + _reach(env) * u[group]
    pts = np.concatenate([apex[:, None, :], far], axis=1).reshape(-1, 2)
    idx = np.repeat(group, _CONE_DIRECTIONS + 1)
    shadows = shapely.convex_hull(shapely.multipoints(pts, indices=idx))
    if inside.any():
        x0, y0, x1, y1 = env.bounds
        pad = env.scale
        shadows[inside] = box(x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    return shadows


def _first_per_group(rows: np.ndarray, group: np.ndarray, n_groups: int) -> np.ndarray:
    """For each group, the first of ``rows`` (sorted row indices) that belongs to it."""
    _, first = np.unique(group[rows], return_index=True)
    out = rows[first]
    assert len(out) == n_groups
    return out


def edge_shadows(env: Environment, edges: np.ndarray, hull: Polygon) -> np.ndarray:
    """The shadows of ``edges`` with respect to the convex ``hull``, as convex polygons.

    Parameters
    ----------
    env
        The environment (for its size and tolerance).
    edges
        ``(N, 2, 2)`` segments [m].
    hull
        The convex target ``K`` (world frame).

    Returns
    -------
    ndarray of Polygon, shape (N,)
        ``e (+) cone(e - K)`` truncated outside the room; within the room it equals the exact
        shadow ``{p : conv({p} u K) meets [a, b]}``.
    """
    n = len(edges)
    return _group_shadows(env, edges.reshape(2 * n, 2), np.repeat(np.arange(n), 2), n, hull)


def _convex_obstacle_shadows(env: Environment, obstacles: np.ndarray, hull: Polygon) -> np.ndarray:
    """Shadows of whole convex obstacles, each including the obstacle itself.

    For a convex obstacle ``B`` the union of its edges' shadows and ``B`` is
    ``{p : conv({p} u K) meets B} = B (+) cone(B - K)``: one polygon.
    """
    if len(obstacles) == 0:
        return np.empty(0, dtype=object)
    rings = shapely.get_exterior_ring(obstacles)
    coords, which = shapely.get_coordinates(rings, return_index=True)
    # Drop each ring's closing vertex (it repeats the first).
    last = np.r_[which[1:] != which[:-1], True]
    return _group_shadows(env, coords[~last], which[~last], len(obstacles), hull)


def _casting_edges(env: Environment, be: BlockingEdges, hull: Polygon) -> np.ndarray:
    """Which blocking edges can cast a shadow into the room (a boolean mask)."""
    kv = _hull_vertices(hull)
    tol = env.tolerance
    right, left = _facing(be.edges, kv, tol)
    keep = right.copy()  # back-facing edges are hidden behind a front-facing one
    room = be.owner < 0
    if room.any():
        # With the target wholly inside a room edge's line, its shadow lies beyond that line;
        # it only matters if part of the room does too (a non-convex room).
        bv = _hull_vertices(env.boundary)
        beyond, _ = _facing(be.edges[room][:, ::-1, :], bv, tol)
        keep[room] &= left[room] | beyond
    return keep


def shadow_union(env: Environment, hull: Polygon) -> BaseGeometry:
    """The closed set of placements from which ``hull`` is not completely visible.

    The union of the obstacles and the shadows of every blocking edge, clipped to a box around
    the room [m]. Obstacles are processed nearest first, in batches that double in size; an
    obstacle or edge already covered by the union so far is skipped (its shadow is contained
    in the union's, see the module notes). A convex obstacle casts one shadow polygon.
    """
    be, convex = _cached(env)
    keep = _casting_edges(env, be, hull)
    x0, y0, x1, y1 = env.bounds
    pad = 0.01 * env.scale
    clip = box(x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    parts: list[BaseGeometry] = []
    room = (be.owner < 0) & keep
    if room.any():
        parts.extend(edge_shadows(env, be.edges[room], hull))
    obstacles = np.asarray(env.obstacles, dtype=object)
    bad: BaseGeometry = Polygon()
    order: np.ndarray = np.zeros(0, dtype=int)
    if len(obstacles):
        order = np.argsort(shapely.distance(obstacles, hull), kind="stable")
    start, size = 0, _FIRST_BATCH
    while True:
        batch = order[start : start + size]
        start += size
        size *= 2
        if len(batch) and not bad.is_empty:
            shapely.prepare(bad)
            batch = batch[~shapely.covers(bad, obstacles[batch])]
        if len(batch):
            parts.extend(_convex_obstacle_shadows(env, obstacles[batch[convex[batch]]], hull))
            rest = batch[~convex[batch]]
            edges = be.edges[keep & np.isin(be.owner, rest)]
            if len(edges) and not bad.is_empty:
                edges = edges[~shapely.covers(bad, shapely.linestrings(edges))]
            parts.extend(obstacles[rest])
            parts.extend(edge_shadows(env, edges, hull))
        if parts:
            bad = shapely.intersection(shapely.union_all([bad, *parts]), clip)
            parts = []
        if start >= len(order):
            return bad


def _blocking_and_convex(env: Environment) -> tuple[BlockingEdges, np.ndarray]:
    obstacles = np.asarray(env.obstacles, dtype=object)
    if len(obstacles):
        hull_area = shapely.area(shapely.convex_hull(obstacles))
        holes = shapely.get_num_interior_rings(obstacles)
        convex = (holes == 0) & (hull_area - shapely.area(obstacles) <= 1e-12 * hull_area)
    else:
        convex = np.zeros(0, dtype=bool)
    return blocking_edges(env), convex


def _cached(env: Environment) -> tuple[BlockingEdges, np.ndarray]:
    """Per-environment data that does not depend on the target: the blocking edges and which
    obstacles are convex (kept on the immutable environment)."""
    return env.derived("shadows.blocking", _blocking_and_convex)


def inner_tangents(env: Environment, hull: Polygon) -> np.ndarray:
    """The local inner tangents between ``hull`` and the obstacles and reflex room corners.

    A tangent from a vertex ``k`` of the hull to a vertex ``v`` of an obstacle (or a reflex
    corner of the room) is *inner* when the hull lies on one side of the line ``kv`` and the
    blocking material around ``v`` on the other (paper 3.1.1, step 1). Tangents whose segment
    ``kv`` is itself blocked are left out: they bound no shadow of the region's cell.

    Returns
    -------
    ndarray, shape (T, 2, 2)
        Segments from the hull's tangent vertex to the obstacle vertex [m].
    """
    be = _cached(env)[0]
    kv = _hull_vertices(hull)
    centre = np.asarray(hull.centroid.coords[0], dtype=float)
    tol = env.tolerance
    out: list[np.ndarray] = []
    # Vertex v = end of edge i = start of the next edge of the same ring.
    a, v = be.edges[:, 0], be.edges[:, 1]
    nxt = _next_vertex(be)
    convex = _cross(v - a, nxt - v) > tol * np.hypot(*(v - a).T)  # blocked wedge narrower than pi
    if not convex.any():
        return np.zeros((0, 2, 2))
    a, v, nxt = a[convex], v[convex], nxt[convex]
    idx, inside = _tangent_vertices(v, kv, centre, tol)
    for col in (0, 1):
        k = kv[idx[:, col]]
        d = v - k
        s_c = _cross(d, centre - k)
        s_a = _cross(d, a - k)
        s_n = _cross(d, nxt - k)
        lim = tol * np.hypot(d[:, 0], d[:, 1])
        inner = ~inside & (s_a * np.sign(s_c) <= lim) & (s_n * np.sign(s_c) <= lim)
        out.append(np.stack([k[inner], v[inner]], axis=1))
    segs = np.concatenate(out) if out else np.zeros((0, 2, 2))
    if len(segs) == 0:
        return segs
    # Drop tangents whose own segment crosses an obstacle or leaves the room.
    step = 1e-9 * (segs[:, 1] - segs[:, 0])
    shrunk = np.stack([segs[:, 0] + step, segs[:, 1] - step], axis=1)
    lines = shapely.linestrings(shrunk)
    clear = shapely.covers(env.boundary, lines)
    if env.obstacles:
        clear &= ~shapely.relate_pattern(lines, env.obstacle_union, "T********")
    return segs[clear]


def _next_vertex(be: BlockingEdges) -> np.ndarray:
    """For each edge ``a -> b``, the far end of the edge that follows it around its ring."""
    nxt = np.empty((len(be.edges), 2))
    bounds = np.flatnonzero(np.diff(be.ring)) + 1
    for s, t in zip(np.r_[0, bounds], np.r_[bounds, len(be.edges)], strict=True):
        nxt[s:t] = np.roll(be.edges[s:t, 1], -1, axis=0)
    return nxt


def visibility_rays(env: Environment, tangents: np.ndarray) -> np.ndarray:
    """Each tangent extended past its obstacle vertex to the first edge it meets (3.1.1 step 2).

    Parameters
    ----------
    tangents
        ``(T, 2, 2)`` segments from a hull vertex to an obstacle vertex [m].

    Returns
    -------
    ndarray, shape (T, 2, 2)
        Segments from the obstacle vertex to the first point of an edge beyond it [m]; of zero
        length when the ray leaves the room at once (a vertex on the wall).
    """
    if len(tangents) == 0:
        return np.zeros((0, 2, 2))
    v = tangents[:, 1]
    d = v - tangents[:, 0]
    d = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    reach = _reach(env)
    start = v + d * (1e-9 * env.scale)
    rays = np.stack([start, v + d * reach], axis=1)
    edges = env.edges
    tree = shapely.STRtree(shapely.linestrings(edges))
    ray_idx, edge_idx = tree.query(shapely.linestrings(rays), predicate="intersects")
    best = np.full(len(rays), reach)
    if len(ray_idx):
        p = start[ray_idx]
        r = d[ray_idx] * reach
        q = edges[edge_idx, 0]
        s = edges[edge_idx, 1] - q
        den = _cross(r, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = _cross(q - p, s) / den
        # A ray running along an edge touches it at the edge's nearer end.
        par = np.abs(den) <= 1e-15 * np.hypot(*r.T) * np.hypot(*s.T)
        t_par = np.minimum(
            np.einsum("nk,nk->n", q - p, r), np.einsum("nk,nk->n", q + s - p, r)
        ) / np.einsum("nk,nk->n", r, r)
        t = np.where(par, np.maximum(t_par, 0.0), t)
        t = np.clip(np.nan_to_num(t, nan=1.0), 0.0, 1.0) * reach
        np.minimum.at(best, ray_idx, t)
    # A ray from a vertex on the wall that points out of the room has no length inside it.
    outside = ~shapely.covers(env.boundary, shapely.points(v + d * (1e-6 * env.scale)))
    best[outside] = 0.0
    return np.stack([v, start + d * best[:, None]], axis=1)

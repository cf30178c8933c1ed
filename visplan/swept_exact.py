"""Exact partial visibility of a target translating through a goal (paper 3.2.2-3.2.3, problem 4).

The region is ``P(G) = {p : for every g in G, p sees part of A + g}`` outside the swept area
``A (+) G``, for a target ``A`` at a fixed orientation (body frame, reference point at the
origin) whose reference point may be anywhere in the goal polygon ``G``. Its complement in free
space is the union of the paper's swept shadows, bounded by obstacle edges, straight lines and
the conics traced by free shadow vertices.

**Membership of one placement.** ``p`` sees part of ``A + g`` iff ``A + g`` meets ``p``'s
visibility polygon ``V(p)``, i.e. iff ``g`` lies in ``W(p) = V(p) (+) (-A)``. So ``p`` is in
``P(G)`` iff ``G`` lies inside ``W(p)`` (:func:`hidden_placements` returns ``G - W(p)``).

**Where membership can change.** As ``p`` moves, ``G`` starts to leave ``W(p)`` when a vertex of
one touches an edge of the other. ``W(p)``'s edges that move with ``p`` are the windows of
``V(p)`` (segments from ``p`` through a pass-through vertex ``w``, tangent to the obstacle at
``w``) shifted by ``-a_i`` for a target vertex ``a_i`` that is a silhouette vertex of ``A`` along
them. Unless the target touches an obstacle somewhere in the goal, the contacts are:

* a goal vertex ``g_v`` on a shifted window: ``p`` on the ray from ``w`` away from
  ``g_v + a_i`` (the paper's moving visibility ray at a goal vertex);
* the crossing of two shifted windows (through ``w1`` with ``a_i`` and ``w2`` with ``a_j``) on a
  goal edge ``g(t) = g0 + t (g1 - g0)``: ``p`` is the free shadow vertex where the rays from
  ``a_i + g(t)`` through ``w1`` and from ``a_j + g(t)`` through ``w2`` meet. Both rays pivot
  about fixed points with directions linear in ``t``, so ``p(t)`` traces a conic through
  ``w1`` and ``w2`` (Steiner's construction; the paper's "point conics", 3.2.2).

These rays and conic arcs, cut to the t-ranges where both rays are tangent at both ends and
``p`` lies beyond both pivots, cut the frame ``F`` (free space minus the swept area, inside the
stationary partial visibility regions of the target at the goal's vertices and edge midpoints,
which contain ``P(G)``) into faces; each face is labelled by the exact test at one deep point
(:mod:`visplan.curve_arrangement`). The conic arcs are approximated from inside: the returned
polygon lies in ``P(G)`` and misses only points within ``2 * tolerance`` of a candidate conic
arc. The arcs on the boundary are returned with their
conic coefficients.

Complexity: ``O(k m^2 n^2)`` candidate arcs before pruning, for a goal of ``k`` edges, a target of
``m`` vertices and ``n`` pass-through vertices (the paper's sweep is ``O(k m n^3 (n + m))``); the
labelling is one Minkowski sum per face.

Units: metres, world frame; the target in its body frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from visplan.curve_arrangement import Arrangement, boundary_on, inner_region, label_faces
from visplan.environment import Environment, as_environment
from visplan.errors import SceneError
from visplan.geometry import (
    CHORD_TOLERANCE,
    Region,
    as_polygon,
    as_region,
    chord_tolerance,
    exterior_vertices,
    polygons_of,
)
from visplan.minkowski import minkowski_sum
from visplan.partial_visibility import partial_visibility
from visplan.point_visibility import pass_through_vertices, visibility_polygon

__all__ = [
    "ConicArc",
    "ExactSweptPartial",
    "hidden_placements",
    "sees_throughout",
    "swept_partial_visibility",
    "swept_partial_visibility_details",
]

#: Default arc tolerance as a fraction of the scene size (its bounding-box diagonal).
DEFAULT_TOLERANCE = CHORD_TOLERANCE


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


@dataclass(frozen=True)
class ConicArc:
    """A free shadow vertex's path: a conic arc through two obstacle corners (paper 3.2.2).

    ``p(t)`` is where the ray from ``a_i + g(t)`` through ``w1`` meets the ray from
    ``a_j + g(t)`` through ``w2``, for ``g(t) = g0 + t (g1 - g0)`` and ``t0 <= t <= t1``.

    Attributes
    ----------
    coefficients : tuple of 6 floats
        ``(A, B, C, D, E, F)`` of ``A x^2 + B x y + C y^2 + D x + E y + F = 0`` (world frame, m).
    pivots : ndarray, shape (2, 2)
        ``w1, w2``: the obstacle corners the two rays graze [m].
    body_vertices : ndarray, shape (2, 2)
        ``a_i, a_j``: the target vertices the rays start from, body frame [m].
    goal_edge : ndarray, shape (2, 2)
        ``g0, g1``: the goal edge the reference point moves along [m].
    t0, t1 : float
        The parameter range of the arc.
    """

    coefficients: tuple[float, float, float, float, float, float]
    pivots: np.ndarray
    body_vertices: np.ndarray
    goal_edge: np.ndarray
    t0: float
    t1: float

    def point(self, t: float | np.ndarray) -> np.ndarray:
        """``p(t)`` [m], shape (2,) or (len(t), 2)."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        w1, w2 = self.pivots
        e = self.goal_edge[1] - self.goal_edge[0]
        c1 = w1 - self.body_vertices[0] - self.goal_edge[0]
        c2 = w2 - self.body_vertices[1] - self.goal_edge[0]
        d1 = c1[None, :] - tt[:, None] * e[None, :]
        d2 = c2[None, :] - tt[:, None] * e[None, :]
        lam = _cross(w2 - w1, d2) / _cross(d1, d2)
        out = w1[None, :] + lam[:, None] * d1
        return out[0] if np.ndim(t) == 0 else out

    def polyline(self, tolerance: float) -> np.ndarray:
        """Vertices on the arc whose chords stay within ``tolerance`` of it [m], shape (K, 2)."""
        return self.samples(tolerance)[1]

    def samples(self, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
        """The parameters and points of :meth:`polyline`, shapes (K,) and (K, 2)."""
        return _adaptive(self.point, self.t0, self.t1, tolerance)

    def between(self, t0: float, t1: float) -> ConicArc:
        """The same conic over the parameter range ``[t0, t1]``."""
        return ConicArc(self.coefficients, self.pivots, self.body_vertices, self.goal_edge, t0, t1)

    def residual(self, points: np.ndarray) -> np.ndarray:
        """The conic's equation evaluated at ``points`` (zero on the curve) [m^2 scale]."""
        a, b, c, d, e, f = self.coefficients
        x, y = points[..., 0], points[..., 1]
        return np.asarray(a * x * x + b * x * y + c * y * y + d * x + e * y + f)


@dataclass(frozen=True)
class ExactSweptPartial:
    """The exact partial visibility region over a goal and how it was built (paper 3.2.2-3.2.3).

    Attributes
    ----------
    region : Polygon or MultiPolygon
        Conservative: inside the exact region, within ``2 * tolerance`` of it near conic arcs [m].
    merged : Polygon or MultiPolygon
        The inside faces merged before the band along conic arcs is cut away; equal to the exact
        region up to the lenses between arcs and their chords (not conservative) [m].
    tolerance : float
        The chord tolerance of the conic arcs [m].
    arcs : tuple of ConicArc
        The conic arcs that bound the region (its exact curved boundary).
    frame : Polygon or MultiPolygon
        The outer region that was cut into faces [m].
    swept : Polygon or MultiPolygon
        The swept area ``A (+) G`` [m].
    band : Polygon or MultiPolygon
        What was cut from ``merged`` along conic boundary arcs: within ``tolerance`` of them [m].
    candidates : tuple of ConicArc
        Every candidate conic arc that meets the frame (the arrangement's curves).
    n_faces, n_candidate_arcs, n_rays : int
        Size of the arrangement: faces, candidate conic arcs and rays that met the frame.
    """

    region: Region
    merged: Region
    tolerance: float
    arcs: tuple[ConicArc, ...] = ()
    frame: Region = field(default_factory=Polygon)
    swept: Region = field(default_factory=Polygon)
    band: Region = field(default_factory=Polygon)
    candidates: tuple[ConicArc, ...] = ()
    n_faces: int = 0
    n_candidate_arcs: int = 0
    n_rays: int = 0


# -- input -----------------------------------------------------------------------------------


def _inputs(env: Any, body: Any, goal: Any) -> tuple[Environment, Polygon, Polygon, Region]:
    env = as_environment(env)
    a = as_polygon(body, "target")
    g = as_polygon(goal, "goal")
    swept = minkowski_sum(a, g)
    env.validate_swept(swept)
    return env, a, g, swept


# -- the exact test --------------------------------------------------------------------------


def _hidden(env: Environment, a: Polygon, g: Polygon, p: np.ndarray) -> Region:
    # Only the part of V(p) inside the swept area's box can meet A + g for g in G; a star-shaped
    # polygon cut by a convex box falls into simple pieces, each summed on its own.
    x0, y0, x1, y1 = minkowski_sum(a, g).bounds
    pad = 1e-6 * env.scale
    seen = visibility_polygon(env, p).intersection(box(x0 - pad, y0 - pad, x1 + pad, y1 + pad))
    flipped = affinity.scale(a, -1.0, -1.0, origin=(0, 0))
    reach = [minkowski_sum(part, flipped) for part in polygons_of(seen)]
    if not reach:
        return g
    return _difference(g, shapely.union_all(reach), env.scale)


def _difference(g: Polygon, w: BaseGeometry, scale: float) -> Region:
    """``g - w``, checked: GEOS's overlay has returned all of ``g`` (and an empty ``g & w``)
    for a ``w`` that covers ``g`` but for a sliver hole near ``g``'s corner. So each part of
    the answer is checked with a point-in-polygon test (no overlay) at one inner point; when a
    part's point is covered by ``w`` the overlay failed, and ``w`` is snapped to a fine grid,
    then stripped of its sliver holes, and the difference taken again. If no try passes, the
    largest answer is kept (the placement is labelled outside: conservative)."""
    tries = [w, shapely.set_precision(w, 1e-10 * scale)]
    tries.append(
        shapely.union_all(
            [shapely.difference(Polygon(p.exterior), _big_holes(p, scale)) for p in polygons_of(w)]
        )
    )
    answers = []
    for cand in tries:
        d = as_region(g.difference(cand))
        inner = [part.representative_point() for part in polygons_of(d)]
        if not any(cand.covers(pt) and cand.boundary.distance(pt) > 1e-9 * scale for pt in inner):
            return d
        answers.append(d)
    return max(answers, key=lambda r: r.area)


def _big_holes(p: Polygon, scale: float) -> BaseGeometry:
    holes = [Polygon(h) for h in p.interiors]
    return shapely.union_all([h for h in holes if h.area > 1e-12 * scale * scale])


def _sees_throughout(env: Environment, a: Polygon, g: Polygon, p: np.ndarray) -> bool:
    hidden = _hidden(env, a, g, p)
    # Rounding in V(p) leaves slivers about 1e-8 m wide along edges that truly touch.
    return bool(hidden.is_empty or hidden.buffer(-1e-7 * env.scale).is_empty)


def hidden_placements(env: Environment, body: Any, goal: Any, p: Any) -> Region:
    """The placements of the reference point in the goal from which ``p`` sees none of the target.

    Parameters
    ----------
    env
        The environment.
    body
        The target in its body frame, reference point at the origin [m].
    goal
        The world region of the reference point [m].
    p
        The sensor placement ``(x, y)`` [m], in free space outside the swept area.

    Returns
    -------
    Polygon or MultiPolygon
        ``G - (V(p) (+) (-A))`` [m]; empty iff ``p`` sees part of the target everywhere in ``G``.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]],
    ...                           [[[2.5, 1.5], [3.0, 1.5], [3.0, 2.5], [2.5, 2.5]]])
    >>> body = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    >>> goal = [[4.5, 1.0], [5.0, 1.0], [5.0, 3.0], [4.5, 3.0]]
    >>> round(hidden_placements(env, body, goal, (1.0, 2.0)).area, 3)   # behind the box
    1.0
    >>> hidden_placements(env, body, goal, (5.7, 2.0)).is_empty
    True
    """
    env, a, g, _ = _inputs(env, body, goal)
    pv = _placement(env, p)
    return _hidden(env, a, g, pv)


def _placement(env: Environment, p: Any) -> np.ndarray:
    try:
        pv = np.asarray([float(v) for v in p], dtype=float)
    except (TypeError, ValueError):
        pv = np.zeros(0)
    if pv.shape != (2,) or not np.isfinite(pv).all() or not env.is_free(*pv):
        raise SceneError(f"p: expected a placement (x, y) in free space, got {p!r:.60}")
    return pv


def sees_throughout(env: Environment, body: Any, goal: Any, p: Any) -> bool:
    """Whether ``p`` sees part of the target wherever its reference point is in the goal.

    The exact per-placement test behind :func:`swept_partial_visibility` (see the module
    docstring); ``False`` inside the swept area. ``p`` must lie in free space (SceneError).
    """
    env, a, g, swept = _inputs(env, body, goal)
    pv = _placement(env, p)
    if swept.covers(Point(pv)):
        return False
    return _sees_throughout(env, a, g, pv)


# -- candidate curves ------------------------------------------------------------------------


def _frame(env: Environment, a: Polygon, g: Polygon, swept: Region) -> Region:
    """Free space minus the swept area, inside the stationary regions at sampled placements."""
    ring = exterior_vertices(g)
    samples = np.vstack([ring, 0.5 * (ring + np.roll(ring, -1, axis=0))])
    out: BaseGeometry = env.free_space
    for s in samples:
        out = out.intersection(partial_visibility(env, affinity.translate(a, s[0], s[1])))
        if out.is_empty:
            break
    return as_region(out.difference(swept))


def _tangent(d: np.ndarray, q0: np.ndarray, q1: np.ndarray, scale: float) -> np.ndarray:
    """Whether lines along ``d`` through a vertex leave both neighbours (offsets ``q0``, ``q1``)
    on one closed side: the line is tangent there."""
    s0, s1 = _cross(d, q0), _cross(d, q1)
    tol = 1e-12 * scale * scale
    return (s0 * s1 >= -tol * tol) | (np.abs(s0) <= tol) | (np.abs(s1) <= tol)


def _rays(
    env: Environment, a: Polygon, g: Polygon, pv: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> list[np.ndarray]:
    """Rays from pass-through vertices ``w`` away from ``g_v + a_i`` (goal and target vertices)."""
    w, wp, wn = pv
    av = exterior_vertices(a)
    ap, an = np.roll(av, 1, axis=0), np.roll(av, -1, axis=0)
    reach = 2.0 * env.scale
    out = []
    for gv in exterior_vertices(g):
        src = av + gv  # (m, 2)
        d = w[None, :, :] - src[:, None, :]  # (m, V, 2)
        ok = _tangent(d, (wp - w)[None], (wn - w)[None], env.scale)
        ok &= _tangent(d, (ap - av)[:, None], (an - av)[:, None], env.scale)
        norm = np.hypot(d[..., 0], d[..., 1])
        ok &= norm > 0.0
        for i, j in zip(*np.nonzero(ok), strict=True):
            out.append(np.array([w[j], w[j] + d[i, j] / norm[i, j] * reach]))
    return out


def _roots_linear(c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        r = -c0 / c1
    return np.where(np.abs(c1) > 1e-300, r, np.nan)


def _roots_quadratic(q0: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Real roots of ``q0 + q1 t + q2 t^2`` (nan where none), shape (P, 2)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = q1 * q1 - 4.0 * q2 * q0
        sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        # The numerically stable pair of roots.
        qq = -0.5 * (q1 + np.copysign(sq, q1))
        r1 = qq / q2
        r2 = q0 / qq
    big = np.abs(q2) > 1e-14 * (np.abs(q1) + np.abs(q0) + 1e-300)
    lin = _roots_linear(q0, q1)
    r1 = np.where(big, r1, lin)
    r2 = np.where(big, r2, np.nan)
    return np.column_stack([r1, r2])


@dataclass(frozen=True)
class _Generators:
    """Moving tangent rays for one goal edge: from ``a_i + g(t)`` through ``w``."""

    w: np.ndarray  # (N, 2)
    wq: np.ndarray  # (N, 2, 2) offsets of w's neighbours
    aq: np.ndarray  # (N, 2, 2) offsets of a_i's neighbours
    a: np.ndarray  # (N, 2) body-frame vertex
    i: np.ndarray  # (N,) target vertex index
    c: np.ndarray  # (N, 2): direction at t is c - t e


def _generators(
    a: Polygon,
    g0: np.ndarray,
    e: np.ndarray,
    pv: tuple[np.ndarray, np.ndarray, np.ndarray],
    scale: float,
) -> _Generators:
    w, wp, wn = pv
    av = exterior_vertices(a)
    ap, an = np.roll(av, 1, axis=0), np.roll(av, -1, axis=0)
    m, n = len(av), len(w)
    grid_i, grid_j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    ii, jj = grid_i.ravel(), grid_j.ravel()
    c = w[jj] - av[ii] - g0
    wq = np.stack([wp[jj] - w[jj], wn[jj] - w[jj]], axis=1)
    aq = np.stack([ap[ii] - av[ii], an[ii] - av[ii]], axis=1)
    gens = _Generators(w[jj], wq, aq, av[ii], ii, c)
    # Keep the generators that are tangent at both ends for some t in [0, 1].
    lin = [_cross(c, q) for q in (wq[:, 0], wq[:, 1], aq[:, 0], aq[:, 1])]
    slope = [-_cross(e[None, :], q) for q in (wq[:, 0], wq[:, 1], aq[:, 0], aq[:, 1])]
    roots = np.column_stack([_roots_linear(c0, c1) for c0, c1 in zip(lin, slope, strict=True)])
    ts = _breaks(roots)
    mids = 0.5 * (ts[:, 1:] + ts[:, :-1])
    ok = _gen_ok(gens, mids, e, scale).any(axis=1)
    return _Generators(*(getattr(gens, f)[ok] for f in ("w", "wq", "aq", "a", "i", "c")))


def _breaks(roots: np.ndarray) -> np.ndarray:
    """Sorted breakpoints in [0, 1] per row, with 0 and 1 (nan roots become 1)."""
    r = np.where(np.isfinite(roots) & (roots > 0.0) & (roots < 1.0), roots, 1.0)
    r = np.column_stack([np.zeros(len(r)), r, np.ones(len(r))])
    return np.sort(r, axis=1)


def _gen_ok(gens: _Generators, t: np.ndarray, e: np.ndarray, scale: float) -> np.ndarray:
    d = gens.c[:, None, :] - t[..., None] * e
    ok = _tangent(d, gens.wq[:, None, 0], gens.wq[:, None, 1], scale)
    return ok & _tangent(d, gens.aq[:, None, 0], gens.aq[:, None, 1], scale)


def _conics(
    env: Environment, a: Polygon, g: Polygon, pv: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> list[ConicArc]:
    """Candidate conic arcs: pairs of moving tangent rays along each goal edge."""
    x0, y0, x1, y1 = env.bounds
    pad = 1e-6 * env.scale
    box = (x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    ring = exterior_vertices(g)
    arcs: list[ConicArc] = []
    for k in range(len(ring)):
        g0, g1 = ring[k], ring[(k + 1) % len(ring)]
        e = g1 - g0
        gen = _generators(a, g0, e, pv, env.scale)
        n = len(gen.w)
        if n < 2:
            continue
        p1, p2 = np.triu_indices(n, k=1)
        keep = (gen.i[p1] != gen.i[p2]) & (np.hypot(*(gen.w[p1] - gen.w[p2]).T) > 0.0)
        p1, p2 = p1[keep], p2[keep]
        if len(p1) == 0:
            continue
        arcs.extend(_pair_arcs(gen, p1, p2, g0, e, box, env.scale))
    return arcs


def _pair_arcs(
    gen: _Generators,
    p1: np.ndarray,
    p2: np.ndarray,
    g0: np.ndarray,
    e: np.ndarray,
    box: tuple[float, float, float, float],
    scale: float,
) -> list[ConicArc]:
    w1, w2, c1, c2 = gen.w[p1], gen.w[p2], gen.c[p1], gen.c[p2]
    r = w2 - w1
    ee = e[None, :]
    # Linear in t: den = cross(d1, d2); n1 = cross(r, d2) (lambda1 = n1 / den); n2 = cross(r, d1).
    den0, den1 = _cross(c1, c2), -_cross(c1 - c2, ee)
    n10, n11 = _cross(r, c2), -_cross(r, ee)
    n20, n21 = _cross(r, c1), -_cross(r, ee)
    roots = [_roots_linear(den0, den1)[:, None], _roots_linear(n10, n11)[:, None]]
    roots.append(_roots_linear(n20, n21)[:, None])
    for q, cc in ((gen.wq[p1], c1), (gen.aq[p1], c1), (gen.wq[p2], c2), (gen.aq[p2], c2)):
        for s in (0, 1):
            roots.append(_roots_linear(_cross(cc, q[:, s]), -_cross(ee, q[:, s]))[:, None])
    # Where p(t) crosses the lines of the box: (w - X) den + n1 d1 = 0, a quadratic in t.
    for axis, bounds in ((0, (box[0], box[2])), (1, (box[1], box[3]))):
        for X in bounds:
            q0 = (w1[:, axis] - X) * den0 + n10 * c1[:, axis]
            q1 = (w1[:, axis] - X) * den1 + n11 * c1[:, axis] - n10 * e[axis]
            q2 = -n11 * e[axis]
            roots.append(_roots_quadratic(q0, q1, q2))
    ts = _breaks(np.concatenate(roots, axis=1))
    mids = 0.5 * (ts[:, 1:] + ts[:, :-1])
    den = den0[:, None] + den1[:, None] * mids
    lam1 = (n10[:, None] + n11[:, None] * mids) / np.where(den != 0, den, np.nan)
    lam2 = (n20[:, None] + n21[:, None] * mids) / np.where(den != 0, den, np.nan)
    pts = w1[:, None, :] + lam1[..., None] * (c1[:, None, :] - mids[..., None] * e)
    sub1 = _Generators(*(getattr(gen, f)[p1] for f in ("w", "wq", "aq", "a", "i", "c")))
    sub2 = _Generators(*(getattr(gen, f)[p2] for f in ("w", "wq", "aq", "a", "i", "c")))
    ok = (lam1 > 0) & (lam2 > 0) & np.isfinite(lam1) & np.isfinite(lam2)
    ok &= (ts[:, 1:] - ts[:, :-1]) > 1e-12
    ok &= (pts[..., 0] > box[0]) & (pts[..., 0] < box[2])
    ok &= (pts[..., 1] > box[1]) & (pts[..., 1] < box[3])
    ok &= _gen_ok(sub1, mids, e, scale) & _gen_ok(sub2, mids, e, scale)
    out = []
    goal_edge = np.array([g0, g0 + e])
    for row, col in zip(*np.nonzero(ok), strict=True):
        coeffs = _coefficients(w1[row], c1[row], w2[row], c2[row], e)
        out.append(
            ConicArc(
                coeffs,
                np.array([w1[row], w2[row]]),
                np.array([gen.a[p1[row]], gen.a[p2[row]]]),
                goal_edge,
                float(ts[row, col]),
                float(ts[row, col + 1]),
            )
        )
    return out


def _linear_form(c: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``cross(c, p - w)`` as ``(kx, ky, k0)``: ``kx x + ky y + k0``."""
    return np.array([-c[1], c[0], -(c[0] * w[1] - c[1] * w[0])])


def _product(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.array(
        [
            u[0] * v[0],
            u[0] * v[1] + u[1] * v[0],
            u[1] * v[1],
            u[0] * v[2] + u[2] * v[0],
            u[1] * v[2] + u[2] * v[1],
            u[2] * v[2],
        ]
    )


def _coefficients(
    w1: np.ndarray, c1: np.ndarray, w2: np.ndarray, c2: np.ndarray, e: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """Eliminate t from ``cross(c1 - t e, p - w1) = 0`` and ``cross(c2 - t e, p - w2) = 0``."""
    alpha1, beta1 = _linear_form(c1, w1), _linear_form(e, w1)
    alpha2, beta2 = _linear_form(c2, w2), _linear_form(e, w2)
    # alpha1 - t beta1 = 0 and alpha2 - t beta2 = 0  =>  alpha1 beta2 - alpha2 beta1 = 0.
    q = _product(alpha1, beta2) - _product(alpha2, beta1)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]), float(q[4]), float(q[5]))


def _segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    ll = np.maximum((ab * ab).sum(axis=-1), 1e-300)
    s = np.clip(((q - a) * ab).sum(axis=-1) / ll, 0.0, 1.0)
    near = a + s[..., None] * ab
    return np.hypot(*(q - near).T)


def _adaptive(
    f: Any, t0: float, t1: float, tol: float, max_points: int = 20000
) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``f`` on ``[t0, t1]`` until every chord is within ``tol / 2`` of three interior
    points of its sub-arc (a conic arc without inflection: the chord error is largest inside)."""
    ts = np.linspace(t0, t1, 9)
    for _ in range(40):
        pts = f(ts)
        lo, hi = ts[:-1], ts[1:]
        worst = np.zeros(len(lo))
        for frac in (0.25, 0.5, 0.75):
            q = f(lo + frac * (hi - lo))
            worst = np.maximum(worst, _segment_distance(q, pts[:-1], pts[1:]))
        bad = worst > 0.5 * tol
        if not bad.any() or len(ts) > max_points:
            return ts, pts
        ts = np.sort(np.concatenate([ts, 0.5 * (lo[bad] + hi[bad])]))
    return ts, f(ts)


# -- the region ------------------------------------------------------------------------------


def swept_partial_visibility_details(
    env: Environment, body: Any, goal: Any, *, tolerance: float | None = None
) -> ExactSweptPartial:
    """The exact partial visibility region over a goal, with its conic arcs (paper 3.2.2-3.2.3).

    Parameters
    ----------
    env
        The environment.
    body
        The target in its body frame, reference point at the origin [m], fixed orientation.
    goal
        The world region that the reference point may occupy [m]: a simple polygon.
    tolerance
        How far the polygonal approximation may stay inside a conic arc [m]; default
        ``1e-4`` of the scene size.

    Returns
    -------
    ExactSweptPartial

    Raises
    ------
    SceneError
        A malformed target, goal or tolerance, or a target whose sweep through the goal leaves
        the room or overlaps an obstacle.
    """
    env, a, g, swept = _inputs(env, body, goal)
    tol = chord_tolerance(tolerance, env.scale)
    frame = _frame(env, a, g, swept)
    if frame.is_empty:
        return ExactSweptPartial(Polygon(), Polygon(), tol, (), frame, swept, Polygon())
    pv = pass_through_vertices(env)
    rays = _rays(env, a, g, pv)
    conics = _conics(env, a, g, pv)
    polylines, kept = _meeting(conics, frame, tol)
    arr = Arrangement.build(frame, rays, polylines, tol)
    labels = label_faces(arr, lambda p: _sees_throughout(env, a, g, p), tol, env.scale)
    region, merged, band = inner_region(arr, labels, tol)
    on_boundary = tuple(
        piece
        for arc, line in zip(kept, polylines, strict=True)
        if boundary_on(line, merged, env.scale)
        for piece in _boundary_pieces(arc, merged, tol, env.scale)
    )
    return ExactSweptPartial(
        region,
        merged,
        tol,
        on_boundary,
        frame,
        swept,
        band,
        tuple(kept),
        len(arr.faces),
        len(kept),
        len(rays),
    )


def _meeting(
    conics: list[ConicArc], frame: Region, tol: float
) -> tuple[list[np.ndarray], list[ConicArc]]:
    """The arcs that meet the frame, with their polylines."""
    if not conics:
        return [], []
    # A coarse sampling first: an arc meets the frame only if its coarse polyline comes within
    # the coarse polyline's own chord error of it.
    ts = np.linspace(0.0, 1.0, 17)
    coarse, err = [], []
    for arc in conics:
        tt = arc.t0 + ts * (arc.t1 - arc.t0)
        pts = arc.point(tt)
        mid = arc.point(0.5 * (tt[1:] + tt[:-1]))
        coarse.append(pts)
        err.append(float(_segment_distance(mid, pts[:-1], pts[1:]).max()))
    lines = shapely.linestrings(coarse)
    dist = shapely.distance(lines, frame)
    near = dist <= 4.0 * np.asarray(err) + tol
    polylines, kept = [], []
    for arc, ok in zip(conics, near, strict=True):
        if not ok:
            continue
        line = arc.polyline(tol)
        if shapely.intersects(shapely.linestrings(line), frame):
            polylines.append(line)
            kept.append(arc)
    return polylines, kept


def _boundary_pieces(arc: ConicArc, merged: Region, tol: float, scale: float) -> list[ConicArc]:
    """The sub-arcs of ``arc`` whose chords run along ``merged``'s boundary.

    Inclusive on purpose (every chord that carries a piece of the cut band is reported); a
    run's first and last chords are trimmed to the part that is on the boundary.
    """
    ts, pts = arc.samples(tol)
    chords = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
    along = shapely.intersection(merged.boundary, shapely.buffer(chords, 1e-9 * scale))
    on = shapely.length(along) > 1e-8 * scale
    steps = np.diff(np.concatenate([[0], on.astype(int), [0]]))
    first, last = np.flatnonzero(steps == 1), np.flatnonzero(steps == -1) - 1

    def fractions(k: int) -> tuple[float, float]:
        """Where the boundary piece along chord ``k`` starts and ends, as fractions of it."""
        xy = shapely.get_coordinates(along[k])
        d = pts[k + 1] - pts[k]
        f = ((xy - pts[k]) @ d) / max(float(d @ d), 1e-300)
        return float(np.clip(f.min(), 0.0, 1.0)), float(np.clip(f.max(), 0.0, 1.0))

    out = []
    for i, j in zip(first, last, strict=True):
        t0 = ts[i] + fractions(int(i))[0] * (ts[i + 1] - ts[i])
        t1 = ts[j] + fractions(int(j))[1] * (ts[j + 1] - ts[j])
        out.append(arc.between(float(t0), float(t1)))
    return out


def swept_partial_visibility(
    env: Environment, body: Any, goal: Any, *, tolerance: float | None = None
) -> Region:
    """The placements that see part of the target wherever it is in the goal, exactly.

    The paper's swept-shadow region (3.2.2-3.2.3, problem 4), computed in the arrangement of its
    candidate boundary curves and approximated from inside: every point of the result sees part
    of ``body + g`` for every ``g`` in ``goal``.

    Parameters
    ----------
    env
        The environment.
    body
        The target in its body frame, reference point at the origin [m], fixed orientation.
    goal
        The world region of the reference point [m].
    tolerance
        How far the result may stay inside a conic boundary arc [m]; default ``1e-4`` of the
        scene size.

    Returns
    -------
    Polygon or MultiPolygon
        The region [m], world frame; see :func:`swept_partial_visibility_details` for its arcs.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]],
    ...                           [[[2.5, 1.5], [3.0, 1.5], [3.0, 2.5], [2.5, 2.5]]])
    >>> body = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    >>> goal = [[4.5, 1.0], [5.0, 1.0], [5.0, 3.0], [4.5, 3.0]]
    >>> region = swept_partial_visibility(env, body, goal)
    >>> region.covers(Point(5.7, 2.0)), region.covers(Point(1.0, 2.0))
    (True, False)
    """
    return swept_partial_visibility_details(env, body, goal, tolerance=tolerance).region

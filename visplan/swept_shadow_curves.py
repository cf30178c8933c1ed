"""The curves on which swept-shadow membership can change: moving rays and point conics (3.2.2).

For a target ``A`` translating with its reference point in a goal ``G``, the boundary of the
exact swept partial visibility region (:mod:`visplan.swept_exact`) lies on two kinds of curve:

* the paper's *moving visibility rays* at goal vertices: from a pass-through vertex ``w`` away
  from ``g_v + a_i``, for a goal vertex ``g_v`` and a target vertex ``a_i`` at which the line is
  tangent to both the obstacle and the target (:func:`_rays`);
* the *point conics* traced by free shadow vertices: as the reference point moves along a goal
  edge ``g(t) = g0 + t (g1 - g0)``, the crossing of the tangent rays from ``a_i + g(t)`` through
  ``w1`` and from ``a_j + g(t)`` through ``w2`` traces a conic through ``w1`` and ``w2``
  (Steiner's construction), cut to the t-ranges where both rays stay tangent at both ends and
  the crossing lies beyond both pivots (:func:`_conics`, :class:`ConicArc`).

This module generates those candidates and samples conic arcs into polylines within a chord
tolerance; :mod:`visplan.swept_exact` cuts the frame by them and labels the faces.

Units: metres, world frame; the target's vertices in its body frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from shapely.geometry import Polygon

from visplan.environment import Environment
from visplan.geometry import exterior_vertices

__all__ = ["ConicArc"]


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

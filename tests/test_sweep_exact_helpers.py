"""The sweeps' faster helpers against the code they replaced, bit for bit (paper 3.2.1).

The lab's EDR (paper 5) runs some 600 small sweeps; these helpers take numpy's per-call
overhead out of them without changing a float:

* :func:`visplan.direction_arcs.mod_two_pi` against ``np.mod(x, 2 pi)``: random values over
  and beyond its fast range, multiples of ``2 pi`` and their neighbouring floats, ``-0.0``,
  NaN and infinities, small and large arrays, compared by their bits;
* ``direction_arcs._directions`` against ``arctan2`` of the tiled points minus the repeated
  apexes (the expression it replaced);
* :meth:`SweepContext._events` against a copy of the previous implementation (``np.mod``,
  ``np.tile``) on random scenes' contexts, at environment vertices (cached angles) and
  elsewhere, with arcs starting anywhere in ``[-3 pi, 3 pi]`` and extra breakpoints;
* :func:`visplan.sweep_rays.points_on` against a copy of the previous implementation
  (parallel rays and segments included);
* ``target_apexes._unique_rows`` against ``np.unique(..., axis=0)`` (duplicates, zeros);
* ``visibility_graph._near_hull`` against ``shapely.distance(hull, p) <= tol`` on points
  inside, on the boundary, just inside and just outside the tolerance, and far, for polygon,
  segment and point hulls;
* ``target_apexes._outward_arcs`` against ``half_plane`` of each edge reversed, and
  ``_convex`` given the rolled ring against ``_convex`` rolling it.

The wrap-round pairs of ``_angular_hits`` (now found among the pairs past ``2 pi`` only) are
checked against every segment by ``tests/test_sweep_hits.py``.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import shapely
from random_scenes import random_scene

import visplan.direction_arcs as da
import visplan.target_apexes as ta
import visplan.visibility_graph as vg
from visplan.angular_sweep import SweepContext
from visplan.direction_arcs import ANGLE_EPS, TWO_PI, mod_two_pi
from visplan.sweep_rays import points_on

T = TWO_PI


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


# -- mod_two_pi ---------------------------------------------------------------------------------


def _special() -> np.ndarray:
    base = [k * T for k in range(-3, 4)] + [k * math.pi for k in range(-9, 10)] + [0.0, -0.0]
    out = []
    for b in base:
        out += [b, np.nextafter(b, math.inf), np.nextafter(b, -math.inf)]
    return np.array([*out, 1e-300, -1e-300, 5e-324, -5e-324])


@pytest.mark.parametrize("seed", range(6))
def test_mod_two_pi_is_np_mod_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    special = _special()
    for trial in range(300):
        n = int(rng.choice([0, 1, 7, da._MOD_FAST - 1, da._MOD_FAST, 2000, 5000]))
        kind = trial % 5
        if kind == 0:
            x = rng.uniform(-2.0 * T, 2.0 * T, n)
        elif kind == 1:
            x = rng.choice(special, n) if n else np.zeros(0)
        elif kind == 2:
            x = rng.uniform(-5.0 * T, 5.0 * T, n)  # past the fast range: np.mod itself
        elif kind == 3:
            x = rng.uniform(-2.0 * T, 2.0 * T, n)
            x[: n // 3] = rng.choice(special, n // 3) if n // 3 else x[:0]
            rng.shuffle(x)
        else:
            x = rng.uniform(-T, T, n)
            if n:
                x[int(rng.integers(n))] = rng.choice([math.nan, math.inf, -math.inf])
        if n % 2 == 0 and trial % 2:
            x = x.reshape(2, -1)  # 2-D, as the span grids
        with np.errstate(invalid="ignore"):
            assert _bits(mod_two_pi(x)) == _bits(np.mod(x, T)), (trial, kind, n)


def test_mod_two_pi_zero_is_positive() -> None:
    x = np.full(2 * da._MOD_FAST, -0.0)
    x[::2] = -T
    got = mod_two_pi(x)
    assert not np.signbit(got).any()
    assert _bits(got) == _bits(np.mod(x, T))


# -- directions and events ----------------------------------------------------------------------


def test_directions_are_the_tiled_arctan2() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        n, m = int(rng.integers(1, 40)), int(rng.integers(1, 120))
        apex = rng.uniform(-10.0, 10.0, (n, 2))
        pts = rng.uniform(-10.0, 10.0, (m, 2))
        pts[: m // 4] = apex[0]  # an apex on a point: arctan2(0, 0)
        tiled = np.tile(pts, (n, 1))
        owner = np.repeat(np.arange(n), m)
        old = np.arctan2(tiled[:, 1] - apex[owner, 1], tiled[:, 0] - apex[owner, 0])
        assert _bits(da._directions(apex, pts)) == _bits(old)


def _old_events(
    ctx: SweepContext,
    apex: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    extra_iv: np.ndarray,
    extra_angle: np.ndarray,
    vid: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The dense branch of ``SweepContext._events`` before the change, verbatim."""
    n = len(apex)
    m = len(ctx.target_seg)
    if vid is not None and ctx.angles is not None:
        nv = len(ctx.vertices)
        owner = np.repeat(np.arange(n), nv)
        rel_ang = ctx.angles.vertex[vid].ravel()
        if m:
            tv = np.tile(ctx.target_seg[:, 0], (n, 1))
            t_owner = np.repeat(np.arange(n), m)
            t_ang = np.arctan2(tv[:, 1] - apex[t_owner, 1], tv[:, 0] - apex[t_owner, 0])
            owner = np.concatenate([owner, t_owner])
            rel_ang = np.concatenate([rel_ang, t_ang])
    else:
        nv = len(ctx.vertices)
        qi = np.repeat(np.arange(n), nv)
        ends = np.tile(ctx.vertices, (n, 1))
        owner = qi
        if m:
            tv = ctx.target_seg[:, 0]
            ends = np.concatenate([ends, np.tile(tv, (n, 1))])
            owner = np.concatenate([owner, np.repeat(np.arange(n), m)])
        rel_ang = np.arctan2(ends[:, 1] - apex[owner, 1], ends[:, 0] - apex[owner, 0])
    rel = np.mod(rel_ang - lo[owner], TWO_PI)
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


def _context(seed: int) -> tuple[SweepContext, np.ndarray, np.ndarray]:
    env, target = random_scene(seed)
    idx = vg._env_index(env)
    tc = np.asarray(shapely.geometry.polygon.orient(target, 1.0).exterior.coords)[:-1]
    tseg = np.stack([tc, np.roll(tc, -1, axis=0)], axis=1)
    reach = 2.0 * idx.scale
    ctx = SweepContext(
        idx.ab,
        idx.tree,
        idx.ab[:, 0],
        idx.vertex_tree,
        tseg,
        idx.tol,
        reach,
        reach,
        reach,
        vg._vertex_angles(env),
    )
    return ctx, idx.ab[:, 0], tc


@pytest.mark.parametrize("seed", range(10))
def test_events_as_before_bit_for_bit(seed: int) -> None:
    ctx, verts, tc = _context(seed)
    assert ctx.dense and ctx.angles is not None
    rng = np.random.default_rng(100 + seed)
    for trial in range(12):
        at_vertex = trial % 2 == 0
        n = int(rng.integers(1, 40))
        if at_vertex:
            vid = rng.integers(0, len(verts), n)
            apex = verts[vid]
        else:
            vid = None
            apex = np.concatenate([tc, rng.uniform(*ctx.env_seg.min(axis=(0, 1)), (n, 2))])[:n]
            n = len(apex)
        lo = rng.uniform(-3.0 * math.pi, 3.0 * math.pi, n)
        if trial % 3 == 0:
            lo[::2] = np.round(lo[::2] / math.pi) * math.pi  # on multiples of pi
        hi = lo + rng.choice([rng.uniform(1e-6, T), T, math.pi], n)
        k = int(rng.integers(0, 3 * n))
        e_iv = np.sort(rng.integers(0, n, k))
        e_ang = lo[e_iv] + rng.uniform(0.0, 1.0, k) * (hi - lo)[e_iv]
        r = np.full(n, ctx.reach)
        new = ctx._events(apex, lo, hi, r, e_iv, e_ang, vid)
        old = _old_events(ctx, apex, lo, hi, e_iv, e_ang, vid)
        assert _bits(new[0]) == _bits(old[0]) and _bits(new[1]) == _bits(old[1]), trial


# -- points_on ----------------------------------------------------------------------------------


def _old_points_on(v: np.ndarray, angles: np.ndarray, seg: np.ndarray) -> np.ndarray:
    u = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    a = seg[:, 0]
    e = seg[:, 1] - a
    w = a - v
    denom = u[:, 0] * e[:, 1] - u[:, 1] * e[:, 0]
    num_s = w[:, 0] * u[:, 1] - w[:, 1] * u[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(denom) > 1e-300, num_s / denom, 0.0)
    s = np.clip(np.where(np.isnan(s), 0.0, s), 0.0, 1.0)
    return a + s[:, None] * e


def test_points_on_as_before_bit_for_bit() -> None:
    rng = np.random.default_rng(7)
    for trial in range(200):
        k = int(rng.integers(1, 80))
        v = rng.uniform(-5.0, 5.0, (k, 2)) if trial % 2 else rng.uniform(-5.0, 5.0, 2)
        seg = rng.uniform(-5.0, 5.0, (k, 2, 2))
        ang = rng.uniform(-math.pi, 3.0 * math.pi, k)
        # Rays along their segments (zero denominators) and segments of no length.
        par = rng.random(k) < 0.2
        d = seg[:, 1] - seg[:, 0]
        ang[par] = np.arctan2(d[par, 1], d[par, 0])
        pt = rng.random(k) < 0.1
        seg[pt, 1] = seg[pt, 0]
        with np.errstate(invalid="ignore"):
            assert _bits(points_on(v, ang, seg)) == _bits(_old_points_on(v, ang, seg))


# -- the target's own pieces --------------------------------------------------------------------


def test_unique_rows_is_np_unique() -> None:
    rng = np.random.default_rng(11)
    for trial in range(400):
        k = int(rng.integers(0, 30))
        p = np.round(rng.uniform(-3.0, 3.0, (k, 2)), int(rng.integers(0, 3)))
        if k and trial % 3 == 0:
            p = p + 0.5  # no zeros: the lexsort path
        if k and trial % 5 == 0:
            p[0] = -0.0  # a signed zero: np.unique itself
        if k:
            p = np.concatenate([p, p[rng.integers(0, k, k)]])  # duplicates
        got = ta._unique_rows(p)
        want = np.unique(p, axis=0)
        assert got.shape == want.shape and _bits(got) == _bits(want), trial


def _hull_case(rng: np.random.Generator, kind: int) -> shapely.Geometry:
    c = rng.uniform(-8.0, 8.0, 2)
    if kind == 0:
        return shapely.multipoints(c + rng.uniform(-1.0, 1.0, (8, 2))).convex_hull
    if kind == 1:
        return shapely.multipoints(c + rng.uniform(-1.0, 1.0, (2, 2))).convex_hull  # a segment
    return shapely.multipoints(np.stack([c, c])).convex_hull  # a point


@pytest.mark.parametrize("tol", [1e-9, 1e-6, 0.05])
def test_near_hull_is_the_distance_test(tol: float) -> None:
    rng = np.random.default_rng(int(tol * 1e9) % 1000)
    for trial in range(150):
        hull = _hull_case(rng, trial % 3)
        ring = np.asarray(shapely.get_coordinates(hull.boundary if trial % 3 == 0 else hull))
        x0, y0, x1, y1 = hull.bounds
        pts = [rng.uniform(-12.0, 12.0, (40, 2)), ring]
        # Just inside and just outside the tolerance, straight out of the box's sides.
        for f in (0.999, 1.0, 1.001, 1.999, 2.0, 2.001):
            y = rng.uniform(y0, y1, 4)
            x = rng.uniform(x0, x1, 4)
            pts += [
                np.column_stack([np.full(4, x1 + f * tol), y]),
                np.column_stack([np.full(4, x0 - f * tol), y]),
                np.column_stack([x, np.full(4, y1 + f * tol)]),
                np.column_stack([x, np.full(4, y0 - f * tol)]),
            ]
        v = np.concatenate(pts)
        tgt = SimpleNamespace(seen_hull=hull, seen_box=tuple(float(b) for b in hull.bounds))
        want = shapely.distance(hull, shapely.points(v)) <= tol
        got = vg._near_hull(tgt, v, tol)  # type: ignore[arg-type]
        assert np.array_equal(got, want), trial
        assert want.any()


def test_outward_arcs_and_convex_as_before() -> None:
    rng = np.random.default_rng(5)
    convex = 0
    for trial in range(300):
        m = int(rng.integers(3, 12))
        ang = np.sort(rng.uniform(0.0, T, m))
        radius = rng.uniform(0.2, 3.0, (m, 1)) if trial % 2 else 1.5  # convex on even trials
        tc = np.column_stack([np.cos(ang), np.sin(ang)]) * radius
        if trial % 4 == 0:
            tc = np.round(tc, 1)
        nxt = np.roll(tc, -1, axis=0)
        tseg = np.stack([tc, nxt], axis=1)
        assert ta._outward_arcs(tseg) == [da.half_plane(s[::-1]) for s in tseg]
        assert ta._convex(tc, np.concatenate((tc[1:], tc[:1]))) == ta._convex(tc)
        convex += ta._convex(tc)
    assert 50 < convex < 300


@pytest.mark.parametrize("seed", range(6))
def test_one_pass_sweeps_come_out_in_job_and_angle_order(seed: int) -> None:
    """A dense sweep returns its one pass as it is: it must be what sorting it gives."""
    ctx, verts, tc = _context(seed)
    rng = np.random.default_rng(200 + seed)
    for trial in range(6):
        n = int(rng.integers(1, 30))
        vid = rng.integers(0, len(verts), n) if trial % 2 else None
        apex = verts[vid] if vid is not None else rng.uniform(-1.0, 1.0, (n, 2)) + tc[0]
        lo = rng.uniform(-3.0 * math.pi, 3.0 * math.pi, n)
        hi = lo + rng.uniform(1e-3, T, n)
        p = ctx.sweep(apex, lo, hi, apex_vertex=vid)
        order = np.lexsort((p.b0, p.job))
        assert np.array_equal(order, np.arange(len(order)))
        assert np.all(np.diff(p.job) >= 0) and len(p) >= n

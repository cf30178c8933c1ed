"""Oracles in exact rational arithmetic, and the random scenes the exact regions are tested on.

``exact_sees_part`` decides partial visibility of a polygon from a point with
``fractions.Fraction`` (the float coordinates are converted exactly): along each target edge
``x(s) = u + s (v - u)`` the sight line ``p x(s)`` properly crosses an environment edge for an
open interval of ``s`` (each condition is the sign of an orientation that is linear in ``s``);
the target is seen iff some target edge keeps a sub-interval of positive length uncovered. No
visibility polygon, no shapely, no sweep: written apart from everything it checks. For points
in general position (random placements) a sight line that grazes a corner is a measure-zero
event and the positive-length rule decides it.

``exact_cone_clear`` decides, also in rationals, whether every ray from ``p`` between two
rational directions first meets the target.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
from shapely import affinity
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from visplan.environment import Environment
from visplan.geometry import polygons_of, ring_edges
from visplan.testing import random_environment, random_polygon

Q = Fraction
Vec = tuple[Fraction, Fraction]


def _q(v: np.ndarray) -> Vec:
    return (Q(float(v[0])), Q(float(v[1])))


def _orient(a: Vec, b: Vec, c: Vec) -> Fraction:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _positive(h0: Fraction, h1: Fraction) -> tuple[Fraction, Fraction] | None:
    """``{s in (0, 1) : h0 + h1 s > 0}`` as an open interval, or None."""
    if h1 == 0:
        return (Q(0), Q(1)) if h0 > 0 else None
    root = -h0 / h1
    lo, hi = (max(Q(0), root), Q(1)) if h1 > 0 else (Q(0), min(Q(1), root))
    return (lo, hi) if lo < hi else None


def _meet(*ivs: tuple[Fraction, Fraction] | None) -> tuple[Fraction, Fraction] | None:
    if any(i is None for i in ivs):
        return None
    lo = max(i[0] for i in ivs if i is not None)
    hi = min(i[1] for i in ivs if i is not None)
    return (lo, hi) if lo < hi else None


def _linear(a: Vec, b: Vec, u: Vec, v: Vec) -> tuple[Fraction, Fraction]:
    """``orient(a, b, u + s (v - u))`` as ``(h0, h1)``."""
    h0 = _orient(a, b, u)
    h1 = _orient(a, b, v) - h0
    return h0, h1


def _neg(h: tuple[Fraction, Fraction]) -> tuple[Fraction, Fraction]:
    return (-h[0], -h[1])


def _blocked(p: Vec, u: Vec, v: Vec, c: Vec, d: Vec) -> list[tuple[Fraction, Fraction]]:
    """The open ``s``-intervals where segment ``p x(s)`` properly crosses edge ``c d``."""
    side_p = _orient(c, d, p)
    if side_p == 0:
        return []
    x_side = _linear(c, d, u, v)
    beyond = _positive(*(_neg(x_side) if side_p > 0 else x_side))
    oc = _linear(p, c, u, v)  # orient(p, c, x): x and d must be on opposite sides of line pc
    od = _linear(p, d, u, v)
    out = []
    for sign in (1, -1):
        a = _positive(*(oc if sign > 0 else _neg(oc)))
        b = _positive(*(_neg(od) if sign > 0 else od))
        iv = _meet(beyond, a, b)
        if iv is not None:
            out.append(iv)
    return out


def _uncovered(intervals: list[tuple[Fraction, Fraction]]) -> bool:
    """Whether ``[0, 1]`` keeps a piece of positive length outside the open intervals."""
    reach = Q(0)
    for lo, hi in sorted(intervals):
        if lo > reach:
            return True
        reach = max(reach, hi)
    return reach < 1


def exact_sees_part(env: Environment, target: Polygon, p: tuple[float, float]) -> bool:
    """Whether ``p`` sees a positive length of ``target``'s boundary, in exact arithmetic."""
    pq = _q(np.asarray(p, dtype=float))
    env_edges = [(_q(e[0]), _q(e[1])) for e in ring_edges(polygons_of(env.free_space))]
    for e in ring_edges([target]):
        u, v = _q(e[0]), _q(e[1])
        ivs: list[tuple[Fraction, Fraction]] = []
        for c, d in env_edges:
            ivs.extend(_blocked(pq, u, v, c, d))
        if _uncovered(ivs):
            return True
    return False


def exact_cone_clear(
    env: Environment, target: Polygon, p: tuple[float, float], d0: Vec, d1: Vec
) -> bool:
    """Whether every ray from ``p`` with direction between ``d0`` and ``d1`` (counter-clockwise,
    less than pi apart) meets the target before any environment edge, in exact arithmetic.

    The directions are cut at every vertex direction inside the cone; in each piece the first
    edge met is constant, and it is found for the piece's middle direction exactly.
    """
    pq = _q(np.asarray(p, dtype=float))
    env_edges = [(_q(e[0]), _q(e[1]), False) for e in ring_edges(polygons_of(env.free_space))]
    tgt_edges = [(_q(e[0]), _q(e[1]), True) for e in ring_edges([target])]
    edges = env_edges + tgt_edges

    def inside(d: Vec) -> bool:
        return _cross(d0, d) > 0 and _cross(d, d1) > 0

    cuts = [d0, d1]
    for c, _, _ in edges:
        d = (c[0] - pq[0], c[1] - pq[1])
        if inside(d):
            cuts.append(d)
    # Sort the directions by angle from d0 (all within less than pi of it).
    from functools import cmp_to_key

    def order(a: Vec, b: Vec) -> int:
        x = _cross(a, b)
        return -1 if x > 0 else (1 if x < 0 else 0)

    cuts.sort(key=cmp_to_key(order))
    for a, b in itertools.pairwise(cuts):
        mid = (a[0] + b[0], a[1] + b[1])
        best: Fraction | None = None
        best_target = False
        for c, d, is_target in edges:
            hit = _ray_hit(pq, mid, c, d)
            if hit is not None and (best is None or hit < best):
                best, best_target = hit, is_target
        if not best_target:
            return False
    return True


def _cross(a: Vec, b: Vec) -> Fraction:
    return a[0] * b[1] - a[1] * b[0]


def _ray_hit(p: Vec, d: Vec, c: Vec, e: Vec) -> Fraction | None:
    """The ray parameter where ``p + s d`` meets segment ``c e`` (None if it does not)."""
    f = (e[0] - c[0], e[1] - c[1])
    den = _cross(d, f)
    if den == 0:
        return None
    w = (c[0] - p[0], c[1] - p[1])
    s = _cross(w, f) / den
    u = _cross(w, d) / den
    if s <= 0 or u < 0 or u > 1:
        return None
    return s


# -- random scenes -----------------------------------------------------------------------------


def random_swept_scene(seed: int) -> tuple[Environment, Polygon, Polygon] | None:
    """A small room with a few obstacles (odd seeds) or many small columns (even seeds), a convex
    target body and a box or quad goal."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        env = random_environment(
            rng, n_obstacles=int(rng.integers(2, 6)), vertices_per_obstacle=4, size=(8.0, 6.0)
        )
        radius = float(rng.uniform(0.15, 0.35))
    else:
        # Many small columns and a wider target: shadows with free apices, swept along conics.
        env = random_environment(
            rng, n_obstacles=int(rng.integers(10, 16)), vertices_per_obstacle=4, size=(8.0, 6.0)
        )
        radius = float(rng.uniform(0.3, 0.5))
    body = random_polygon(rng, (0.0, 0.0), radius, int(rng.integers(3, 6)))
    x0, y0, x1, y1 = env.bounds
    for _ in range(200):
        c = rng.uniform([x0 + 1, y0 + 1], [x1 - 1, y1 - 1])
        w, h = rng.uniform(0.2, 1.2, 2)
        goal = box(c[0] - w / 2, c[1] - h / 2, c[0] + w / 2, c[1] + h / 2)
        if rng.random() < 0.5:
            goal = affinity.rotate(goal, float(rng.uniform(0, 90)), origin="centroid")
            goal = affinity.skew(goal, float(rng.uniform(-20, 20)), 0.0, origin="centroid")
        swept = goal.buffer(body.hausdorff_distance(Point(0, 0)) + 0.02)
        if env.free_space.contains(swept):
            return env, body, Polygon(goal.exterior.coords)
    return None


# -- sampled-angle oracle for aim cones ----------------------------------------------------------


def sampled_first_hits(
    env: Environment, target: Polygon, p: tuple[float, float], step: float
) -> np.ndarray:
    """For rays from ``p`` at angles ``0, step, 2 step, ...``: whether each first meets the target.

    Written with shapely overlays (ray segments cut by the walls, obstacles and the target, the
    nearest piece by distance), not with the product's ray casting.
    """
    import shapely

    n = round(2 * np.pi / step)
    ang = np.arange(n) * (2 * np.pi / n)
    reach = 3.0 * env.scale
    ends = np.column_stack([p[0] + reach * np.cos(ang), p[1] + reach * np.sin(ang)])
    rays = shapely.linestrings(np.stack([np.tile(p, (n, 1)), ends], axis=1))
    walls = shapely.union_all([env.boundary.exterior, *[o.boundary for o in env.obstacles]])
    origin = Point(p)
    d_env = shapely.distance(origin, shapely.intersection(rays, walls))
    d_tgt = shapely.distance(origin, shapely.intersection(rays, target.boundary))
    d_env = np.where(np.isnan(d_env), np.inf, d_env)
    d_tgt = np.where(np.isnan(d_tgt), np.inf, d_tgt)
    return d_tgt < d_env


def widest_gap_between_misses(hits: np.ndarray, step: float) -> float:
    """The widest angle [rad] between two consecutive sampled directions that miss the target
    (cyclic); ``2 pi`` when none misses. Every cone narrower than this fits between misses;
    none wider than it can avoid all of them."""
    miss = np.flatnonzero(~hits)
    if len(miss) == 0:
        return 2 * np.pi
    gaps = np.diff(np.concatenate([miss, [miss[0] + len(hits)]]))
    return float(gaps.max() * step)


# -- EDR with unknown orientation ---------------------------------------------------------------


def lit_boundary(env: Environment, target: Polygon, p: tuple[float, float]) -> BaseGeometry:
    """The part of ``target``'s boundary that a point light at ``p`` lights, the target itself
    occluding (its far side is dark): every wall, obstacle and target edge casts a shadow (the
    target's from a copy shrunk by 1e-8 m, so that its lit near side stays; a far-side corner
    sliver about 1e-8 m / sin(incidence) long stays lit too)."""
    from oracles_partial import shadows_from

    shrunk = target.buffer(-1e-8, join_style="mitre")
    self_env = Environment(env.boundary, [*env.obstacles, shrunk])
    return target.exterior.difference(shadows_from(self_env, p))


def sees_outside(
    env: Environment, target: Polygon, overlap: BaseGeometry, p: tuple[float, float]
) -> tuple[bool, bool]:
    """(sees part of the target, sees part of it outside ``overlap``) from ``p``: lit lengths
    above 1e-5 m count (far above the shrunk copy's corner slivers)."""
    lit = lit_boundary(env, target, p)
    rest = lit.difference(overlap.buffer(1e-8))
    return bool(lit.length > 1e-5), bool(rest.length > 1e-5)

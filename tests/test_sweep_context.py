"""The batched angular sweep's context (paper 3.2.1): its lazy tree and its cached angles.

``SweepContext`` builds the tree of the environment's and the target's edges only when a ray
cast of a large map asks for it, and in a small map reads the environment's part of the
pass-through sweeps' angles from a per-environment cache. Checked here:

* a sweep of a small map (every ray against every segment) never builds the tree;
* the sweeps of a large map, swept outwards from a small radius so that the tree is used, find
  for every piece the segment a brute-force cast of its middle ray meets first (shapely
  intersections with every edge of the room and of the target, nearest taken), target edges
  included;
* the sweeps that read the cached angles give the triangles, rays and fans of the sweeps that
  compute them, bit for bit, and the cache holds ``math.atan2`` of the vertex differences and
  edge spans that contain points spread along each edge.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from random_scenes import random_scene
from shapely.geometry import LineString, Point

import visplan.visibility_graph as vg
from visplan.angular_sweep import SweepContext
from visplan.triangle_fans import VisibilityTriangles


def _context(seed: int, *, progressive: bool) -> tuple[SweepContext, np.ndarray]:
    """A context for a random scene's target, as the sweep builds it, and apexes to sweep at."""
    env, target = random_scene(seed)
    idx = vg._env_index(env)
    tc = np.asarray(shapely.geometry.polygon.orient(target, 1.0).exterior.coords)[:-1]
    tseg = np.stack([tc, np.roll(tc, -1, axis=0)], axis=1)
    reach = 2.0 * idx.scale
    start = 2.0 * idx.median_edge if progressive else reach
    ctx = SweepContext(
        idx.ab, idx.tree, idx.ab[:, 0], idx.vertex_tree, tseg, idx.tol, reach, start, start
    )
    # Apexes: a few free points around the target, each swept all round.
    rng = np.random.default_rng(seed)
    free = env.free_space.difference(target)
    x0, y0, x1, y1 = free.bounds
    apexes = []
    while len(apexes) < 6:
        p = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
        if free.buffer(-1e-3).contains(Point(p)):
            apexes.append(p)
    return ctx, np.asarray(apexes)


def _first_hit(ctx: SweepContext, v: np.ndarray, theta: float) -> tuple[float, np.ndarray]:
    """Distance to, and the set of, the segments first met by the ray (brute force, shapely)."""
    far = v + 4.0 * ctx.reach * np.array([math.cos(theta), math.sin(theta)])
    ray = LineString([v, far])
    dist = np.full(len(ctx.seg), np.inf)
    for j, (a, b) in enumerate(ctx.seg):
        x = ray.intersection(LineString([a, b]))
        if not x.is_empty:
            d = Point(v).distance(x)
            if d > ctx.tol:
                dist[j] = d
    best = float(dist.min())
    return best, np.flatnonzero(dist <= best + 1e-9)


def test_small_map_sweeps_without_the_tree() -> None:
    ctx, apexes = _context(1, progressive=False)
    assert ctx.dense
    n = len(apexes)
    p = ctx.sweep(apexes, np.full(n, -math.pi), np.full(n, math.pi))
    assert len(p) > 0
    assert ctx._all_tree is None


@pytest.mark.parametrize("seed", range(4))
def test_large_map_rays_meet_the_target_through_the_tree(seed: int) -> None:
    ctx, apexes = _context(seed, progressive=True)
    assert not ctx.dense
    n = len(apexes)
    p = ctx.sweep(apexes, np.full(n, -math.pi), np.full(n, math.pi))
    on_target = 0
    for job, b0, b1, hit in zip(p.job, p.b0, p.b1, p.hit, strict=True):
        best, nearest = _first_hit(ctx, apexes[job], 0.5 * (b0 + b1))
        assert math.isfinite(best), "every ray leaves a closed room through a wall"
        assert hit in nearest, (job, b0, b1, hit, nearest)
        on_target += hit >= ctx.n_env
    assert on_target > 0  # the target's edges were found through the tree


def _triangles_equal(x: VisibilityTriangles, y: VisibilityTriangles) -> None:
    for name in ("apex", "p0", "p1", "angle0", "angle1", "kind", "far_polygon", "run", "rays"):
        assert np.array_equal(getattr(x, name), getattr(y, name)), name
    assert len(x.fans) == len(y.fans)
    for a, b in zip(x.fans, y.fans, strict=True):
        assert shapely.equals_exact(a, b, tolerance=0.0)


@pytest.mark.parametrize("seed", range(10))
def test_cached_vertex_angles_change_no_sweep(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """The pass-through sweeps that read the environment's cached angles give the triangles,
    rays and fans of the sweeps that compute them, bit for bit (every edge, and a random set
    of edges, flagged; the full and the region-only sweep)."""
    env, target = random_scene(seed)
    assert vg._env_index(env).n < vg._PROGRESSIVE  # a dense map: the cache is used
    target = shapely.geometry.polygon.orient(target, 1.0)
    rng = np.random.default_rng(300 + seed)
    m = len(target.exterior.coords) - 1
    flags = rng.random(m) < 0.5
    flags[0] = True
    cases = [(None, False), (flags, False), (None, True), (flags, True)]
    used: list[bool] = []
    real = SweepContext._angular_hits

    def spy(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        used.append(self.angles is not None and args[-1] is not None)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(SweepContext, "_angular_hits", spy)
    cached = [vg.sweep_visibility_triangles(env, target, f, region_only=o) for f, o in cases]
    assert any(used)  # the pass-through sweeps read the cache
    used.clear()
    monkeypatch.setattr(vg, "_vertex_angles", lambda env: None)
    for (f, o), c in zip(cases, cached, strict=True):
        _triangles_equal(c, vg.sweep_visibility_triangles(env, target, f, region_only=o))
    assert not any(used)  # the reference sweeps computed every angle


@pytest.mark.parametrize("seed", range(3))
def test_vertex_angles_against_atan2(seed: int) -> None:
    """The cached directions are ``math.atan2`` of the vertex differences, and each edge's
    span contains the directions of points spread along the edge (none through the vertex)."""
    env, _ = random_scene(seed)
    idx = vg._env_index(env)
    ang = vg._vertex_angles(env)
    v = idx.ab[:, 0]
    for i in range(0, len(v), 7):
        for j in range(len(v)):
            want = math.atan2(v[j, 1] - v[i, 1], v[j, 0] - v[i, 0])
            assert abs(ang.vertex[i, j] - want) <= 1e-15 * max(1.0, abs(want))
        for j, (a, b) in enumerate(idx.ab):
            if min(np.hypot(*(a - v[i])), np.hypot(*(b - v[i]))) < 1e-9:
                continue
            width = ang.span_width[i, j]
            assert 0.0 <= width <= math.pi + 1e-12
            for t in (0.0, 0.3, 0.7, 1.0):
                x = a + t * (b - a)
                d = math.atan2(x[1] - v[i, 1], x[0] - v[i, 0])
                rel = (d - ang.span_start[i, j]) % (2 * math.pi)
                assert rel <= width + 1e-9 or rel >= 2 * math.pi - 1e-9, (i, j, t)

"""The sweep's shortcuts change no result (paper 3.2.1, and 5.1 for the one-sided targets).

Each shortcut is checked against the general computation it stands in for:

* :func:`visplan.direction_arcs.outside_arc` against ``free_arcs`` and ``beside`` of
  :mod:`visplan.direction_arcs` on random wedges: the same floats, bit for bit;
* :func:`visplan.direction_arcs.ring_wedges` against ``wedge`` at every vertex of random rings
  (rounded ones with collinear edges and repeated points too): the same floats, bit for bit;
* the union of :meth:`VisibilityTriangles.region_fans` (forward fans left out) against the
  pairwise union of every triangle, on random scenes with every edge, or a random set of
  edges, to be seen;
* the forward sweeps clipped to the directions of the flagged edges against the same sweeps
  clipped only to the target's hull (the clip switched off): the same triangles that end on
  a flagged edge, the same region.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from random_scenes import random_scene
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

import visplan
import visplan.target_apexes as ta
import visplan.triangle_fans as tf
import visplan.visibility_graph as vg
from visplan.direction_arcs import beside, free_arcs, outside_arc, ring_wedges, wedge
from visplan.triangle_fans import KIND_FORWARD
from visplan.visibility_graph import sweep_visibility_triangles


def test_outside_arc_is_free_arcs_of_one_wedge() -> None:
    rng = np.random.default_rng(3)
    cases = []
    for i in range(20_000):
        v, a, b = rng.normal(size=(3, 2))
        if i % 5 == 0:  # round coordinates: collinear edges, right angles, repeated angles
            v, a, b = np.round(v, 1), np.round(a, 1), np.round(b, 1)
        cases.append(wedge(v, np.array([a, v]), np.array([v, b])))
    cases += [(0.0, 0.0), (1.0, 1.0), (-math.pi, math.pi), (0.5, 0.5 + 2 * math.pi - 1e-15)]
    for lo, hi in cases:
        assert outside_arc(lo, hi) == beside(free_arcs([(lo, hi)]), [(lo, hi)]), (lo, hi)


def test_ring_wedges_are_wedge_at_every_vertex() -> None:
    rng = np.random.default_rng(4)
    for i in range(3_000):
        m = int(rng.integers(3, 12))
        ring = rng.normal(size=(m, 2)) * 10.0 ** rng.uniform(-3, 3)
        if i % 4 == 0:  # round coordinates: collinear edges, right angles, repeated points
            ring = np.round(ring, 1)
        seg = np.stack([ring, np.roll(ring, -1, axis=0)], axis=1)
        expected = [wedge(ring[k], seg[k - 1], seg[k]) for k in range(m)]
        assert ring_wedges(ring) == expected


def _pairwise(polys: np.ndarray) -> Polygon:
    out = Polygon()
    for p in polys:
        if p.is_valid and p.area > 0.0:
            out = out.union(p)
    return out


def _random_flags(rng: np.random.Generator, m: int) -> np.ndarray:
    flags = rng.random(m) < 0.5
    flags[int(rng.integers(m))] = True
    return flags


@pytest.mark.parametrize("seed", range(12))
def test_region_fans_cover_every_triangle(seed: int) -> None:
    """Leaving the forward fans out loses nothing: every triangle, forward ones included, is
    covered by the union of the others (pairwise unions, no cascade)."""
    env, target = random_scene(seed)
    target = orient(target, sign=1.0)
    rng = np.random.default_rng(seed)
    m = len(target.exterior.coords) - 1
    for flags in (None, _random_flags(rng, m)):
        tri = sweep_visibility_triangles(env, target, flags)
        everything = _pairwise(tri.polygons())
        assert len(tri.region_fans()) < len(tri.fans) or not (tri.fan_kind == KIND_FORWARD).any()
        for only in (False, True):
            fans = sweep_visibility_triangles(env, target, flags, region_only=only).region_fans()
            region = shapely.union_all(fans)
            assert everything.difference(region).area < 1e-9 * max(everything.area, 1.0), seed
            assert region.difference(everything).area < 1e-9 * max(everything.area, 1.0), seed


@pytest.mark.parametrize("seed", range(12))
def test_region_only_sweep_of_a_convex_target(seed: int) -> None:
    """A convex target swept with ``region_only``: each vertex's direct sweep keeps to the arc
    where the silhouette ends (much less than its whole free arc), and the region is the
    union of every triangle of the full sweep."""
    env, target = random_scene(seed)
    target = orient(target.convex_hull, sign=1.0)
    assert env.free_space.contains(target), seed  # these seeds' hulls stay in free space
    full = sweep_visibility_triangles(env, target)
    only = sweep_visibility_triangles(env, target, region_only=True)
    direct = full.kind == tf.KIND_DIRECT
    only_direct = only.kind == tf.KIND_DIRECT
    spread = (full.angle1 - full.angle0)[direct].sum()
    assert (only.angle1 - only.angle0)[only_direct].sum() < 0.75 * spread, seed
    everything = _pairwise(full.polygons())
    region = shapely.union_all(only.region_fans())
    assert everything.difference(region).area < 1e-9 * max(everything.area, 1.0), seed
    assert region.difference(everything).area < 1e-9 * max(everything.area, 1.0), seed
    keep = env.free_space.difference(target)
    assert abs(region.intersection(keep).area - visplan.partial_visibility(env, target).area) < 1e-7


def _flagged_forward(tri: tf.VisibilityTriangles) -> set[tuple[float, ...]]:
    """The forward triangles (rounded corners) that end on the target."""
    keep = (tri.kind == KIND_FORWARD) & (tri.far_polygon == tf.TARGET)
    rows = np.round(np.column_stack([tri.apex, tri.p0, tri.p1])[keep], 9)
    return {tuple(r) for r in rows.tolist()}


@pytest.mark.parametrize("seed", range(12))
def test_clip_to_the_flagged_edges_drops_nothing(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    env, target = random_scene(seed)
    target = orient(target, sign=1.0)
    rng = np.random.default_rng(100 + seed)
    m = len(target.exterior.coords) - 1
    flags = _random_flags(rng, m)
    clipped = sweep_visibility_triangles(env, target, flags)

    def whole_hull(tgt: ta._Target, v: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
        hull = orient(Polygon(tgt.tc), sign=1.0).convex_hull
        full = shapely.distance(hull, shapely.points(v)) <= tol
        rel = tgt.tc[None, :, :] - v[:, None, :]
        c = np.asarray(hull.centroid.coords[0])
        ref = np.arctan2(c[1] - v[:, 1], c[0] - v[:, 0])
        ang = np.arctan2(rel[..., 1], rel[..., 0]) - ref[:, None]
        ang = np.mod(ang + math.pi, 2 * math.pi) - math.pi
        s0 = np.where(full, -math.pi, ref + ang.min(axis=1))
        s1 = np.where(full, math.pi, ref + ang.max(axis=1))
        return s0, s1

    monkeypatch.setattr(vg, "_towards_seen", whole_hull)
    unclipped = sweep_visibility_triangles(env, target, flags)
    assert _flagged_forward(clipped) == _flagged_forward(unclipped), seed
    a = shapely.union_all(clipped.region_fans())
    b = shapely.union_all(unclipped.region_fans())
    assert a.symmetric_difference(b).area < 1e-9 * max(b.area, 1.0), seed


def _nonconvex_scenes(k: int) -> list[int]:
    """The first ``k`` seeds whose random target is not convex (no silhouette arcs)."""
    seeds = [
        s
        for s in range(60)
        if not ta._convex(np.asarray(orient(random_scene(s)[1], 1.0).exterior.coords)[:-1])
    ][:k]
    assert len(seeds) == k
    return seeds


@pytest.mark.parametrize("seed", _nonconvex_scenes(8))
def test_region_only_keeps_the_direct_and_backward_triangles(seed: int) -> None:
    """``region_only`` drops the forward triangles and the rays and nothing else: for a
    non-convex target (no silhouette arcs: every sweep is over the same arcs as the full
    sweep), with every edge or a random set of edges flagged, its triangles are the full
    sweep's direct and backward ones, bit for bit and in the same order, and so are its fans."""
    env, target = random_scene(seed)
    target = orient(target, sign=1.0)
    rng = np.random.default_rng(200 + seed)
    m = len(target.exterior.coords) - 1
    for flags in (None, _random_flags(rng, m)):
        full = sweep_visibility_triangles(env, target, flags)
        only = sweep_visibility_triangles(env, target, flags, region_only=True)
        assert (full.kind == KIND_FORWARD).any() and not (only.kind == KIND_FORWARD).any(), seed
        assert len(only.rays) == 0 and len(full.rays) > 0, seed
        keep = full.kind != KIND_FORWARD
        for name in ("apex", "p0", "p1", "angle0", "angle1", "kind", "far_polygon"):
            assert np.array_equal(getattr(full, name)[keep], getattr(only, name)), (seed, name)
        fans = full.region_fans()
        assert len(fans) == len(only.fans), seed
        for x, y in zip(fans, only.fans, strict=True):
            assert shapely.equals_exact(x, y, tolerance=0.0), seed

"""EDR placements (paper section 5): overlap regions, A', recognizable and confusable placements.

Oracles (tests/oracles_edr.py) are independent of visplan.edr: sight lines are sampled segments
tested with shapely predicates; overlap is decided point by point with distances.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from oracles_edr import PlacementOracle, edge_samples, in_overlap, seen_points
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box

import visplan
from visplan.cli import main
from visplan.errors import SceneError
from visplan.testing import assert_geometries_close, random_environment, random_polygon
from visplan.visibility_graph import sweep_visibility_triangles

SQUARE = Polygon([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
SMALL = Polygon([[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]])
SQ_TEXT = "-0.15,-0.15 0.15,-0.15 0.15,0.15 -0.15,0.15"


def slit_scene() -> visplan.Environment:
    """The paper's Figure 11/13 situation: A at g and at h = g + (0, 0.3) share a collinear
    stretch of their left (and right) edges, x = 4.8 and 5.2, y in [2.1, 2.2]. A wall at
    x in [3.0, 3.2] with a slit at y in [2.13, 2.17] lets the west half of the room see only
    that stretch of the left edges."""
    return visplan.Environment(
        [[0, 0], [8, 0], [8, 5], [0, 5]],
        [box(3.0, 0.0, 3.2, 2.13), box(3.0, 2.17, 3.2, 5.0)],
    )


G_PT, H_PT = (5.0, 2.0), (5.0, 2.3)


def points_in(geom, n: int, rng: np.random.Generator, margin: float) -> list[tuple[float, float]]:
    """Random points of ``geom`` farther than ``margin`` from its boundary."""
    if geom.is_empty:
        return []
    inner = geom.buffer(-margin)
    if inner.is_empty:
        return []
    x0, y0, x1, y1 = inner.bounds
    out: list[tuple[float, float]] = []
    for _ in range(200 * n):
        p = rng.uniform([x0, y0], [x1, y1])
        if inner.covers(Point(p)):
            out.append((float(p[0]), float(p[1])))
            if len(out) == n:
                break
    return out


def grid_points(env: visplan.Environment, step: float) -> list[tuple[float, float]]:
    x0, y0, x1, y1 = env.bounds
    xs = np.arange(x0 + step / 2, x1, step)
    ys = np.arange(y0 + step / 2, y1, step)
    return [(float(x), float(y)) for x in xs for y in ys]


def far_from(geoms, p: tuple[float, float], margin: float) -> bool:
    return all(g.boundary.distance(Point(p)) > margin for g in geoms if not g.is_empty)


def placements(region: Polygon, n: int, rng: np.random.Generator) -> list[tuple[float, float]]:
    """A grid over the region, its vertices and random points in it."""
    x0, y0, x1, y1 = region.bounds
    out = [
        (float(x), float(y))
        for x in np.linspace(x0, x1, n)
        for y in np.linspace(y0, y1, n)
        if region.covers(Point(x, y))
    ]
    out.extend((float(x), float(y)) for x, y in list(region.exterior.coords)[:-1])
    out.extend(points_in(region, 4, rng, 0.0))
    return out


# -- overlap regions and A' ---------------------------------------------------------------------


def test_discrete_overlap_regions_are_the_collinear_edge_segments() -> None:
    regions = visplan.overlap_regions(SQUARE, G_PT, H_PT)
    assert len(regions) == 2
    by_angle = {round(math.degrees(a)) % 360: o for a, o in regions}
    assert set(by_angle) == {0, 180}
    left = LineString([(4.8, 2.1), (4.8, 2.2)])
    right = LineString([(5.2, 2.1), (5.2, 2.2)])
    assert by_angle[180].hausdorff_distance(left) < 1e-6
    assert by_angle[0].hausdorff_distance(right) < 1e-6
    union = visplan.overlap_region(SQUARE, G_PT, H_PT)
    assert union.length == pytest.approx(0.2, abs=1e-6)


def test_no_overlap_when_no_parallel_edges_meet() -> None:
    assert visplan.overlap_regions(SQUARE, (2.0, 2.0), (6.0, 3.0)) == []
    assert visplan.overlap_region(SQUARE, box(1, 1, 2, 2), box(5, 3, 6, 4)).is_empty


def test_polygonal_overlap_region_agrees_with_a_pointwise_oracle() -> None:
    g, h = box(3.6, 1.6, 4.0, 2.0), box(3.8, 2.05, 4.4, 2.5)
    over = visplan.overlap_region(SMALL, g, h)
    assert over.area > 0.0
    rng = np.random.default_rng(3)
    normals = [np.array(n, dtype=float) for n in ((1, 0), (-1, 0), (0, 1), (0, -1))]
    checked = 0
    for x in rng.uniform([3.2, 1.3], [4.7, 2.8], size=(600, 2)):
        if over.boundary.distance(Point(x)) < 1e-3:
            continue
        # x is in O_alpha iff an edge with normal alpha can pass through x from G and from H.
        want = any(
            in_overlap(x, n, SMALL, g, 1e-9) and in_overlap(x, n, SMALL, h, 1e-9) for n in normals
        )
        assert over.covers(Point(x)) == want, x
        checked += 1
    assert checked > 500


def test_a_larger_angle_tolerance_pairs_neighbouring_edges() -> None:
    ang = np.arange(8) * math.pi / 4 + math.pi / 8
    octagon = Polygon(np.column_stack([0.3 * np.cos(ang), 0.3 * np.sin(ang)]))
    g, h = box(2.0, 2.0, 2.1, 2.1), box(2.0, 2.45, 2.1, 2.55)
    exact = visplan.overlap_region(octagon, g, h)
    loose = visplan.overlap_region(octagon, g, h, angle_tolerance=0.8)  # > 45 degrees
    assert exact.area == pytest.approx(0.0, abs=1e-9)
    assert loose.area > 0.02


def test_non_overlap_target_removes_the_collinear_stretch() -> None:
    a_g = visplan.non_overlap_target(SQUARE, G_PT, G_PT, H_PT)
    a_h = visplan.non_overlap_target(SQUARE, H_PT, G_PT, H_PT)
    assert a_g.length == pytest.approx(1.6 - 0.2, abs=1e-6)
    assert a_h.length == pytest.approx(1.6 - 0.2, abs=1e-6)
    # None of it is on the overlap, all of it on the target's boundary.
    over = visplan.overlap_region(SQUARE, G_PT, H_PT)
    assert a_g.intersection(over.buffer(1e-7)).length < 1e-6
    ring_g = Polygon(np.asarray(SQUARE.exterior.coords) + G_PT).exterior
    assert a_g.difference(ring_g.buffer(1e-9)).length < 1e-9
    # Segments run with the material on the left: the bottom one (normal -y) runs east.
    bottom = [s for s in a_g.geoms if max(abs(y - 1.8) for _, y in s.coords) < 1e-9]
    assert len(bottom) == 1 and bottom[0].coords[1][0] > bottom[0].coords[0][0]
    with pytest.raises(SceneError, match="neither"):
        visplan.non_overlap_target(SQUARE, (1.0, 1.0), G_PT, H_PT)


# -- the one-sided segment sweep (visibility_graph with visible flags) --------------------------

#: A target with a cave whose opening is narrower than its floor: the floor is seen between the
#: two lips, so both ends of what is seen of it are set by the target's own vertices.
CAVE = Polygon(
    [
        (-0.5, -0.3),
        (0.5, -0.3),
        (0.5, 0.3),
        (0.1, 0.3),
        (0.1, 0.15),
        (0.3, 0.15),
        (0.3, -0.1),
        (-0.3, -0.1),
        (-0.3, 0.15),
        (-0.1, 0.15),
        (-0.1, 0.3),
        (-0.5, 0.3),
    ]
)


@pytest.mark.parametrize("touching", [False, True])
@pytest.mark.parametrize("seen_edges", [(6,), (0, 6, 9), (2, 3, 4)])
def test_one_sided_sweep_agrees_with_sampled_sight_lines(
    touching: bool, seen_edges: tuple[int, ...]
) -> None:
    target = affinity.translate(CAVE, 3.0, 1.5)
    obstacles = [box(1.0, 3.0, 1.6, 3.4), box(4.2, 2.6, 4.5, 3.8)]
    if touching:
        obstacles.append(box(2.0, 0.8, 3.2, 1.2))  # the target stands on it
    env = visplan.Environment([[0, 0], [6, 0], [6, 5], [0, 5]], obstacles)
    flags = np.zeros(len(target.exterior.coords) - 1, dtype=bool)
    flags[list(seen_edges)] = True
    tri = sweep_visibility_triangles(env, target, flags)
    region = shapely.union_all(tri.fans).intersection(env.free_space).difference(target)
    pts, normals, ids, _ = edge_samples(target, 300)
    pts, normals = pts[flags[ids]], normals[flags[ids]]
    n = 0
    for p in grid_points(env, 0.17):
        if not env.free_space.covers(Point(p)) or target.buffer(1e-9).covers(Point(p)):
            continue
        if region.boundary.distance(Point(p)) < 0.01:
            continue
        assert region.covers(Point(p)) == seen_points(env, target, p, pts, normals).any(), p
        n += 1
    assert n > 600


# -- discrete goal and failure (5.1): exact --------------------------------------------------------


def test_figure_13_known_answers() -> None:
    env = slit_scene()
    d = visplan.edr_placements(env, SQUARE, G_PT, H_PT)
    assert d.exact
    rec, conf = d.recognizable, d.confusable
    # Through the slit the west sees only the collinear stretch of the left edges: confused.
    assert conf.covers(Point(1.0, 2.15)) and not rec.covers(Point(1.0, 2.15))
    # From (1, 1.9) the slit shows part of A in H's left edge outside the overlap but nothing of
    # A in G: neither recognizable (G is not seen) nor confusable.
    assert not rec.covers(Point(1.0, 1.9)) and not conf.covers(Point(1.0, 1.9))
    # East and south see non-overlap edges of both placements.
    for p in ((7.0, 2.15), (5.0, 0.5), (6.5, 4.5)):
        assert rec.covers(Point(p)) and not conf.covers(Point(p))
    # Not inside either placement of the target.
    assert not rec.covers(Point(5.0, 2.1)) and not conf.covers(Point(5.0, 2.1))


def check_discrete_both_ways(
    env: visplan.Environment,
    target: Polygon,
    g: tuple[float, float],
    h: tuple[float, float],
    pts: list[tuple[float, float]],
    margin: float,
) -> int:
    d = visplan.edr_placements(env, target, g, h)
    rec, conf = d.recognizable, d.confusable
    at_g = PlacementOracle(env, target, g, Point(h), 300)
    at_h = PlacementOracle(env, target, h, Point(g), 300)
    n = 0
    for p in pts:
        if not env.free_space.covers(Point(p)) or not far_from([rec, conf], p, margin):
            continue
        near_target = d.swept_goal.union(d.swept_failure).buffer(margin)
        if near_target.covers(Point(p)):
            continue
        any_g, ok_g = at_g.classify(p)
        any_h, ok_h = at_h.classify(p)
        assert rec.covers(Point(p)) == (ok_g and ok_h), p
        confused = (any_g and not ok_g) or (any_h and not ok_h)
        assert conf.covers(Point(p)) == confused, p
        n += 1
    return n


def test_discrete_regions_agree_with_the_oracle_both_ways_in_the_slit_scene() -> None:
    env = slit_scene()
    pts = grid_points(env, 0.3)
    # Points of the thin confused fans through the slit.
    d = visplan.edr_placements(env, SQUARE, G_PT, H_PT)
    pts += points_in(d.confusable, 20, np.random.default_rng(1), 0.005)
    assert check_discrete_both_ways(env, SQUARE, G_PT, H_PT, pts, 0.005) > 300


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_discrete_regions_agree_with_the_oracle_in_random_scenes(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    target = random_polygon(rng, (0.0, 0.0), 0.35, 5, convex=True)
    c = np.asarray(target.exterior.coords)
    # h is g moved along edge 0 by a third of its length: that edge overlaps itself.
    shift = (c[1] - c[0]) / 3.0
    g = np.array([5.0, 4.0])
    h = g + shift
    keep = Polygon(c + g).union(Polygon(c + h)).convex_hull
    env = random_environment(
        seed, n_obstacles=10, size=(10.0, 8.0), keep_clear=keep, nonconvex_fraction=0.0
    )
    pts = [tuple(p) for p in rng.uniform([0, 0], [10, 8], size=(120, 2))]
    d = visplan.edr_placements(env, target, tuple(g), tuple(h))
    pts += points_in(d.confusable, 10, rng, 0.005)
    assert check_discrete_both_ways(env, target, tuple(g), tuple(h), pts, 0.01) > 60


def test_discrete_without_overlap_is_the_intersection_of_partial_visibility() -> None:
    env = slit_scene()
    g, h = (5.0, 2.0), (6.5, 3.5)
    d = visplan.edr_placements(env, SQUARE, g, h)
    assert d.overlap == [] and d.confusable.is_empty
    a_g = Polygon(np.asarray(SQUARE.exterior.coords) + g)
    a_h = Polygon(np.asarray(SQUARE.exterior.coords) + h)
    both = visplan.partial_visibility(env, a_g).intersection(visplan.partial_visibility(env, a_h))
    assert_geometries_close(d.recognizable, both.difference(a_g).difference(a_h))


# -- polygonal goal and failure (5.2): bounds ---------------------------------------------------


def small_room() -> tuple[visplan.Environment, Polygon, Polygon]:
    env = visplan.Environment(
        [[0, 0], [6, 0], [6, 4], [0, 4]],
        [box(1.5, 1.0, 2.0, 1.6), box(2.2, 2.6, 2.6, 3.4), box(4.6, 0.4, 5.2, 1.0)],
    )
    return env, box(3.6, 1.6, 4.0, 2.0), box(3.6, 2.1, 4.0, 2.5)


@pytest.fixture(scope="module")
def small_result() -> visplan.EDRPlacements:
    env, g, h = small_room()
    return visplan.edr_placements(env, SMALL, g, h, resolution=0.1)


def test_polygonal_recognizable_points_see_nonoverlap_for_every_sampled_placement(
    small_result: visplan.EDRPlacements,
) -> None:
    env, g, h = small_room()
    rec = small_result.recognizable
    assert rec.area > 1.0 and not small_result.exact
    rng = np.random.default_rng(7)
    oracles = [PlacementOracle(env, SMALL, q, h) for q in placements(g, 3, rng)]
    oracles += [PlacementOracle(env, SMALL, q, g) for q in placements(h, 3, rng)]
    pts = points_in(rec, 14, rng, 0.01)
    assert len(pts) == 14
    for p in pts:
        for k, oracle in enumerate(oracles):
            assert oracle.classify(p)[1], (p, k)


def test_non_convex_target_recognizable_points_see_nonoverlap() -> None:
    # An L whose two arms face the same way (normals +x and +y appear twice): parallel edge
    # pairs of different edges overlap, and the notch must not look through the other arm.
    ell = Polygon([[-0.3, -0.3], [0.3, -0.3], [0.3, -0.1], [-0.1, -0.1], [-0.1, 0.3], [-0.3, 0.3]])
    env, _, _ = small_room()
    g, h = box(3.5, 1.5, 3.7, 1.7), box(3.5, 1.9, 3.7, 2.1)
    d = visplan.edr_placements(env, ell, g, h, resolution=0.05)
    assert len(d.overlap) >= 2 and d.recognizable.area > 1.0
    rng = np.random.default_rng(12)
    oracles = [PlacementOracle(env, ell, q, h) for q in placements(g, 3, rng)]
    oracles += [PlacementOracle(env, ell, q, g) for q in placements(h, 3, rng)]
    for p in points_in(d.recognizable, 12, rng, 0.01):
        assert all(o.classify(p)[1] for o in oracles), p


def test_polygonal_confusable_points_are_confusable(small_result: visplan.EDRPlacements) -> None:
    env, g, h = small_room()
    conf = small_result.confusable
    assert conf.area > 0.0
    oracles = [PlacementOracle(env, SMALL, q, h, 400) for q in small_result.samples_goal]
    oracles += [PlacementOracle(env, SMALL, q, g, 400) for q in small_result.samples_failure]
    for p in points_in(conf, 12, np.random.default_rng(8), 0.003):
        # Some placement of the target shows p something, all of it in the overlap.
        assert any(seen and not good for seen, good in (o.classify(p) for o in oracles)), p


def test_polygonal_outer_bound_holds_at_the_samples(small_result: visplan.EDRPlacements) -> None:
    env, g, h = small_room()
    d = small_result
    outside = (
        env.free_space.difference(d.swept_goal)
        .difference(d.swept_failure)
        .difference(d.recognizable_outer)
    )
    oracles = [PlacementOracle(env, SMALL, q, h) for q in d.samples_goal]
    oracles += [PlacementOracle(env, SMALL, q, g) for q in d.samples_failure]
    for p in points_in(outside, 12, np.random.default_rng(9), 0.01):
        assert not all(o.classify(p)[1] for o in oracles), p


def test_invariants(small_result: visplan.EDRPlacements) -> None:
    env, g, h = small_room()
    d = small_result
    assert d.recognizable.difference(d.recognizable_outer).area < 1e-9
    assert d.recognizable.intersection(d.confusable).area < 1e-9
    # Recognizing means seeing the target: inside the partial visibility outer bounds.
    _, outer_g = visplan.partial_visibility_bounds(env, SMALL, g, resolution=0.1)
    _, outer_h = visplan.partial_visibility_bounds(env, SMALL, h, resolution=0.1)
    assert d.recognizable.difference(outer_g.intersection(outer_h)).area < 1e-6
    # The public functions return the same regions as the details.
    rec = visplan.recognizable_placements(env, SMALL, g, h, resolution=0.1)
    assert_geometries_close(rec, d.recognizable, 1e-7)
    # Computed apart (samples, not cells), the confusable region still misses the certified one.
    conf = visplan.confusable_placements(env, SMALL, g, h, resolution=0.1)
    assert conf.intersection(d.recognizable).area < 1e-7
    assert conf.symmetric_difference(d.confusable).area < 1e-7


def test_polygonal_figure_13_small_regions_around_the_slit_case() -> None:
    env = slit_scene()
    g, h = box(4.98, 1.98, 5.02, 2.02), box(4.98, 2.28, 5.02, 2.32)
    d = visplan.edr_placements(env, SQUARE, g, h, resolution=0.02)
    assert not d.exact
    # For every q in G the slit shows only the collinear stretch of the left edge.
    assert d.confusable.covers(Point(1.0, 2.15)) and not d.recognizable.covers(Point(1.0, 2.15))
    for p in ((7.0, 2.15), (5.0, 0.5), (6.5, 4.5)):
        assert d.recognizable.covers(Point(p)), p
    # The same from the cells alone (edr_placements also clips the bound to its samples).
    rec = visplan.recognizable_placements(env, SQUARE, g, h, resolution=0.02)
    assert rec.covers(Point(7.0, 2.15)) and not rec.covers(Point(1.0, 2.15))


def test_discrete_regions_lie_in_the_exact_partial_visibility() -> None:
    env = slit_scene()
    d = visplan.edr_placements(env, SQUARE, G_PT, H_PT)
    a_g = Polygon(np.asarray(SQUARE.exterior.coords) + G_PT)
    a_h = Polygon(np.asarray(SQUARE.exterior.coords) + H_PT)
    both = visplan.partial_visibility(env, a_g).intersection(visplan.partial_visibility(env, a_h))
    assert d.recognizable.difference(both).area < 1e-9
    assert d.recognizable.intersection(d.confusable).area < 1e-9
    assert d.confusable.area > 0.01


@pytest.mark.parametrize("discrete", [True, False])
def test_adding_an_obstacle_never_enlarges_the_recognizable_region(discrete: bool) -> None:
    env, g, h = small_room()
    if discrete:
        g, h = (3.8, 1.8), (3.8, 2.05)  # type: ignore[assignment]
    blocker = box(2.6, 1.4, 2.8, 2.2)
    before = visplan.recognizable_placements(env, SMALL, g, h, resolution=0.1)
    after = visplan.recognizable_placements(
        env.with_obstacles([blocker]), SMALL, g, h, resolution=0.1
    )
    assert after.difference(before).area < 1e-9
    assert before.area - after.area > 0.05  # and this one does hide something


def test_polygonal_without_overlap_has_nothing_confusable() -> None:
    env, g, _ = small_room()
    h = box(4.6, 2.8, 5.0, 3.2)
    d = visplan.edr_placements(env, SMALL, g, h, resolution=0.1)
    assert d.overlap == [] and d.confusable.is_empty
    _, outer_g = visplan.partial_visibility_bounds(env, SMALL, g, resolution=0.1)
    _, outer_h = visplan.partial_visibility_bounds(env, SMALL, h, resolution=0.1)
    assert d.recognizable.difference(outer_g.intersection(outer_h)).area < 1e-6
    assert d.recognizable.area > 0.5 * d.recognizable_outer.area


def test_finer_cells_grow_the_inner_bound_and_shrink_the_outer(
    small_result: visplan.EDRPlacements,
) -> None:
    env, g, h = small_room()
    fine = visplan.edr_placements(env, SMALL, g, h, resolution=0.05)
    coarse = small_result
    assert coarse.recognizable.difference(fine.recognizable).area < 1e-6
    assert fine.recognizable_outer.difference(coarse.recognizable_outer).area < 1e-6
    gap_coarse = coarse.recognizable_outer.area - coarse.recognizable.area
    gap_fine = fine.recognizable_outer.area - fine.recognizable.area
    assert gap_fine < gap_coarse


def test_cells_are_refined_where_the_non_overlap_part_is_short() -> None:
    # Near the top of G the left edge keeps only y in [q_y - 0.15, 1.95] outside the overlap
    # with H: at q_y = 2 that is 0.1 m, as long as a 0.1 m cell. From the west only the left
    # edges are seen, so (0.5, 1.9) is certified only once those cells are split.
    env, _, _ = small_room()
    g, h = box(5.45, 1.6, 5.85, 2.0), box(5.45, 2.1, 5.85, 2.5)
    p = (0.5, 1.9)
    rng = np.random.default_rng(5)
    oracles = [PlacementOracle(env, SMALL, q, h) for q in placements(g, 4, rng)]
    oracles += [PlacementOracle(env, SMALL, q, g) for q in placements(h, 4, rng)]
    assert all(o.classify(p)[1] for o in oracles)
    rec = visplan.recognizable_placements(env, SMALL, g, h, resolution=0.1)
    assert rec.covers(Point(p))


def test_mixed_point_and_polygon() -> None:
    env, g, _ = small_room()
    h = (3.8, 2.3)
    d = visplan.edr_placements(env, SMALL, g, h, resolution=0.1)
    assert not d.exact and d.recognizable.area > 0.5
    assert len(d.samples_failure) == 1
    assert d.recognizable.intersection(d.confusable).area < 1e-9


# -- errors -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("goal", "failure", "match"),
    [
        (box(3.6, 1.6, 4.0, 2.0), box(3.8, 1.8, 4.2, 2.2), "overlap"),
        ((3.8, 1.8), (3.8, 1.8), "same point"),
        (box(3.6, 1.6, 4.0, 2.0), (3.8, 1.8), "inside"),
        (box(3.6, 1.6, 4.0, 2.0), box(1.6, 1.1, 1.9, 1.5), "obstacle"),
        (box(3.6, 1.6, 4.0, 2.0), (5.95, 2.0), "boundary"),
        ([[0, 0], [1, 1]], (3.8, 1.8), "goal"),
    ],
)
def test_bad_regions_raise_scene_errors(goal, failure, match: str) -> None:  # type: ignore[no-untyped-def]
    env, _, _ = small_room()
    with pytest.raises(SceneError, match=match):
        visplan.edr_placements(env, SMALL, goal, failure)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"resolution": 0.0}, "resolution"),
        ({"resolution": float("nan")}, "resolution"),
        ({"resolution": "fine"}, "resolution"),
        ({"angle_tolerance": -1.0}, "angle_tolerance"),
        ({"angle_tolerance": 2.0}, "angle_tolerance"),
        ({"angle_tolerance": float("nan")}, "angle_tolerance"),
    ],
)
def test_bad_parameters_raise_scene_errors(kwargs, match: str) -> None:  # type: ignore[no-untyped-def]
    env, g, h = small_room()
    with pytest.raises(SceneError, match=match):
        visplan.recognizable_placements(env, SMALL, g, h, **kwargs)


def test_bad_env_and_target() -> None:
    env, g, h = small_room()
    with pytest.raises(SceneError, match="env"):
        visplan.confusable_placements("lab", SMALL, g, h)
    with pytest.raises(SceneError, match="target"):
        visplan.recognizable_placements(env, [[0, 0], [1, 1], [2, 2]], g, h)


# -- command line -------------------------------------------------------------------------------


def test_cli_writes_geojson_and_a_picture(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "edr.geojson"
    args = ["edr", "cornell_lab", "--target-polygon", SQ_TEXT, "--goal", "doorway"]
    args += ["--failure", "beside-door", "--resolution", "0.15"]
    assert main([*args, "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "recognizable" in printed and "confusable" in printed
    doc = json.loads(out.read_text())
    names = {f["properties"]["name"]: f for f in doc["features"]}
    assert {"recognizable", "recognizable_outer", "confusable", "overlap"} <= set(names)
    # Coarse cells (half an edge) certify little; the bound is still there.
    assert names["recognizable"]["properties"]["area_m2"] > 0.2
    assert names["recognizable"]["properties"]["bound"] == "inner"
    png = tmp_path / "edr.png"
    assert main([*args, "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--goal", "doorway", "--failure", "nowhere"], "nowhere"),
        (["--goal", "doorway", "--failure", "doorway"], "overlap"),
        (["--goal", "doorway", "--failure", "beside-door", "-o", "x.txt"], "output"),
    ],
)
def test_cli_errors_without_tracebacks(extra, match: str, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["edr", "cornell_lab", "--target-polygon", SQ_TEXT, *extra]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


@pytest.mark.slow
def test_lab_recognizable_points_see_nonoverlap_everywhere_in_goal_and_failure() -> None:
    scene = visplan.load_scene("cornell_lab")
    env, g, h = scene.environment, scene.region("doorway"), scene.region("beside-door")
    d = visplan.edr_placements(env, SMALL, g, h)
    assert d.recognizable.area > 5.0
    rng = np.random.default_rng(11)
    everywhere = [PlacementOracle(env, SMALL, q, h) for q in placements(g, 4, rng)]
    everywhere += [PlacementOracle(env, SMALL, q, g) for q in placements(h, 4, rng)]
    for p in points_in(d.recognizable, 20, rng, 0.02):
        assert all(o.classify(p)[1] for o in everywhere), p
    sampled = [PlacementOracle(env, SMALL, q, h, 400) for q in d.samples_goal]
    sampled += [PlacementOracle(env, SMALL, q, g, 400) for q in d.samples_failure]
    for p in points_in(d.confusable, 15, rng, 0.003):
        assert any(seen and not good for seen, good in (o.classify(p) for o in sampled)), p

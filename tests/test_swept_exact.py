"""The exact partial visibility region over a goal (paper 3.2.2-3.2.3), against independent oracles.

Oracles: the shadow-casting point oracle (``oracles_partial.sees_partially``) at sampled goal
placements, a witness placement checked in exact rational arithmetic
(``oracles_exact.exact_sees_part``), the certified inner and the outer bound of
``partial_visibility_bounds`` (inner within exact within outer), and hand-made scenes whose
answer is known.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from oracles_exact import exact_sees_part, random_swept_scene
from oracles_partial import sees_partially
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

import visplan
from visplan.errors import SceneError
from visplan.geometry import polygons_of
from visplan.minkowski import minkowski_sum
from visplan.swept_exact import (
    ExactSweptPartial,
    hidden_placements,
    sees_throughout,
    swept_partial_visibility,
    swept_partial_visibility_details,
)

_A = np.linspace(0.0, 2.0 * np.pi, 5, endpoint=False) + 0.3
PENTAGON = Polygon(np.column_stack([0.5 * np.cos(_A), 0.5 * np.sin(_A)]))


def moving_shadow_scene() -> tuple[visplan.Environment, Polygon]:
    """A thin column in front of a goal: the column's shadow has a free apex that traces
    conic arcs as the (wider) pentagon translates (paper 3.2.2)."""
    env = visplan.Environment(
        [[0, 0], [10, 0], [10, 6], [0, 6]],
        [box(4.0, 2.8, 4.3, 3.1), box(6.5, 0.5, 7.0, 1.5)],
    )
    return env, box(1.0, 2.4, 2.0, 3.6)


def _points_in(geom: BaseGeometry, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    if geom.is_empty:
        return []
    x0, y0, x1, y1 = geom.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(400 * n, 2))
    ok = shapely.contains_xy(geom, pts[:, 0], pts[:, 1])
    return list(pts[ok][:n])


def _goal_samples(goal: Polygon, rng: np.random.Generator, n: int = 8) -> list[np.ndarray]:
    ring = np.asarray(goal.exterior.coords)[:-1]
    mids = 0.5 * (ring + np.roll(ring, -1, axis=0))
    return [*ring, *mids, *_points_in(goal, n, rng)]


def _near_arcs(ex: ExactSweptPartial) -> BaseGeometry:
    """Where the conservative region may miss exact points: within ``2 * tolerance`` of the
    candidate conic arcs. The band cut away is checked to be thin: it lies within
    ``tolerance`` of the merged faces' boundary, and its area is at most a strip of half-width
    ``tolerance`` along that boundary."""
    if not ex.candidates:
        return Polygon()
    assert ex.band.difference(ex.merged.boundary.buffer(1.01 * ex.tolerance)).area <= 1e-12
    strip = 2.0 * ex.tolerance * ex.merged.boundary.length
    assert ex.band.area <= strip
    lines = [LineString(a.polyline(ex.tolerance)) for a in ex.candidates]
    return shapely.union_all([ex.band, *[ln.buffer(2.0 * ex.tolerance) for ln in lines]])


def sampled_outer(env: visplan.Environment, body: Polygon, goal: Polygon) -> BaseGeometry:
    """An outer bound by the definition: the stationary regions at a grid of goal placements."""
    x0, y0, x1, y1 = goal.bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, 5), np.linspace(y0, y1, 5))
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    grid = grid[shapely.covers(goal, shapely.points(grid))]
    ring = np.asarray(goal.exterior.coords)[:-1]
    out: BaseGeometry = env.free_space
    for g in np.vstack([grid, ring]):
        out = out.intersection(visplan.partial_visibility(env, affinity.translate(body, *g)))
    return out.difference(minkowski_sum(body, goal))


def check_scene(
    env: visplan.Environment,
    body: Polygon,
    goal: Polygon,
    seed: int,
    n_points: int = 8,
    bounds_resolution: float | None = None,
) -> dict[str, int]:
    """Every claim of the exact region on one scene, against the oracles; returns counts."""
    rng = np.random.default_rng(seed)
    ex = swept_partial_visibility_details(env, body, goal)
    scale2 = env.scale**2
    outer = sampled_outer(env, body, goal)
    assert ex.region.difference(outer).area <= 1e-9 * scale2, seed
    assert ex.region.difference(ex.merged).area <= 1e-9 * scale2
    certain: BaseGeometry = Polygon()
    if bounds_resolution is not None:
        # Nesting: inner within exact (but for the band along arcs), exact within outer.
        b = visplan.partial_visibility_bounds_details(env, body, goal, resolution=bounds_resolution)
        assert ex.region.difference(b.outer).area <= 1e-9 * scale2, seed
        missed = b.inner.difference(ex.region)
        if ex.arcs:
            missed = missed.difference(_near_arcs(ex))
        assert missed.area <= 1e-9 * scale2, (seed, missed.area)
        certain = b.inner
    placed = [affinity.translate(body, g[0], g[1]) for g in _goal_samples(goal, rng)]
    near = ex.merged.boundary.buffer(3.0 * ex.tolerance)
    counts = {"inside": 0, "outside": 0, "witness": 0}
    inside_pts = _points_in(ex.region.difference(certain), n_points, rng)
    # Most interesting: near the region's boundary, where the swept shadows end.
    inside_pts += _points_in(ex.region.intersection(near.buffer(0.2)), n_points, rng)
    for p in inside_pts:
        assert all(sees_partially(env, a, (p[0], p[1])) for a in placed), (seed, tuple(p))
        counts["inside"] += 1
    # Outside, yet seeing the target from the goal's corners and edge midpoints (the frame).
    outside_pts = _points_in(ex.frame.difference(ex.merged).difference(near), n_points, rng)
    # And anywhere in the swept shadows.
    elsewhere = env.free_space.difference(ex.swept).difference(ex.merged).difference(near)
    outside_pts += _points_in(elsewhere, n_points // 2, rng)
    for p in outside_pts:
        if any(not sees_partially(env, a, (p[0], p[1])) for a in placed):
            counts["outside"] += 1
            continue
        # Sampling found no hiding placement: the witness must hide the target exactly.
        hidden = hidden_placements(env, body, goal, p)
        assert not hidden.is_empty, (seed, tuple(p))
        w = hidden.representative_point()
        assert goal.covers(w)
        assert not exact_sees_part(env, affinity.translate(body, w.x, w.y), (p[0], p[1])), (
            seed,
            tuple(p),
        )
        counts["witness"] += 1
    return counts


def _scenes(seeds: range) -> list[tuple[int, tuple]]:
    out = []
    for s in seeds:
        sc = random_swept_scene(s)
        if sc is not None:
            out.append((s, sc))
    return out


def test_random_scenes_fast() -> None:
    total = {"inside": 0, "outside": 0, "witness": 0}
    # Seeds whose bounds are quick to compute at half the goal's width (some scenes take minutes).
    for seed, (env, body, goal) in _scenes(range(1000, 1012)):
        if seed in (1007, 1010):
            continue
        r = max(goal.bounds[2] - goal.bounds[0], 0.2) / 2
        for k, v in check_scene(env, body, goal, seed, bounds_resolution=r).items():
            total[k] += v
    assert total["inside"] > 100 and total["outside"] + total["witness"] > 30, total


@pytest.mark.slow
def test_random_scenes_200() -> None:
    scenes = _scenes(range(2000, 2215))[:200]
    assert len(scenes) == 200
    total = {"inside": 0, "outside": 0, "witness": 0}
    for seed, (env, body, goal) in scenes:
        for k, v in check_scene(env, body, goal, seed, n_points=6).items():
            total[k] += v
    assert total["inside"] > 500 and total["outside"] + total["witness"] > 200, total


@pytest.fixture(scope="module")
def moving() -> tuple:
    env, goal = moving_shadow_scene()
    return env, goal, swept_partial_visibility_details(env, PENTAGON, goal)


def test_moving_shadow_nests_between_bounds_at_three_resolutions(moving: tuple) -> None:
    env, goal, ex = moving
    assert len(ex.arcs) >= 2
    band = _near_arcs(ex)
    for r in (0.4, 0.2, 0.1):
        b = visplan.partial_visibility_bounds_details(env, PENTAGON, goal, resolution=r)
        assert ex.region.difference(b.outer).area < 1e-9
        assert b.inner.difference(ex.region).difference(band).area < 1e-9
        # Strictly between: the exact region improves on both bounds here.
        assert b.inner.area < ex.region.area < b.outer.area


def test_moving_shadow_points_against_the_oracle(moving: tuple) -> None:
    env, goal, _ex = moving
    counts = check_scene(env, PENTAGON, goal, seed=7, n_points=25)
    assert counts["inside"] >= 25 and counts["outside"] + counts["witness"] >= 20


def test_arcs_are_conics_on_the_boundary_and_the_region_stays_inside(moving: tuple) -> None:
    env, goal, ex = moving
    for arc in ex.arcs:
        t = np.linspace(arc.t0, arc.t1, 401)[1:-1]
        pts = arc.point(t)
        # The stated coefficients describe the arc (relative to their size).
        size = np.abs(np.asarray(arc.coefficients)).max() * env.scale**2
        assert np.abs(arc.residual(pts)).max() < 1e-9 * size
        # Each point of the arc is where two rays meet: through w1 from a_i + g(t), and through
        # w2 from a_j + g(t).
        g = arc.goal_edge[0] + t[:, None] * (arc.goal_edge[1] - arc.goal_edge[0])
        for w, a in zip(arc.pivots, arc.body_vertices, strict=True):
            u, v = w - (a + g), pts - w
            assert np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).max() < 1e-9
            assert ((u * v).sum(axis=1) > 0).all()  # beyond the pivot
        # The polyline keeps its tolerance against a dense sampling of the arc.
        line = LineString(arc.polyline(ex.tolerance))
        dense = np.linspace(arc.t0, arc.t1, 4001)
        assert max(line.distance(Point(q)) for q in arc.point(dense)) <= ex.tolerance
        # The exact description is the boundary: every point of a reported arc lies within the
        # chord tolerance of the merged faces' boundary.
        dist = shapely.distance(ex.merged.boundary, shapely.points(pts))
        assert dist.max() <= ex.tolerance
    # Conservative: the region's points next to the arcs pass the exact per-placement test.
    rng = np.random.default_rng(11)
    lines = shapely.union_all([LineString(a.polyline(ex.tolerance)) for a in ex.arcs])
    for p in _points_in(ex.region.intersection(lines.buffer(3 * ex.tolerance)), 40, rng):
        hidden = hidden_placements(env, PENTAGON, goal, p)
        assert hidden.buffer(-1e-7 * env.scale).is_empty, (tuple(p), hidden.area)


def test_no_obstacles_gives_free_space_minus_the_sweep() -> None:
    env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]], [])
    goal = box(2.0, 1.5, 3.0, 2.5)
    region = swept_partial_visibility(env, PENTAGON, goal)
    expected = env.free_space.difference(minkowski_sum(PENTAGON, goal))
    assert region.symmetric_difference(expected).area < 1e-9


def test_a_wall_between_hides_a_known_region() -> None:
    """A wall across the room with one gap, the goal above it. From a placement below, the part
    of the room beyond the gap that it sees is convex (two wedges through the gap's ends), so
    the placements of a convex target that it sees form a convex set: the placement sees the
    target everywhere in a convex goal iff it does so at the goal's corners. That is decided
    in exact arithmetic, on random points below the wall."""
    env = visplan.Environment(
        [[0, 0], [8, 0], [8, 6], [0, 6]], [box(0, 2.9, 3.8, 3.1), box(4.2, 2.9, 8, 3.1)]
    )
    body = box(-0.1, -0.1, 0.1, 0.1)
    goal = box(3.9, 4.0, 4.1, 4.2)
    region = swept_partial_visibility(env, body, goal)
    below = box(0, 0, 8, 2.9)
    # Brute force on a grid below the wall, with the exact oracle at the goal's corners and
    # centre: a point below sees the target everywhere iff it does so at the extreme placements
    # (the target's view through the gap shrinks monotonically towards the goal's corners).
    rng = np.random.default_rng(5)
    placements = [np.array(c) for c in goal.exterior.coords[:-1]]
    for p in _points_in(below, 60, rng):
        near = region.boundary.distance(Point(p)) < 1e-3
        if near:
            continue
        truth = all(
            exact_sees_part(env, affinity.translate(body, g[0], g[1]), (p[0], p[1]))
            for g in placements
        )
        assert region.covers(Point(p)) == truth, tuple(p)


def test_sees_throughout_and_hidden_placements_agree() -> None:
    env, goal = moving_shadow_scene()
    inside = (1.5, 0.5)
    behind = (5.0, 3.0)
    assert sees_throughout(env, PENTAGON, goal, inside)
    assert hidden_placements(env, PENTAGON, goal, inside).is_empty
    assert not sees_throughout(env, PENTAGON, goal, behind)
    hidden = hidden_placements(env, PENTAGON, goal, behind)
    assert hidden.area > 0.0
    w = hidden.representative_point()
    assert not exact_sees_part(env, affinity.translate(PENTAGON, w.x, w.y), behind)
    # Inside the swept area there is nothing to see from.
    assert not sees_throughout(env, PENTAGON, goal, (1.5, 3.0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tolerance": 0.0}, r"tolerance: must be a finite number in \[.*\] m"),
        ({"tolerance": 1e-12}, r"tolerance: must be a finite number in \[.*\] m"),
        ({"tolerance": 1e6}, r"tolerance: must be a finite number in \[.*\] m"),
        ({"tolerance": float("nan")}, "tolerance: must be a finite number"),
        ({"tolerance": "1mm"}, r"tolerance: expected a number \[m\]"),
    ],
)
def test_bad_tolerance(kwargs: dict, message: str) -> None:
    env, goal = moving_shadow_scene()
    with pytest.raises(SceneError, match=message):
        swept_partial_visibility(env, PENTAGON, goal, **kwargs)


def test_bad_scenes_are_reported() -> None:
    env, goal = moving_shadow_scene()
    with pytest.raises(SceneError, match="overlaps an obstacle"):
        swept_partial_visibility(env, PENTAGON, box(3.0, 2.5, 4.5, 3.5))
    with pytest.raises(SceneError, match="leaves the boundary"):
        swept_partial_visibility(env, PENTAGON, box(-1.0, 2.5, 1.0, 3.5))
    holed = Polygon(box(1, 1, 3, 3).exterior.coords, [box(1.8, 1.8, 2.2, 2.2).exterior.coords])
    with pytest.raises(SceneError, match=r"goal: .*holes"):
        swept_partial_visibility(env, box(-0.05, -0.05, 0.05, 0.05), holed)
    with pytest.raises(SceneError, match=r"env: expected a visplan\.Environment"):
        swept_partial_visibility("room", PENTAGON, goal)  # type: ignore[arg-type]
    with pytest.raises(SceneError, match="goal"):
        swept_partial_visibility(env, PENTAGON, [[0, 0], [1, 1]])
    with pytest.raises(SceneError, match="p: expected a placement"):
        hidden_placements(env, PENTAGON, goal, (4.1, 2.9))
    with pytest.raises(SceneError, match="p: expected a placement"):
        hidden_placements(env, PENTAGON, goal, 3.0)
    with pytest.raises(SceneError, match="p: expected a placement"):
        sees_throughout(env, PENTAGON, goal, ("a", "b"))


def test_region_parts_are_valid_polygons(moving: tuple) -> None:
    _env, _goal, ex = moving
    for part in polygons_of(ex.region):
        assert part.is_valid and part.area > 0.0

"""Complete visibility over goals that are not convex (paper 3.1.2, goal_pieces="convex").

The oracle (tests/oracles_notch.py) decides from the definition, without cutting the goal into
pieces and without shadows: a sensor at p sees the target wherever it is in the goal iff every
segment from p to the swept hull S = CH(A) (+) G is clear, i.e. S is free and every triangle
conv(p, e) over the edges e of S is; where floating point and the region disagree, exact
rational areas judge. A second oracle samples goal positions g and checks the view of
CH(A) + g directly (tests/oracles.py). The paper's hull rule must nest inside the exact region.
"""

from __future__ import annotations

import importlib
import json
import math

import numpy as np
import pytest
import shapely
from oracles import sees_completely
from oracles_notch import sees_throughout, sees_throughout_exact, swept_outline
from scenes_notch import notch_scene
from shapely import affinity
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.cli import main
from visplan.complete_visibility import (
    GOAL_PIECES,
    complete_visibility_details,
    goal_visibility,
    piece_hulls,
    swept_hull,
)
from visplan.convex_pieces import convex_pieces, is_convex, reflex_vertices
from visplan.errors import SceneError
from visplan.placement import plan_viewpoint
from visplan.testing import random_polygon

cv = importlib.import_module("visplan.complete_visibility")

FAST_SEEDS = range(30)
SLOW_SEEDS = range(30, 240)  # with the fast ones: 240 random scenes


def _samples(rng: np.random.Generator, env: visplan.Environment, region, n: int = 250):
    """Uniform points in the room, and points just beside the region's boundary."""
    x0, y0, x1, y1 = env.bounds
    pts = [np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])]
    if not region.is_empty:
        line = region.boundary
        at = shapely.line_interpolate_point(line, rng.uniform(0, line.length, n))
        off = rng.normal(0.0, 0.02, (n, 2))
        pts.append(shapely.get_coordinates(at) + off)
    return np.concatenate(pts)


def _check_against_oracle(seed: int) -> tuple[int, int]:
    """The exact region against the sweep oracle at sampled points: (checked, disagreements
    the exact judge settled for the region)."""
    env, body, goal, sweep = notch_scene(seed)
    region = visplan.complete_visibility(env, body, goal, goal_pieces="convex")
    rng = np.random.default_rng(10_000 + seed)
    pts = _samples(rng, env, region)
    P = shapely.points(pts)
    far = shapely.distance(region.boundary, P) > 1e-6 * env.scale
    got = shapely.covers(region, P)
    want = sees_throughout(env, sweep, pts)
    settled = 0
    for k in np.flatnonzero(far & (got != want)):
        exact = sees_throughout_exact(env, sweep, (float(pts[k, 0]), float(pts[k, 1])))
        assert exact == got[k], (
            f"seed {seed}: at {pts[k].tolist()} the region says {bool(got[k])}, "
            f"the exact oracle {exact}"
        )
        settled += 1
    return int(far.sum()), settled


@pytest.mark.parametrize("seed", FAST_SEEDS)
def test_exact_region_agrees_with_the_sweep_oracle(seed):
    checked, _ = _check_against_oracle(seed)
    assert checked > 300


@pytest.mark.slow
@pytest.mark.parametrize("seed", SLOW_SEEDS)
def test_exact_region_agrees_with_the_sweep_oracle_many_scenes(seed):
    checked, _ = _check_against_oracle(seed)
    assert checked > 300


def _goal_positions(rng: np.random.Generator, goal: Polygon, n: int) -> np.ndarray:
    """The goal's vertices and random points in it."""
    out = [np.asarray(goal.exterior.coords)[:-1]]
    x0, y0, x1, y1 = goal.bounds
    while sum(len(o) for o in out) < n:
        c = np.column_stack([rng.uniform(x0, x1, 4 * n), rng.uniform(y0, y1, 4 * n)])
        out.append(c[shapely.covers(goal, shapely.points(c))][:n])
    return np.concatenate(out)[:n]


@pytest.mark.parametrize("seed", range(0, 40, 2))
def test_every_placement_sees_the_target_at_sampled_goal_positions(seed):
    """The definition itself: from a placement of the region the target's hull CH(A) + g is
    completely visible for every sampled g in the goal (and the hull rule misses some)."""
    env, body, goal, _ = notch_scene(seed)
    region = visplan.complete_visibility(env, body, goal, goal_pieces="convex")
    rng = np.random.default_rng(seed)
    pts = _samples(rng, env, region, 150)
    P = shapely.points(pts)
    inside = pts[shapely.contains(region, P) & (shapely.distance(region.boundary, P) > 1e-6)]
    hull = body.convex_hull
    for g in _goal_positions(rng, goal, 25):
        k = affinity.translate(hull, float(g[0]), float(g[1]))
        assert sees_completely(env, k, inside).all(), (seed, g.tolist())


@pytest.mark.parametrize("seed", FAST_SEEDS)
def test_hull_rule_nests_inside_the_exact_region(seed):
    env, body, goal, sweep = notch_scene(seed)
    exact = visplan.complete_visibility(env, body, goal, goal_pieces="convex")
    paper = visplan.complete_visibility(env, body, goal)
    tol = 1e-9 * env.scale**2
    assert paper.difference(exact).area <= tol
    assert exact.intersection(sweep).area <= tol
    assert exact.difference(env.free_space).area <= tol
    # Never smaller than the hull rule, and the point of it: larger in most of these scenes.
    assert exact.area >= paper.area - tol


def test_the_exact_region_is_larger_in_most_random_scenes():
    larger = empty_paper = 0
    for seed in FAST_SEEDS:
        env, body, goal, _ = notch_scene(seed)
        exact = visplan.complete_visibility(env, body, goal, goal_pieces="convex")
        paper = visplan.complete_visibility(env, body, goal)
        larger += exact.area > paper.area + 1e-6
        empty_paper += paper.is_empty and not exact.is_empty
    assert larger >= 20 and empty_paper >= 5


@pytest.mark.parametrize("seed", range(0, 40, 3))
def test_any_convex_cover_of_the_goal_gives_the_same_region(seed):
    """The region is a property of the goal, not of how it is cut: the triangles of a
    triangulation, and a cover by overlapping convex pieces, give the same set."""
    env, body, goal, _ = notch_scene(seed)
    region = visplan.complete_visibility(env, body, goal, goal_pieces="convex")
    tris = list(shapely.get_parts(shapely.constrained_delaunay_triangles(goal)))
    # A cover whose pieces overlap: the Hertel-Mehlhorn pieces and the triangles together.
    for cover in (tris, convex_pieces(goal) + tris):
        hulls = tuple(swept_hull(body, part) for part in cover)
        other = cv._region(env, hulls)[0]
        sym = region.symmetric_difference(other).area
        assert sym <= 1e-7 * env.scale**2, (seed, sym)


@pytest.mark.parametrize("seed", range(12))
def test_a_convex_goal_is_one_and_the_same_computation(seed):
    rng = np.random.default_rng(seed)
    env, body, _, _ = notch_scene(seed)
    c = env.free_space.representative_point()
    goal = random_polygon(rng, (c.x, c.y), 0.05, 5, convex=True)
    for rotating in (False, True):
        try:
            a = visplan.complete_visibility(env, body, goal, rotating=rotating)
        except SceneError:  # the sweep meets an obstacle: refused under both rules
            with pytest.raises(SceneError):
                visplan.complete_visibility(
                    env, body, goal, rotating=rotating, goal_pieces="convex"
                )
            continue
        b = visplan.complete_visibility(env, body, goal, rotating=rotating, goal_pieces="convex")
        assert a.equals(b) or (a.is_empty and b.is_empty)


def test_known_answer_without_obstacles():
    """No obstacles, a convex room: every placement outside the sweep sees it all (exact), and
    the hull rule keeps off the sweep's whole hull."""
    env = visplan.Environment(box(0, 0, 10, 8), [])
    body = box(-0.2, -0.2, 0.2, 0.2)
    goal = Polygon([(2, 2), (7, 2), (7, 3), (3, 3), (3, 6), (2, 6)])
    sweep = box(1.8, 1.8, 7.2, 3.2).union(box(1.8, 1.8, 3.2, 6.2))
    exact = visplan.complete_visibility(env, body, goal, goal_pieces="convex")
    paper = visplan.complete_visibility(env, body, goal)
    assert exact.area == pytest.approx(80.0 - sweep.area, abs=1e-9)
    assert paper.area == pytest.approx(80.0 - sweep.convex_hull.area, abs=1e-9)
    assert exact.contains(Point(4, 4)) and not paper.contains(Point(4, 4))


def test_known_answer_an_obstacle_in_the_notch():
    """A post in the notch of an L: the hull rule finds nothing; the exact region holds the
    notch's corner (it sees both arms) but not the point behind the post from the long arm's
    end (the post hides part of the short arm from there)."""
    env = visplan.Environment(box(0, 0, 10, 10), [box(3.5, 3.5, 4, 4)])
    goal = Polygon([(1, 1), (6, 1), (6, 2), (2, 2), (2, 6), (1, 6)])
    dot = box(-0.1, -0.1, 0.1, 0.1)
    assert visplan.complete_visibility(env, dot, goal).is_empty
    exact = visplan.complete_visibility(env, dot, goal, goal_pieces="convex")
    assert exact.contains(Point(2.5, 2.5))
    # From (5, 5) the post lies between the sensor and the corner (2.1, 2.1) of the sweep.
    seg = shapely.geometry.LineString([(5, 5), (1.9, 1.9)])
    assert seg.crosses(box(3.5, 3.5, 4, 4))
    assert not exact.contains(Point(5, 5))


@pytest.mark.parametrize(
    "seed", [*range(0, 40, 8), *(pytest.param(s, marks=pytest.mark.slow) for s in range(40, 80))]
)
def test_rotating_target_between_disc_bounds(seed):
    """A rotating target is the disc it sweeps: seen throughout over a disc just larger than the
    polygonised one => in the region => sees a disc just smaller at each sampled g."""
    env, body, goal, _ = notch_scene(seed)
    while True:
        try:
            region = visplan.complete_visibility(
                env, body, goal, rotating=True, goal_pieces="convex"
            )
            break
        except SceneError:  # the turning body meets an obstacle: both rules refuse; shrink it
            with pytest.raises(SceneError):
                visplan.complete_visibility(env, body, goal, rotating=True)
            body = affinity.scale(body, 0.5, 0.5, origin=(0, 0))
    paper = visplan.complete_visibility(env, body, goal, rotating=True)
    assert paper.difference(region).area <= 1e-9 * env.scale**2
    r = float(np.max(np.hypot(*np.asarray(body.exterior.coords).T)))
    n = 64
    ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    circle = np.column_stack([np.cos(ang), np.sin(ang)])
    inner = Polygon(r * circle)
    # Outside the polygonised disc, which reaches at most r * (1 + ARC_TOLERANCE).
    outer = Polygon(r * (1 + cv.ARC_TOLERANCE) * 1.001 / math.cos(math.pi / n) * circle)
    rng = np.random.default_rng(seed)
    pts = _samples(rng, env, region, 150)
    P = shapely.points(pts)
    far = shapely.distance(region.boundary, P) > 1e-6 * env.scale
    got = shapely.contains(region, P)
    outer_sweep = swept_outline(outer, goal)
    if not shapely.relate_pattern(outer_sweep, env.obstacle_union, "T********"):
        assert not (far & sees_throughout(env, outer_sweep, pts) & ~got).any()
    inside = pts[far & got]
    for g in _goal_positions(rng, goal, 12):
        disc = affinity.translate(inner, float(g[0]), float(g[1]))
        assert sees_completely(env, disc, inside).all()


def test_stationary_target_keeps_its_hull():
    """The convention (docs/architecture.md): a stationary target is seen as its hull,
    notches included, whatever the goal rule (there is no goal): a post in the notch of an
    L-shaped target hides it."""
    env = visplan.Environment(box(0, 0, 10, 10), [box(3.5, 3.5, 4, 4)])
    ell = Polygon([(1, 1), (6, 1), (6, 2), (2, 2), (2, 6), (1, 6)])
    for rule in GOAL_PIECES:
        assert visplan.complete_visibility(env, ell, goal_pieces=rule).is_empty
    env2 = visplan.Environment(box(0, 0, 10, 10), [box(7, 7, 8, 8)])
    a = visplan.complete_visibility(env2, ell)
    b = visplan.complete_visibility(env2, ell.convex_hull)
    assert a.symmetric_difference(b).area < 1e-9


@pytest.mark.parametrize("seed", range(0, 40, 3))
def test_goal_visibility_sees_every_point_of_the_goal(seed):
    """A goal watched as floor: exactly the placements from which every point of it is seen
    (the sweep oracle with S = G); the hull rule is complete_visibility of the goal."""
    env, _, goal, _ = notch_scene(seed)
    region = goal_visibility(env, goal, goal_pieces="convex")
    assert goal_visibility(env, goal).equals(visplan.complete_visibility(env, goal))
    rng = np.random.default_rng(seed)
    pts = _samples(rng, env, region, 150)
    P = shapely.points(pts)
    far = shapely.distance(region.boundary, P) > 1e-6 * env.scale
    got = shapely.covers(region, P)
    want = sees_throughout(env, goal, pts)
    for k in np.flatnonzero(far & (got != want)):
        assert sees_throughout_exact(env, goal, tuple(pts[k])) == got[k]


def test_details_name_the_pieces():
    env, body, goal, sweep = notch_scene(3)
    d = complete_visibility_details(env, body, goal, goal_pieces="convex")
    assert len(d.piece_hulls) == len(convex_pieces(goal)) > 1
    assert d.region.equals(visplan.complete_visibility(env, body, goal, goal_pieces="convex"))
    assert shapely.union_all(d.piece_hulls).symmetric_difference(sweep).area < 1e-9
    assert d.hull.equals(swept_hull(body, goal))
    # Shadows, region and pieces do not overlap.
    assert d.shadows.intersection(d.region).area < 1e-9
    paper = complete_visibility_details(env, body, goal)
    assert paper.piece_hulls == (paper.hull,)
    assert len(piece_hulls(body, goal, goal_pieces="convex")) == len(d.piece_hulls)


def test_goal_pieces_is_checked():
    env, body, goal, _ = notch_scene(1)
    for bad in ("exact", "", None, 1, "HULL"):
        with pytest.raises(SceneError, match="goal_pieces"):
            visplan.complete_visibility(env, body, goal, goal_pieces=bad)
        with pytest.raises(SceneError, match="goal_pieces"):
            goal_visibility(env, goal, goal_pieces=bad)
    with pytest.raises(SceneError, match="goal_pieces"):
        plan_viewpoint(
            env,
            goal,
            (0.5, 0.5, 0),
            robot_radius=0.2,
            position_uncertainty=0.1,
            goal_pieces="bogus",
        )


# -- the planner and the command line -----------------------------------------------------------

NOTCH_ENV = visplan.Environment(box(0, 0, 10, 10), [box(3.5, 3.5, 4, 4), box(6, 6, 8, 8)])
ELL = Polygon([(1, 1), (6, 1), (6, 2), (2, 2), (2, 6), (1, 6)])


@pytest.mark.parametrize("target", [None, box(-0.1, -0.1, 0.1, 0.1)])
def test_plan_viewpoint_watches_any_goal(target):
    kw = dict(robot_radius=0.2, position_uncertainty=0.1, target=target, use_ompl=False)
    paper = plan_viewpoint(NOTCH_ENV, ELL, (9, 3, 0), **kw)
    assert paper.failure == "region-empty"
    plan = plan_viewpoint(NOTCH_ENV, ELL, (9, 3, 0), goal_pieces="convex", **kw)
    assert plan.reachable, plan.reason
    x, y, _ = plan.viewpoint
    # The oracle: from the viewpoint every point of the goal (or of the sweep) is seen...
    sweep = ELL if target is None else swept_outline(target, ELL)
    assert sees_throughout(NOTCH_ENV, sweep, np.array([[x, y]]))[0]
    # ... also from wherever within the position uncertainty the robot stops, and its disc
    # keeps off where the target goes.
    ring = np.array([[x + 0.1 * math.cos(t), y + 0.1 * math.sin(t)] for t in np.linspace(0, 6, 12)])
    assert sees_throughout(NOTCH_ENV, sweep, ring).all()
    assert Point(x, y).distance(sweep) >= 0.2 - 1e-9
    assert plan.target_hull.symmetric_difference(sweep).area < 1e-9


def test_region_command_takes_a_goal_of_any_shape(tmp_path, capsys):
    scene = tmp_path / "notch.yaml"
    scene.write_text(
        "name: notch\nboundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"
        "obstacles:\n  - {name: post, polygon: [[3.5, 3.5], [4, 3.5], [4, 4], [3.5, 4]]}\n"
        "regions:\n  ell: [[1, 1], [6, 1], [6, 2], [2, 2], [2, 6], [1, 6]]\n"
    )
    body = "-0.1,-0.1 0.1,-0.1 0.1,0.1 -0.1,0.1"
    ell = "1,1 6,1 6,2 2,2 2,6 1,6"
    out = tmp_path / "r.json"
    assert (
        main(
            [
                "region",
                str(scene),
                "--target-polygon",
                body,
                "--goal",
                "ell",
                "--goal-pieces",
                "convex",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "2 convex pieces" in text
    doc = json.loads(out.read_text())
    env = visplan.load_scene(str(scene)).environment
    exact = visplan.complete_visibility(env, box(-0.1, -0.1, 0.1, 0.1), ELL, goal_pieces="convex")
    assert doc["goal_pieces"] == "convex" and doc["n_pieces"] == 2
    assert doc["area_m2"] == pytest.approx(exact.area)
    assert main(["region", str(scene), "--target-polygon", body, "--goal-polygon", ell]) == 0
    text = capsys.readouterr().out
    assert "0.000 m^2" in text and "hull rule" in text
    geo = tmp_path / "r.geojson"
    assert (
        main(
            [
                "region",
                str(scene),
                "--target-polygon",
                body,
                "--goal-polygon",
                ell,
                "--goal-pieces",
                "convex",
                "-o",
                str(geo),
            ]
        )
        == 0
    )
    kinds = [f["properties"]["name"] for f in json.loads(geo.read_text())["features"]]
    assert kinds.count("piece_hull") == 2
    png = tmp_path / "r.png"
    assert (
        main(
            [
                "region",
                str(scene),
                "--target-polygon",
                body,
                "--goal",
                "ell",
                "--goal-pieces",
                "convex",
                "-o",
                str(png),
            ]
        )
        == 0
    )
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--goal-pieces", "convex"], "needs a goal"),
        (["--goal", "ell", "--goal-pieces", "convex", "--model", "partial"], "complete only"),
        (["--goal-polygon", "1,1 2,2 1,2 2,1"], "intersects itself"),
        (["--goal-polygon", "1,1 2,x 1,2"], "--goal-polygon"),
    ],
)
def test_region_command_refuses_bad_goal_options(tmp_path, capsys, extra, message):
    scene = tmp_path / "s.yaml"
    scene.write_text(
        "name: s\nboundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"
        "regions:\n  ell: [[1, 1], [6, 1], [6, 2], [2, 2], [2, 6], [1, 6]]\n"
    )
    body = "-0.1,-0.1 0.1,-0.1 0.1,0.1 -0.1,0.1"
    code = main(["region", str(scene), "--target-polygon", body, *extra])
    assert code == 2
    assert message in capsys.readouterr().err


def test_region_command_refuses_goal_pieces_choice(capsys):
    assert main(["region", "cornell_lab", "--target", "doorway", "--goal-pieces", "exact"]) == 2
    assert "invalid choice: 'exact'" in capsys.readouterr().err


# -- the convex pieces ------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(60))
def test_convex_pieces_partition_the_polygon(seed):
    rng = np.random.default_rng(seed)
    if seed % 3 == 0:
        poly = notch_scene(seed)[2]
    else:
        poly = Polygon()
        while not poly.is_valid or poly.is_empty:  # the generator's stars are not always simple
            poly = random_polygon(rng, (0, 0), 2.0, int(rng.integers(4, 40)), convex=False)
    pieces = convex_pieces(poly)
    r = len(reflex_vertices(poly))
    assert 1 <= len(pieces) <= 2 * r + 1
    assert all(is_convex(p) and p.exterior.is_ccw for p in pieces)
    assert sum(p.area for p in pieces) == pytest.approx(poly.area, rel=1e-12)
    assert shapely.union_all(pieces).symmetric_difference(poly).area < 1e-9 * poly.area
    verts = {tuple(v) for v in np.asarray(poly.exterior.coords)}
    assert all(tuple(v) in verts for p in pieces for v in np.asarray(p.exterior.coords))
    for i, p in enumerate(pieces):
        for q in pieces[i + 1 :]:
            assert p.intersection(q).area < 1e-12


def test_convex_pieces_of_simple_shapes():
    square = box(0, 0, 1, 1)
    assert convex_pieces(square)[0].equals(square)
    ell = [(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)]
    assert len(convex_pieces(ell)) == 2
    # Collinear vertices and a straight angle at a would-be diagonal's end.
    comb = [(0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (2, 1), (2, 0.5), (1, 0.5), (1, 1), (0, 1)]
    pieces = convex_pieces(comb)
    assert 2 <= len(pieces) <= 5 and sum(p.area for p in pieces) == pytest.approx(2.5)
    with pytest.raises(SceneError, match="goal: the polygon intersects itself"):
        convex_pieces([(0, 0), (1, 1), (1, 0), (0, 1)], "goal")

"""Complete visibility regions (paper 3.1): oracle agreement, invariants, known answers, the lab.

The oracle (tests/oracles.py) decides visibility point by point from the definition: a sensor
at p sees the convex target K completely iff conv({p} u K) stays inside the boundary and meets
no obstacle interior. It shares no code with the shadow construction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracles import sees_completely
from shapely.geometry import MultiPoint, Point, Polygon, box
from shapely.ops import unary_union

import visplan
from visplan.complete_visibility import ARC_TOLERANCE, swept_hull, swept_target
from visplan.environment import Environment
from visplan.errors import SceneError
from visplan.testing import random_environment, random_polygon

SIZE = (20.0, 15.0)


# -- random scenes --------------------------------------------------------------------------


def _scene(seed: int, *, target_radius: tuple[float, float] = (0.2, 1.0)):
    """A random room (rect or L), a target in its lower-left part, and 5 to 60 obstacles.

    Returns ``(env, target)``. random_environment raises SceneError for some seeds (a star
    polygon whose angles fall in a half circle is not simple), so derived seeds are tried.
    """
    rng = np.random.default_rng(seed)
    room = "L" if seed % 2 else "rect"
    c = (rng.uniform(2.0, 0.4 * SIZE[0]), rng.uniform(2.0, SIZE[1] - 2.0))
    convex = rng.random() < 0.6
    target = random_polygon(
        rng, c, rng.uniform(*target_radius), int(rng.integers(3, 8)), convex=convex
    )
    if not target.is_valid:
        target = target.convex_hull
    n_obstacles = int(rng.integers(5, 61))
    vertices = int(rng.integers(4, 11))
    for attempt in range(60):
        # Few-vertex star obstacles are often not simple; fall back to fewer of them.
        fraction = 0.4 if attempt < 20 else (0.15 if attempt < 40 else 0.0)
        try:
            env = random_environment(
                seed * 1000 + attempt,
                n_obstacles=n_obstacles,
                vertices_per_obstacle=vertices,
                room=room,
                size=SIZE,
                nonconvex_fraction=fraction,
                keep_clear=target,
            )
        except SceneError:
            continue
        return env, target
    raise AssertionError(f"no valid random environment for seed {seed}")


def _samples(rng: np.random.Generator, env: Environment, region, centre, n: int = 400):
    """Uniform points, points around the target, and points just off the region's vertices."""
    x0, y0, x1, y1 = env.bounds
    pts = [
        np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)]),
        np.asarray(centre) + rng.normal(0.0, 2.0, (n // 2, 2)),
    ]
    verts = shapely.get_coordinates(region.boundary) if not region.is_empty else np.zeros((0, 2))
    if len(verts):
        # 1e-4 of the scene size off each vertex: far enough to be decided, close enough that a
        # misplaced vertex shows.
        offs = rng.normal(0.0, 1.0, (len(verts), 2))
        offs *= 1e-4 * env.scale / np.hypot(offs[:, 0], offs[:, 1])[:, None]
        pts.append(verts + offs)
    return np.concatenate(pts)


def _assert_agrees(env: Environment, region, hull: Polygon, pts: np.ndarray) -> int:
    """Region membership equals the oracle at every point decided away from the boundary."""
    P = shapely.points(pts)
    truth = sees_completely(env, hull, pts)
    if region.is_empty:
        got = np.zeros(len(pts), dtype=bool)
        decided = np.ones(len(pts), dtype=bool)
    else:
        got = shapely.contains(region, P)
        decided = shapely.distance(region.boundary, P) > 1e-6 * env.scale
    wrong = decided & (got != truth)
    assert not wrong.any(), (
        f"{wrong.sum()} of {decided.sum()} points disagree with the oracle, e.g. "
        f"{pts[wrong][:3].tolist()} (region says {got[wrong][:3].tolist()})"
    )
    return int(decided.sum())


@pytest.mark.parametrize("seed", range(200))
def test_stationary_region_agrees_with_brute_force(seed):
    env, target = _scene(seed)
    region = visplan.complete_visibility(env, target)
    hull = target.convex_hull
    rng = np.random.default_rng(10_000 + seed)
    decided = _assert_agrees(
        env, region, hull, _samples(rng, env, region, target.centroid.coords[0])
    )
    assert decided > 300


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(200, 1200))
def test_stationary_region_agrees_with_brute_force_many(seed):
    env, target = _scene(seed)
    region = visplan.complete_visibility(env, target)
    rng = np.random.default_rng(10_000 + seed)
    pts = _samples(rng, env, region, target.centroid.coords[0], n=2000)
    _assert_agrees(env, region, target.convex_hull, pts)


def _body_and_goal(seed: int):
    """A body-frame target (reference point at the origin) and a goal in a random scene."""
    rng = np.random.default_rng(seed)
    body = random_polygon(rng, (0.0, 0.0), rng.uniform(0.15, 0.5), int(rng.integers(3, 7)))
    c = (rng.uniform(2.5, 0.4 * SIZE[0]), rng.uniform(2.5, SIZE[1] - 2.5))
    goal = random_polygon(rng, c, rng.uniform(0.3, 1.2), int(rng.integers(3, 7)), convex=False)
    if not goal.is_valid:
        goal = goal.convex_hull
    return rng, body, goal


def _goal_env(seed: int, keep_clear):
    for attempt in range(60):
        fraction = 0.3 if attempt < 20 else (0.1 if attempt < 40 else 0.0)
        try:
            return random_environment(
                seed * 1000 + attempt,
                n_obstacles=int(np.random.default_rng(seed).integers(5, 40)),
                vertices_per_obstacle=6,
                room="L" if seed % 2 else "rect",
                size=SIZE,
                nonconvex_fraction=fraction,
                keep_clear=keep_clear,
            )
        except SceneError:
            continue
    raise AssertionError(f"no valid random environment for seed {seed}")


@pytest.mark.parametrize("seed", range(40))
def test_translating_region_agrees_with_brute_force(seed):
    rng, body, goal = _body_and_goal(seed)
    # The swept area, built here independently: the body placed at every goal vertex, and the
    # goal shifted by every body vertex, then the hull (CH(A (+) G) = CH(A) (+) CH(G)).
    bv = np.asarray(body.exterior.coords)[:-1]
    gv = np.asarray(goal.exterior.coords)[:-1]
    hull = MultiPoint([tuple(g + b) for g in gv for b in bv]).convex_hull
    env = _goal_env(seed, hull)
    region = visplan.complete_visibility(env, body, goal)
    _assert_agrees(env, region, hull, _samples(rng, env, region, goal.centroid.coords[0]))


@pytest.mark.parametrize("seed", range(25))
def test_rotating_region_lies_between_brute_force_bounds(seed):
    rng, body, goal = _body_and_goal(seed)
    r = float(np.max(np.hypot(*np.asarray(body.exterior.coords).T)))
    gv = np.asarray(goal.exterior.coords)[:-1]
    n = 256

    def discs(radius: float) -> Polygon:
        # Discs polygonised *inside* a circle of the given radius (vertices on it).
        ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        ring = radius * np.column_stack([np.cos(ang), np.sin(ang)])
        return MultiPoint((gv[:, None, :] + ring[None]).reshape(-1, 2)).convex_hull

    inner = discs(r)  # inside the true conv(M(G, A))
    # Outside the computed hull: its discs reach at most r * (1 + ARC_TOLERANCE).
    outer = discs(r * (1.0 + ARC_TOLERANCE) / math.cos(math.pi / n) * (1 + 1e-9))
    env = _goal_env(seed, outer)
    region = visplan.complete_visibility(env, body, goal, rotating=True)
    pts = _samples(rng, env, region, goal.centroid.coords[0])
    P = shapely.points(pts)
    if region.is_empty:
        assert not sees_completely(env, outer, pts).any()
        return
    far = shapely.distance(region.boundary, P) > 1e-6 * env.scale
    got = shapely.contains(region, P)
    # Seen over the outer hull => in the region => seen over the inner hull.
    assert not (far & sees_completely(env, outer, pts) & ~got).any()
    assert not (far & got & ~sees_completely(env, inner, pts)).any()


# -- invariants -----------------------------------------------------------------------------

_settings = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_settings
@given(seed=st.integers(0, 10**6))
def test_region_lies_in_free_space_outside_the_target(seed):
    env, target = _scene(seed)
    region = visplan.complete_visibility(env, target)
    tol = 1e-9 * env.scale**2
    assert region.difference(env.free_space).area <= tol
    assert region.intersection(target.convex_hull).area <= tol
    assert region.is_valid


@_settings
@given(seed=st.integers(0, 10**6), data=st.data())
def test_adding_an_obstacle_never_enlarges_the_region(seed, data):
    env, target = _scene(seed)
    region = visplan.complete_visibility(env, target)
    x0, y0, x1, y1 = env.bounds
    cx = data.draw(st.floats(x0 + 0.5, x1 - 0.5))
    cy = data.draw(st.floats(y0 + 0.5, y1 - 0.5))
    extra = random_polygon(np.random.default_rng(seed), (cx, cy), 0.4, 5)
    if extra.distance(target) < 0.01 or not env.boundary.buffer(-0.01).contains(extra):
        return
    smaller = visplan.complete_visibility(env.with_obstacles([extra]), target)
    assert smaller.difference(region).area <= 1e-9 * env.scale**2


@_settings
@given(seed=st.integers(0, 10**6))
def test_stationary_contains_translating_contains_rotating(seed):
    _, body, goal = _body_and_goal(seed)
    # A stationary pose of the reference point inside the goal.
    pose = goal.representative_point()
    stationary = shapely.affinity.translate(body, pose.x, pose.y)
    env = _goal_env(seed, goal.buffer(float(np.max(np.hypot(*np.asarray(body.exterior.coords).T)))))
    r_stat = visplan.complete_visibility(env, stationary)
    r_trans = visplan.complete_visibility(env, body, goal)
    r_rot = visplan.complete_visibility(env, body, goal, rotating=True)
    tol = 1e-9 * env.scale**2
    assert r_trans.difference(r_stat).area <= tol
    assert r_rot.difference(r_trans).area <= tol


def test_rotating_hull_contains_the_swept_discs_within_the_stated_tolerance():
    body = Polygon([(-0.3, -0.1), (0.4, -0.1), (0.4, 0.2), (-0.3, 0.2)])
    goal = Polygon([(0, 0), (2, 0), (2.5, 1), (0, 1.5)])
    r = math.hypot(0.4, 0.2)
    hull = swept_hull(body, goal, rotating=True)
    true_hull = goal.buffer(r, quad_segs=256)  # vertices on the circles: inside the truth
    assert hull.contains(true_hull)
    assert hull.hausdorff_distance(true_hull) <= ARC_TOLERANCE * r * 1.01
    assert swept_target(body, goal, rotating=True).contains(goal.buffer(r, quad_segs=64))


def test_translating_hull_is_the_sum_of_hulls():
    body = Polygon([(0, 0), (1, 0), (0.5, 0.2), (0.5, 1)])  # non-convex
    goal = Polygon([(3, 3), (5, 3), (5, 4), (4, 3.5), (3, 4)])  # non-convex
    hull = swept_hull(body, goal)
    sums = [(g[0] + b[0], g[1] + b[1]) for g in goal.exterior.coords for b in body.exterior.coords]
    assert hull.symmetric_difference(MultiPoint(sums).convex_hull).area < 1e-12
    swept = swept_target(body, goal)
    # The swept area contains every translate of the body to a goal point, and no more.
    for g in goal.exterior.coords:
        assert swept.buffer(1e-9).contains(shapely.affinity.translate(body, *g))
    assert swept.area < hull.area


@pytest.mark.parametrize("seed", range(20))
def test_swept_area_of_non_convex_target_and_goal(seed):
    # Reference: the body placed at closely spaced points of the goal's boundary, plus the goal
    # shifted by one body vertex (fills the inside); equal up to the spacing.
    rng = np.random.default_rng(seed)
    body = goal = Polygon()
    while not (body.is_valid and goal.is_valid and body.area > 0 and goal.area > 0):
        # Star polygons whose angles fall in a half circle are not simple: draw again.
        body = random_polygon(rng, (0.0, 0.0), 0.6, int(rng.integers(3, 9)), convex=False)
        goal = random_polygon(rng, (3.0, 1.0), 2.0, int(rng.integers(3, 9)), convex=False)
    swept = swept_target(body, goal)
    pts = shapely.get_coordinates(shapely.segmentize(goal.exterior, 0.005))
    pieces = [shapely.affinity.translate(body, *p) for p in pts]
    pieces.append(shapely.affinity.translate(goal, *body.exterior.coords[0]))
    ref = shapely.union_all(pieces)
    assert ref.difference(swept).area < 1e-9
    assert swept.difference(ref).area < 0.01 * swept.area


# -- known answers --------------------------------------------------------------------------

ROOM20 = [(-10, -10), (10, -10), (10, 10), (-10, 10)]
UNIT = [(0, 0), (1, 0), (1, 1), (0, 1)]


def test_single_square_obstacle_has_the_hand_computed_shadow():
    # Target [0,1]^2, obstacle [3,4]x[0,1]: the inner tangents run from (1,0) through (3,1) and
    # from (1,1) through (3,0); the shadow is the trapezoid (3,0) (3,1) (10,4.5) (10,-3.5).
    env = Environment(ROOM20, [[(3, 0), (4, 0), (4, 1), (3, 1)]])
    region = visplan.complete_visibility(env, UNIT)
    shadow = Polygon([(3, 0), (3, 1), (10, 4.5), (10, -3.5)])
    expected = box(-10, -10, 10, 10).difference(shadow).difference(box(0, 0, 1, 1))
    assert region.symmetric_difference(expected).area < 1e-9
    assert abs(region.area - 367.5) < 1e-9


def test_obstacle_vertex_exactly_on_a_tangent_line():
    # A second square whose corner (5, 2) lies on the tangent through (1,0) and (3,1), inside
    # the first one's shadow: the region is unchanged.
    env = Environment(ROOM20, [[(3, 0), (4, 0), (4, 1), (3, 1)], [(5, 1), (6, 1), (6, 2), (5, 2)]])
    region = visplan.complete_visibility(env, UNIT)
    assert abs(region.area - 367.5) < 1e-9
    # The same corner just outside the shadow, beside the ray: now it casts a shadow of its own.
    env2 = Environment(
        ROOM20, [[(3, 0), (4, 0), (4, 1), (3, 1)], [(5, 1.1), (6, 1.1), (6, 2.1), (5, 2.1)]]
    )
    assert visplan.complete_visibility(env2, UNIT).area < 367.5 - 1e-3


def test_collinear_obstacle_edges_change_nothing():
    # The same obstacle with extra vertices along its edges, and split into two touching halves.
    plain = Environment(ROOM20, [[(3, 0), (4, 0), (4, 1), (3, 1)]])
    collinear = Environment(
        ROOM20, [[(3, 0), (3.5, 0), (4, 0), (4, 0.5), (4, 1), (3.5, 1), (3, 1), (3, 0.5)]]
    )
    halves = Environment(
        ROOM20, [[(3, 0), (3.5, 0), (3.5, 1), (3, 1)], [(3.5, 0), (4, 0), (4, 1), (3.5, 1)]]
    )
    want = visplan.complete_visibility(plain, UNIT)
    for env in (collinear, halves):
        got = visplan.complete_visibility(env, UNIT)
        assert got.symmetric_difference(want).area < 1e-9


def test_small_target_close_to_a_long_edge_of_a_non_convex_wall():
    # The target is 5 cm from the middle of a 16 m edge: the shadow's rays leave the edge's ends
    # almost along it, and the whole band behind the wall is hidden. (Truncating the tangent
    # cones at each end instead of the cone of the whole edge loses most of that band.)
    wall = [(2, 5), (18, 5), (18, 4.8), (10.2, 4.8), (10.2, 2), (10, 2), (10, 4.8), (2, 4.8)]
    env = Environment(box(0, 0, 20, 10), [wall])
    target = box(9.9, 5.05, 10.1, 5.25)
    region = visplan.complete_visibility(env, target)
    assert not region.intersects(box(2.5, 0, 17.5, 4.8))
    rng = np.random.default_rng(2)
    pts = np.column_stack([rng.uniform(0, 20, 10000), rng.uniform(0, 10, 10000)])
    _assert_agrees(env, region, target, pts)


def test_obstacle_touching_the_boundary():
    # Room [0,10]^2, target [1,2]x[4,6], a block [5,6]x[0,3] standing on the south wall. Its
    # shadow is bounded by its top edge and the tangent from (6,3) away from (1,4), which meets
    # the east wall at (10, 2.2): shadow plus block = (5,0) (5,3) (6,3) (10,2.2) (10,0).
    env = Environment(box(0, 0, 10, 10), [box(5, 0, 6, 3)])
    region = visplan.complete_visibility(env, box(1, 4, 2, 6))
    expected = (
        box(0, 0, 10, 10)
        .difference(Polygon([(5, 0), (5, 3), (6, 3), (10, 2.2), (10, 0)]))
        .difference(box(1, 4, 2, 6))
    )
    assert region.symmetric_difference(expected).area < 1e-9
    assert abs(region.area - 84.6) < 1e-9


def test_target_touching_an_obstacle():
    # The block touches the target's east side along x = 2: every placement east of that line
    # looks past the block's west face, so the region is the strip west of it.
    env = Environment(box(0, 0, 10, 10), [box(2, 4.5, 3, 5.5)])
    region = visplan.complete_visibility(env, box(1, 4, 2, 6))
    expected = box(0, 0, 2, 10).difference(box(1, 4, 2, 6))
    assert region.symmetric_difference(expected).area < 1e-9


def test_target_overlapping_an_obstacle_is_a_scene_error():
    env = Environment(box(0, 0, 10, 10), [box(2, 4.5, 3, 5.5)])
    with pytest.raises(SceneError, match=r"target.*overlaps an obstacle"):
        visplan.complete_visibility(env, box(1, 4, 2.1, 6))
    with pytest.raises(SceneError, match=r"goal.*overlaps an obstacle"):
        visplan.complete_visibility(env, box(-0.1, -0.1, 0.1, 0.1), box(1.5, 4.6, 2.2, 5))
    with pytest.raises(SceneError, match="leaves the boundary"):
        visplan.complete_visibility(env, box(9, 9, 11, 11))


def test_target_seen_through_a_narrow_gap():
    # A wall across the room at y in [5, 5.2] with a 0.1 m gap at x in [4.95, 5.05]; the target
    # is 6 cm wide, 4 m below the gap.
    walls = [box(0, 5, 4.95, 5.2), box(5.05, 5, 10, 5.2)]
    env = Environment(box(0, 0, 10, 10), walls)
    target = box(4.97, 1, 5.03, 1.1)
    region = visplan.complete_visibility(env, target)
    assert region.contains(Point(5, 9))  # straight above: the view fits through the gap
    assert not region.contains(Point(5.5, 9))
    assert not region.contains(Point(4.5, 9))
    # Above the wall: the trapezoid between the rays from the gap's top corners (4.95, 5.2) and
    # (5.05, 5.2) away from the target's far bottom corners (5.03, 1) and (4.97, 1).
    e = 0.02 * 4.8 / 4.2
    above = region.intersection(box(0, 5.2, 10, 10))
    trapezoid = Polygon([(4.95, 5.2), (5.05, 5.2), (5.05 + e, 10), (4.95 - e, 10)])
    assert above.symmetric_difference(trapezoid).area < 1e-12
    rng = np.random.default_rng(7)
    pts = np.column_stack([rng.uniform(4.0, 6.0, 20000), rng.uniform(5.2, 10.0, 20000)])
    _assert_agrees(env, region, target, pts)


def test_reflex_corner_of_an_l_shaped_room_occludes():
    # L-shaped room without obstacles; the target in the lower arm; the corner (6, 6) hides the
    # upper arm except a wedge.
    room = [(0, 0), (10, 0), (10, 6), (6, 6), (6, 10), (0, 10)]
    env = Environment(room)
    target = box(8, 1, 9, 2)
    region = visplan.complete_visibility(env, target)
    assert region.contains(Point(2, 2))
    assert region.contains(Point(1, 9.5))  # past the corner, below the line (6,6)-(3,10)
    assert not region.contains(Point(5, 9.5))
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0, 10, 5000), rng.uniform(0, 10, 5000)])
    _assert_agrees(env, region, target, pts)


def test_obstacle_with_a_hole():
    # Two U shapes merged into a ring with a pocket of free space inside: the pocket is hidden.
    ring_a = [(4, 4), (7, 4), (7, 4.3), (4.3, 4.3), (4.3, 6.7), (7, 6.7), (7, 7), (4, 7)]
    ring_b = [(6.7, 4.3), (7, 4.3), (7, 6.7), (6.7, 6.7)]
    env = Environment(box(0, 0, 10, 10), [ring_a, ring_b])
    assert len(env.obstacles) == 1 and len(env.obstacles[0].interiors) == 1
    target = box(1, 1, 1.5, 1.5)
    region = visplan.complete_visibility(env, target)
    assert not region.intersects(box(4.4, 4.4, 6.6, 6.6))
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(0, 10, 5000), rng.uniform(0, 10, 5000)])
    _assert_agrees(env, region, target, pts)


def test_target_inside_the_pocket_of_an_obstacle_with_a_hole():
    # The pocket is the target's whole world; a triangle inside it casts a shadow.
    ring_a = [(4, 4), (7, 4), (7, 4.3), (4.3, 4.3), (4.3, 6.7), (7, 6.7), (7, 7), (4, 7)]
    ring_b = [(6.7, 4.3), (7, 4.3), (7, 6.7), (6.7, 6.7)]
    triangle = [(5, 5), (5.5, 5), (5.5, 5.2)]
    env = Environment(box(0, 0, 10, 10), [ring_a, ring_b, triangle])
    target = box(4.5, 4.5, 4.8, 4.7)
    region = visplan.complete_visibility(env, target)
    assert box(4.3, 4.3, 6.7, 6.7).contains(region)
    assert 0 < region.area < 2.4**2 - 0.06 - 0.05
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(4.3, 6.7, 5000), rng.uniform(4.3, 6.7, 5000)])
    _assert_agrees(env, region, target, pts)


# -- validation -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("target", "goal", "what"),
    [
        ([(0, 0), (1, 1)], None, "target"),
        ([(0, 0), (1, 0), (float("nan"), 1)], None, "target"),
        ([(1, 1), (2, 2), (2, 1), (1, 2)], None, "target"),
        ("square", None, "target"),
        (UNIT, [(0, 0), (1, 0)], "goal"),
        (UNIT, [(1, 1), (2, 2), (2, 1), (1, 2)], "goal"),
    ],
)
def test_malformed_input_is_a_scene_error_naming_it(target, goal, what):
    env = Environment(box(-5, -5, 10, 10))
    with pytest.raises(SceneError, match=what):
        visplan.complete_visibility(env, target, goal)


def test_rotating_without_a_goal_and_a_wrong_environment_are_scene_errors():
    env = Environment(box(0, 0, 10, 10))
    with pytest.raises(SceneError, match="rotating"):
        visplan.complete_visibility(env, box(1, 1, 2, 2), rotating=True)
    with pytest.raises(SceneError, match="env"):
        visplan.complete_visibility("lab", box(1, 1, 2, 2))


def test_no_obstacles_convex_room_sees_everything_but_the_target():
    env = Environment(box(0, 0, 10, 10))
    region = visplan.complete_visibility(env, box(4, 4, 5, 5))
    assert abs(region.area - 99.0) < 1e-9


def test_details_describe_the_construction():
    env = Environment(ROOM20, [[(3, 0), (4, 0), (4, 1), (3, 1)]])
    d = visplan.complete_visibility_details(env, UNIT)
    assert d.hull.equals(box(0, 0, 1, 1))
    assert abs(d.region.area - 367.5) < 1e-9
    # Shadow inside the room outside the obstacle: trapezoid minus the square.
    assert abs(d.shadows.area - 30.5) < 1e-9
    # The two inner tangents (1,0)->(3,1) and (1,1)->(3,0), their rays to the east wall.
    tangents = {tuple(map(tuple, np.round(t, 9))) for t in d.tangents}
    assert tangents == {((1.0, 0.0), (3.0, 1.0)), ((1.0, 1.0), (3.0, 0.0))}
    ends = {tuple(np.round(r[1], 9)) for r in d.visibility_rays}
    assert ends == {(10.0, 4.5), (10.0, -3.5)}


# -- the lab (paper section 6) --------------------------------------------------------------


def _robot(radius: float = 0.2, n: int = 32) -> Polygon:
    ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return Polygon(radius * np.column_stack([np.cos(ang), np.sin(ang)]))


@pytest.mark.parametrize("moving", [False, True])
def test_lab_doorway_region_excludes_both_start_poses(moving):
    scene = visplan.load_scene("cornell_lab")
    doorway = scene.region("doorway")
    if moving:
        region = visplan.complete_visibility(scene.environment, _robot(), doorway)
    else:
        region = visplan.complete_visibility(scene.environment, doorway)
    assert region.area > 1.0
    for name in ("tommy-west", "tommy-east"):
        x, y, _ = scene.pose(name)
        assert not region.contains(Point(x, y)), name
        assert region.distance(Point(x, y)) > 0.05, name
    rng = np.random.default_rng(11)
    # The oracle's hull, built here: the robot placed at every doorway corner, then the hull.
    corners = [
        (gx + bx, gy + by)
        for gx, gy in list(doorway.exterior.coords)[:-1]
        for bx, by in list(_robot().exterior.coords)[:-1]
    ]
    hull = MultiPoint(corners).convex_hull if moving else doorway
    _assert_agrees(
        scene.environment, region, hull, _samples(rng, scene.environment, region, (10.5, 6))
    )


def test_lab_region_has_no_slivers():
    # Overlay noise along rays that graze edges must not leave slivers in the region.
    scene = visplan.load_scene("cornell_lab")
    region = visplan.complete_visibility(scene.environment, scene.region("doorway"))
    parts = list(getattr(region, "geoms", [region]))
    assert min(p.area for p in parts) > 1e-6
    assert unary_union(parts).is_valid


def _shipped_regions():
    for name in visplan.available_scenes():
        scene = visplan.load_scene(name)
        for region in scene.regions:
            yield name, region


@pytest.mark.parametrize(("scene_name", "region_name"), list(_shipped_regions()))
def test_shipped_scene_regions_agree_with_brute_force(scene_name, region_name):
    scene = visplan.load_scene(scene_name)
    target = scene.region(region_name)
    region = visplan.complete_visibility(scene.environment, target)
    rng = np.random.default_rng(len(scene_name) + len(region_name))
    pts = _samples(rng, scene.environment, region, target.centroid.coords[0], n=1500)
    _assert_agrees(scene.environment, region, target, pts)

"""Tests of visplan.placement: the viewing pose and the motion to it (paper 6.2 and 6.3).

Oracles: ``sees_completely`` (tests/oracles.py: conv(p u K) against the obstacles, point by point)
on a ring of radius eps around the viewpoint, which says the viewpoint is in the shrunk region
without using shrink or complete_visibility; the numpy disc oracle of tests/oracles_motion.py,
sampled every centimetre along every path; atan2 and the vertex mean of the rectangular goal
for the heading and the distance; segment/polygon crossings for "no one-step motion exists".
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracles import sees_completely
from oracles_motion import assert_path_free, clearance, path_clearance
from shapely.geometry import LineString, MultiPoint, Polygon

from visplan import Environment, PlanningError, SceneError
from visplan.placement import FAILURES, ViewingPlan, plan_viewpoint
from visplan.scene import load_scene
from visplan.testing import random_environment
from visplan.viewpoint_candidates import boundary_candidates

TOMMY_R = 0.20
EPS = 0.10


def _rect_centre(poly: Polygon) -> tuple[float, float]:
    c = np.asarray(poly.exterior.coords)[:-1]
    assert len(c) == 4
    return float(c[:, 0].mean()), float(c[:, 1].mean())


def _ring(x: float, y: float, radius: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return np.column_stack([x + radius * np.cos(a), y + radius * np.sin(a)])


def _check_plan(
    env: Environment,
    hull: Polygon,
    plan: ViewingPlan,
    centre: tuple[float, float],
    heading_tol: float = 1e-9,
    distance_tol: float = 1e-9,
) -> None:
    """Everything a reachable plan promises, checked with independent oracles."""
    assert plan.reachable and plan.failure == "" and plan.reason == ""
    assert plan.viewpoint is not None and plan.distance_to_goal is not None
    vx, vy, vt = plan.viewpoint
    # In the shrunk region: the whole uncertainty disc around it sees the goal completely.
    pts = np.vstack([[vx, vy], _ring(vx, vy, plan.position_uncertainty * 0.999)])
    assert sees_completely(env, hull, pts).all()
    # The robot fits there with the uncertainty to spare (wheels clear of the walls even when
    # it stops eps off the viewpoint), and along the whole path.
    need = plan.robot_radius + plan.position_uncertainty
    assert clearance(env, np.array([[vx, vy]]))[0] >= need - 1e-6
    xy = np.array([p[:2] for p in plan.path])
    assert_path_free(env, xy, plan.robot_radius)
    # It looks at the goal's centroid.
    want = math.atan2(centre[1] - vy, centre[0] - vx)
    assert abs(math.remainder(vt - want, 2 * math.pi)) < heading_tol
    assert plan.distance_to_goal == pytest.approx(
        math.hypot(centre[0] - vx, centre[1] - vy), abs=distance_tol
    )
    # The path starts at the start pose and ends at the viewpoint.
    assert plan.path[0] == plan.start_pose and plan.path[-1] == plan.viewpoint
    seg = np.diff(xy, axis=0)
    assert plan.path_length == pytest.approx(float(np.hypot(seg[:, 0], seg[:, 1]).sum()))


@pytest.fixture(scope="module")
def lab():  # type: ignore[no-untyped-def]
    return load_scene("cornell_lab")


@pytest.fixture(scope="module")
def office():  # type: ignore[no-untyped-def]
    return load_scene("office")


@pytest.mark.parametrize("start", ["tommy-west", "tommy-east"])
def test_lab_viewpoint_sees_the_doorway(lab, start: str) -> None:  # type: ignore[no-untyped-def]
    door = lab.region("doorway")
    plan = plan_viewpoint(
        lab.environment, door, lab.pose(start), robot_radius=TOMMY_R, position_uncertainty=EPS
    )
    _check_plan(lab.environment, door, plan, _rect_centre(door))
    # Neither start sees the doorway (paper 6.5), so the robot has to move.
    sx, sy, _ = lab.pose(start)
    assert not sees_completely(lab.environment, door, np.array([[sx, sy]]))[0]
    # One straight move whenever the dense oracle finds one to a candidate, else a path.
    s = np.array([sx, sy])
    straight = any(
        path_clearance(lab.environment, np.array([s, c])) >= TOMMY_R + 1e-4 for c in plan.candidates
    )
    if straight:
        assert plan.planner == "one-step" and len(plan.path) == 2
    else:
        assert plan.planner == "ompl" and len(plan.path) > 2


@pytest.mark.parametrize("start", ["tommy-west", "tommy-east"])
def test_one_step_choice_is_the_nearest_reachable_candidate(lab, start: str) -> None:  # type: ignore[no-untyped-def]
    plan = plan_viewpoint(
        lab.environment,
        lab.region("doorway"),
        lab.pose(start),
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    assert plan.viewpoint is not None
    s = np.array(plan.start_pose[:2])
    d = np.hypot(*(plan.candidates - s).T)
    assert np.all(np.diff(d) >= -1e-12)  # sorted by distance from the start
    chosen = int(np.flatnonzero(np.all(plan.candidates == plan.viewpoint[:2], axis=1))[0])
    # Every nearer candidate: the straight move collides (dense oracle; sampling may only
    # over-estimate the clearance, by far less than 1e-4 m at 1 cm steps).
    for c in plan.candidates[:chosen]:
        assert path_clearance(lab.environment, np.array([s, c])) < TOMMY_R + 1e-4


def test_office_side_room_needs_ompl(office) -> None:  # type: ignore[no-untyped-def]
    env = office.environment
    bay = office.region("printer-bay")
    start = office.pose("tommy-side-room")
    plan = plan_viewpoint(env, bay, start, robot_radius=0.25, position_uncertainty=EPS, seed=1)
    _check_plan(env, bay, plan, _rect_centre(bay))
    assert plan.planner == "ompl" and len(plan.path) >= 3
    # No one-step motion exists: every straight line from the start to any point of the
    # placement region crosses a wall or an obstacle, even for a point robot.
    walls = [o.polygon for o in office.obstacles]
    region_pts = [*plan.candidates, *_grid_inside(plan.placement_region, 0.25)]
    assert len(region_pts) > 200
    for p in region_pts:
        line = LineString([start[:2], tuple(p)])
        assert any(line.crosses(w) or line.within(w) for w in walls), p
    # With the planner switched off the paper's procedure signals failure.
    alone = plan_viewpoint(
        env, bay, start, robot_radius=0.25, position_uncertainty=EPS, use_ompl=False
    )
    assert not alone.reachable and alone.failure == "no-path"


def _grid_inside(region, step: float) -> list[np.ndarray]:  # type: ignore[no-untyped-def]
    x0, y0, x1, y1 = region.bounds
    xs, ys = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
    pts = np.column_stack([xs.ravel(), ys.ravel()])
    import shapely

    inside = shapely.contains_xy(region, pts[:, 0], pts[:, 1])
    return list(pts[inside])


def test_office_lobby_plan_is_verified(office) -> None:  # type: ignore[no-untyped-def]
    bay = office.region("printer-bay")
    plan = plan_viewpoint(
        office.environment,
        bay,
        office.pose("tommy-lobby"),
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    _check_plan(office.environment, bay, plan, _rect_centre(bay))


def test_same_seed_same_plan(office) -> None:  # type: ignore[no-untyped-def]
    args = (office.environment, office.region("printer-bay"), office.pose("tommy-side-room"))
    kw = {"robot_radius": 0.25, "position_uncertainty": EPS}
    a = plan_viewpoint(*args, seed=5, **kw)
    plan_viewpoint(*args, seed=6, **kw)
    b = plan_viewpoint(*args, seed=5, **kw)
    assert a.planner == "ompl"
    assert a.path == b.path and a.viewpoint == b.viewpoint and a.path_length == b.path_length
    assert a == b and np.array_equal(a.candidates, b.candidates)


def test_enclosed_start_is_unreachable(office) -> None:  # type: ignore[no-untyped-def]
    # The side room's door is 0.9 m wide: a robot of radius 0.5 cannot leave.
    plan = plan_viewpoint(
        office.environment,
        office.region("printer-bay"),
        office.pose("tommy-side-room"),
        robot_radius=0.5,
        position_uncertainty=EPS,
    )
    assert not plan.reachable and plan.failure == "start-enclosed"
    assert plan.reason.startswith("start enclosed") and plan.path == ()
    assert plan.viewpoint is None and plan.distance_to_goal is None and plan.planner is None
    assert not plan.placement_region.is_empty  # the region exists, it is just out of reach


def test_start_in_a_closed_box_is_enclosed() -> None:
    walls = [
        [[2, 2], [4, 2], [4, 2.1], [2, 2.1]],
        [[2, 3.9], [4, 3.9], [4, 4], [2, 4]],
        [[2, 2], [2.1, 2], [2.1, 4], [2, 4]],
        [[3.9, 2], [4, 2], [4, 4], [3.9, 4]],
    ]
    env = Environment([[0, 0], [8, 0], [8, 6], [0, 6]], walls)
    plan = plan_viewpoint(
        env, [[6, 1], [7, 1], [7, 2], [6, 2]], (3, 3, 0), robot_radius=0.3, position_uncertainty=0.1
    )
    assert plan.failure == "start-enclosed" and not plan.reachable


def test_empty_region_is_unreachable(lab) -> None:  # type: ignore[no-untyped-def]
    plan = plan_viewpoint(
        lab.environment,
        lab.region("doorway"),
        lab.pose("tommy-west"),
        robot_radius=TOMMY_R,
        position_uncertainty=3.0,
    )
    assert not plan.reachable and plan.failure == "region-empty"
    assert plan.reason.startswith("region empty") and plan.placement_region.is_empty
    assert set(FAILURES) >= {"", "start-not-free", "region-empty", "start-enclosed", "no-path"}


def test_goal_in_a_closed_room_seen_only_from_inside() -> None:
    # The goal sits in a pocket closed on all sides by one merged obstacle: only placements
    # inside the pocket see it, and the robot outside cannot get in.
    walls = [
        [[2, 2], [4, 2], [4, 2.2], [2, 2.2]],
        [[2, 3.8], [4, 3.8], [4, 4], [2, 4]],
        [[2, 2], [2.2, 2], [2.2, 4], [2, 4]],
        [[3.8, 2], [4, 2], [4, 4], [3.8, 4]],
    ]
    env = Environment([[0, 0], [8, 0], [8, 6], [0, 6]], walls)
    plan = plan_viewpoint(
        env,
        [[2.8, 2.8], [3.2, 2.8], [3.2, 3.2], [2.8, 3.2]],
        (6, 1, 0),
        robot_radius=0.2,
        position_uncertainty=0.05,
    )
    assert plan.failure == "start-enclosed" and not plan.reachable
    assert plan.visibility_region.difference(Polygon([(2, 2), (4, 2), (4, 4), (2, 4)])).area < 1e-9


def test_start_not_free(lab) -> None:  # type: ignore[no-untyped-def]
    plan = plan_viewpoint(
        lab.environment,
        lab.region("doorway"),
        (5.0, 3.4, 0.0),  # inside desk-centre-1
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    assert plan.failure == "start-not-free" and plan.reason.startswith("start not free")


def test_start_already_in_region_only_turns(lab) -> None:  # type: ignore[no-untyped-def]
    door = lab.region("doorway")
    first = plan_viewpoint(
        lab.environment,
        door,
        lab.pose("tommy-east"),
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    assert first.viewpoint is not None
    # Start a little inside the placement region, facing away from the door.
    inner = first.reachable_region.buffer(-0.05)
    p = inner.representative_point()
    plan = plan_viewpoint(
        lab.environment, door, (p.x, p.y, -3.0), robot_radius=TOMMY_R, position_uncertainty=EPS
    )
    _check_plan(lab.environment, door, plan, _rect_centre(door))
    assert plan.path_length == 0.0 and plan.viewpoint[:2] == (p.x, p.y)
    assert len(plan.path) == 2 and plan.path[0][:2] == plan.path[1][:2]


def test_translating_target_through_the_goal(lab) -> None:  # type: ignore[no-untyped-def]
    # LILY as a 0.3 m square (body frame), her reference point anywhere in a small goal.
    lily = [[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]]
    goal = Polygon([(10.35, 5.85), (10.6, 5.85), (10.6, 6.15), (10.35, 6.15)])
    plan = plan_viewpoint(
        lab.environment,
        goal,
        lab.pose("tommy-east"),
        target=lily,
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    g = np.asarray(goal.exterior.coords)[:-1]
    sums = (g[:, None, :] + np.asarray(lily)[None]).reshape(-1, 2)
    hull = MultiPoint([tuple(q) for q in sums]).convex_hull
    centre = (float(g[:, 0].mean()), float(g[:, 1].mean()))  # symmetric target: same centroid
    _check_plan(lab.environment, hull, plan, centre)


@pytest.mark.parametrize("seed", [1, 2, 5, 7, 11, 12])
def test_random_scenes_keep_every_promise(seed: int) -> None:
    env = random_environment(seed, n_obstacles=5, room="L" if seed % 2 else "rect")
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = env.bounds
    goal = None
    for _ in range(200):
        cx, cy = rng.uniform([x0 + 1, y0 + 1], [x1 - 1, y1 - 1])
        cand = Polygon([(cx, cy), (cx + 0.5, cy), (cx + 0.5, cy + 0.4), (cx, cy + 0.4)])
        if env.free_space.buffer(-0.01).contains(cand):
            goal = cand
            break
    assert goal is not None
    for _ in range(3):
        sx, sy = rng.uniform([x0, y0], [x1, y1])
        if clearance(env, np.array([[sx, sy]]))[0] < 0.3:
            continue
        plan = plan_viewpoint(
            env, goal, (sx, sy, 0.0), robot_radius=0.15, position_uncertainty=0.05, seed=seed
        )
        if plan.reachable:
            _check_plan(env, goal, plan, _rect_centre(goal))
        else:
            assert plan.failure in FAILURES and plan.reason


def test_boundary_candidates_cover_the_boundary() -> None:
    region = Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (0, 2)])
    pts = boundary_candidates(region, 0.3)
    assert len(pts) == len(np.unique(pts, axis=0))
    assert np.all(region.exterior.distance(MultiPoint([tuple(p) for p in pts])) < 1e-12)
    # Every boundary point is within spacing / 2 of a candidate.
    for f in np.linspace(0.0, 1.0, 500):
        q = region.exterior.interpolate(f, normalized=True)
        assert np.hypot(pts[:, 0] - q.x, pts[:, 1] - q.y).min() <= 0.15 + 1e-9
    # The vertices are candidates.
    for v in np.asarray(region.exterior.coords)[:-1]:
        assert np.any(np.all(pts == v, axis=1))
    assert len(boundary_candidates(Polygon(), 0.3)) == 0


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"start_pose": (float("nan"), 1.0, 0.0)}, SceneError),
        ({"start_pose": (1.0, 1.0)}, SceneError),
        ({"robot_radius": -0.2}, PlanningError),
        ({"robot_radius": 0.0}, PlanningError),
        ({"position_uncertainty": -0.1}, SceneError),
        ({"spacing": 0.0}, PlanningError),
        ({"time_limit": float("inf")}, PlanningError),
        ({"seed": -3}, PlanningError),
        ({"rotating": True}, PlanningError),
        ({"goal_region": [[0, 0], [1, 1]]}, SceneError),
        ({"goal_region": [[5.0, 3.2], [5.5, 3.2], [5.5, 3.6], [5.0, 3.6]]}, SceneError),
    ],
)
def test_bad_input_raises(lab, kwargs: dict, error: type) -> None:  # type: ignore[no-untyped-def]
    args = {
        "goal_region": lab.region("doorway"),
        "start_pose": lab.pose("tommy-west"),
        "robot_radius": TOMMY_R,
        "position_uncertainty": EPS,
        **kwargs,
    }
    with pytest.raises(error):
        plan_viewpoint(lab.environment, args.pop("goal_region"), args.pop("start_pose"), **args)


def _partitioned_room(seed: int) -> tuple[Environment, Polygon, tuple[float, float, float]]:
    """A random 12 x 8 m room split by a wall at x = 6 with a 1 m gap near one end (north or
    south, at random); the goal in the east half near the other end, the start in the west half
    on the goal's side, so the robot must go round the wall's end."""
    rng = np.random.default_rng(seed)
    base = random_environment(seed, n_obstacles=6, size=(12.0, 8.0))
    north = bool(rng.random() < 0.5)
    gap = float(rng.uniform(6.2, 6.8)) if north else float(rng.uniform(0.2, 0.8))
    band = Polygon([(5.9, 0), (6.1, 0), (6.1, 8), (5.9, 8)])
    wall = [
        Polygon([(5.9, 0), (6.1, 0), (6.1, gap), (5.9, gap)]),
        Polygon([(5.9, gap + 1.0), (6.1, gap + 1.0), (6.1, 8), (5.9, 8)]),
    ]
    keep = [o for o in base.raw_obstacles if o.distance(band) > 0.6]
    env = Environment(base.boundary, [*keep, *wall])
    lo, hi = (0.5, 2.5) if north else (5.0, 7.0)
    for _ in range(500):
        cx, cy = rng.uniform([7.5, lo], [11.0, hi])
        goal = Polygon([(cx, cy), (cx + 0.5, cy), (cx + 0.5, cy + 0.5), (cx, cy + 0.5)])
        if env.free_space.buffer(-0.05).contains(goal):
            break
    for _ in range(500):
        sx, sy = rng.uniform([0.5, lo], [5.0, hi])
        if clearance(env, np.array([[sx, sy]]))[0] >= 0.3:
            break
    return env, goal, (float(sx), float(sy), float(rng.uniform(-3, 3)))


def test_random_partitioned_rooms_need_and_get_verified_ompl_paths() -> None:
    planners = []
    # Seeds whose random furniture is valid (see the report: random_environment can fail).
    for seed in (0, 2, 3, 4, 6, 7, 8, 9):
        env, goal, start = _partitioned_room(seed)
        plan = plan_viewpoint(
            env, goal, start, robot_radius=0.2, position_uncertainty=0.05, seed=seed
        )
        if plan.reachable:
            _check_plan(env, goal, plan, _rect_centre(goal))
        else:
            assert plan.failure in ("start-enclosed", "region-empty") and plan.reason
        planners.append(plan.planner)
    assert planners.count("ompl") >= 4, planners


def test_to_dict_is_json_and_matches_the_plan(lab) -> None:  # type: ignore[no-untyped-def]
    import json

    plan = plan_viewpoint(
        lab.environment,
        lab.region("doorway"),
        lab.pose("tommy-east"),
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    d = json.loads(json.dumps(plan.to_dict()))
    assert d["outcome"] == "planned" and d["failure"] == ""
    assert (d["placement"]["x"], d["placement"]["y"], d["placement"]["theta"]) == plan.viewpoint
    assert [tuple(p) for p in d["motion"]["path"]] == list(plan.path)
    enclosed = plan_viewpoint(
        lab.environment,
        lab.region("doorway"),
        (5.0, 3.4, 0.0),
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    d = json.loads(json.dumps(enclosed.to_dict()))
    assert d["outcome"] == "unreachable" and d["placement"] is None and d["motion"]["path"] == []


def test_rotating_target_through_the_goal(lab) -> None:  # type: ignore[no-untyped-def]
    # LILY as a 0.3 m square turning freely: the swept goal is the goal grown by her radius.
    lily = [[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]]
    goal = Polygon([(10.4, 5.9), (10.55, 5.9), (10.55, 6.1), (10.4, 6.1)])
    plan = plan_viewpoint(
        lab.environment,
        goal,
        lab.pose("tommy-west"),
        target=lily,
        rotating=True,
        robot_radius=TOMMY_R,
        position_uncertainty=EPS,
    )
    swept = goal.buffer(math.hypot(0.15, 0.15), quad_segs=64).convex_hull
    # The swept discs are polygonised (visplan.complete_visibility.ARC_TOLERANCE), so the swept
    # area's centroid is the goal's centre only to about 1e-4 m.
    _check_plan(lab.environment, swept, plan, (10.475, 6.0), heading_tol=1e-5, distance_tol=1e-4)

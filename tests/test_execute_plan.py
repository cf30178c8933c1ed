"""TOMMY executes viewing plans in the simulator (sim.tommy; paper 6.2-6.4).

Oracles: the simulator's ground truth (``robot.true_pose()``, never read by the behaviours) for
the final pose; the bumper and Bullet's contact points for collisions; the complete visibility
oracle of tests/oracles.py for "looking at the goal" from where TOMMY really stopped; the numpy
disc oracle of tests/oracles_motion.py along the true track.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracles import sees_completely
from oracles_motion import clearance

from sim.robots import TOMMY
from sim.sensors import OdometryNoise
from sim.tommy import collision_radius, execute_plan, viewing_behaviour
from sim.world import World
from visplan import PlanningError, load_scene, plan_viewpoint

POSITION_TOL = 0.01  # [m] what the README claims for a drive on odometry without slip
HEADING_TOL = math.radians(0.1)  # [rad] likewise
AIM_TOL = math.radians(3.0)  # [rad] the goal's centre seen from where TOMMY really is
RADIUS = 0.23  # TOMMY's 0.215 m collision radius plus 1.5 cm (the CLI's default)
EPS = 0.10

LAB = load_scene("cornell_lab")
OFFICE = load_scene("office")


def _run(scene, goal: str, start: str, *, noise: OdometryNoise | None = None, seed: int = 0):  # type: ignore[no-untyped-def]
    plan = plan_viewpoint(
        scene.environment,
        scene.region(goal),
        scene.pose(start),
        robot_radius=RADIUS,
        position_uncertainty=EPS,
        seed=seed,
    )
    with World(scene, seed=seed) as world:
        tommy = world.add_robot(TOMMY, plan.start_pose, noise=noise)
        execution = execute_plan(world, tommy, plan)
        contacts = [c.other for c in world.bullet.contacts(tommy.name) if c.other != "floor"]
    return plan, execution, contacts


def _check_arrival(scene, goal: str, plan, ex, contacts) -> None:  # type: ignore[no-untyped-def]
    assert ex.arrived, ex.reason
    x, y, t = ex.final_pose
    px, py, pt = plan.viewpoint
    assert math.hypot(x - px, y - py) <= POSITION_TOL
    assert abs(math.remainder(t - pt, 2 * math.pi)) <= HEADING_TOL
    assert ex.position_error == pytest.approx(math.hypot(x - px, y - py))
    assert ex.bumps == 0 and contacts == []
    # Looking at the goal: from where TOMMY really is, the goal is completely visible and its
    # centre lies within 3 degrees of the true heading.
    region = scene.region(goal)
    assert sees_completely(scene.environment, region, np.array([[x, y]]))[0]
    c = np.asarray(region.exterior.coords)[:-1].mean(axis=0)
    assert abs(math.remainder(math.atan2(c[1] - y, c[0] - x) - t, 2 * math.pi)) <= AIM_TOL
    # The true track never brought the wheels' disc into an obstacle.
    track = np.array([p[1:3] for p in ex.track])
    assert len(track) > 10
    assert clearance(scene.environment, track).min() >= collision_radius(TOMMY) - 1e-3


@pytest.mark.parametrize("start", ["tommy-west", "tommy-east"])
def test_lab_tommy_reaches_the_viewpoint(start: str) -> None:
    plan, ex, contacts = _run(LAB, "doorway", start)
    # From the east a straight move reaches the band; from the west the bookshelf is in the
    # way once the viewpoint keeps its wheels clear of the couch by the uncertainty.
    assert plan.planner == ("one-step" if start == "tommy-east" else "ompl")
    _check_arrival(LAB, "doorway", plan, ex, contacts)
    assert 0 < ex.sim_time_s < 90


def test_office_side_room_ompl_plan_is_driven() -> None:
    plan, ex, contacts = _run(OFFICE, "printer-bay", "tommy-side-room")
    assert plan.planner == "ompl" and len(plan.path) >= 3
    _check_arrival(OFFICE, "printer-bay", plan, ex, contacts)


def test_report_is_ground_truth_not_odometry() -> None:
    # A left wheel believed 3 % larger than it is: the odometry says "arrived", the truth not.
    plan, ex, _ = _run(
        LAB, "doorway", "tommy-east", noise=OdometryNoise(wheel_radius_error=(0.03, 0.0))
    )
    assert ex.arrived
    ox, oy, _ = ex.odometry_pose
    px, py, _ = plan.viewpoint
    assert math.hypot(ox - px, oy - py) < 0.02
    assert ex.position_error > POSITION_TOL
    assert ex.position_error == pytest.approx(math.dist(ex.final_pose[:2], (px, py)))


def test_unreachable_plan_does_not_move() -> None:
    plan = plan_viewpoint(
        OFFICE.environment,
        OFFICE.region("printer-bay"),
        OFFICE.pose("tommy-side-room"),
        robot_radius=0.5,
        position_uncertainty=EPS,
    )
    with World(OFFICE, seed=0) as world:
        tommy = world.add_robot(TOMMY, plan.start_pose)
        ex = execute_plan(world, tommy, plan)
        assert ex.status == "unreachable" and "start-enclosed" in ex.reason
        assert ex.sim_time_s == 0.0 and math.dist(ex.final_pose[:2], plan.start_pose[:2]) < 1e-3
        with pytest.raises(PlanningError, match="unreachable"):
            viewing_behaviour(tommy, plan)


def test_plan_for_a_smaller_disc_is_refused() -> None:
    # The wheels (spheres of wheel_radius at track / 2) stand out beyond TOMMY's 0.20 m base.
    assert collision_radius(TOMMY) >= max(TOMMY.radius, TOMMY.track / 2 + TOMMY.wheel_radius)
    assert collision_radius(TOMMY) <= RADIUS
    plan = plan_viewpoint(
        LAB.environment,
        LAB.region("doorway"),
        LAB.pose("tommy-west"),
        robot_radius=0.20,
        position_uncertainty=EPS,
    )
    with World(LAB, seed=0) as world:
        tommy = world.add_robot(TOMMY, plan.start_pose)
        with pytest.raises(PlanningError, match="collision radius"):
            execute_plan(world, tommy, plan)

"""LILY's script on the lab, end to end (paper 6.4), and the people (paper 6.5).

Oracles: the scene's ``doorway`` region and the door's position (hand-made map facts) against
LILY's ground-truth pose at each phase; hand-computed times and positions of scripted walks.
"""

from __future__ import annotations

import math

import pytest
import shapely

from sim.behaviour import Status
from sim.bodies import Shape
from sim.lily import lily_script
from sim.motion import GuardedMove
from sim.people import PersonPath, stop_in_door, through_door, walk
from sim.robots import LILY, TOMMY
from sim.world import World
from visplan import load_scene
from visplan.geometry import wrap_angle

LAB = load_scene("cornell_lab")
LILY_START = (12.0, 6.0, math.pi)  # in the corridor beyond the east door, facing west
PHASES = [
    "entering",
    "in-doorway",
    "waiting",
    "bumped",
    "backing-off",
    "backed-off",
    "turning",
    "turned",
    "leaving",
    "left",
]


def _in_doorway(pose) -> bool:
    return LAB.region("doorway").contains(shapely.Point(pose[0], pose[1]))


def test_lily_enters_waits_is_bumped_by_tommy_and_leaves():
    with World(LAB, seed=2) as w:
        lily = w.add_robot(LILY, LILY_START)
        tommy = w.add_robot(TOMMY, (8.0, 6.0, 0.0))
        script = w.spawn(lily_script(LAB, lily))
        # Enter: she stops in the doorway, centred.
        r = w.run_until(lambda: [k for _, k in script.events][-1:] == ["waiting"], timeout_s=30)
        assert r.ok
        stop = lily.true_pose()
        assert _in_doorway(stop)
        centre = LAB.region("doorway").centroid
        assert math.hypot(stop[0] - centre.x, stop[1] - centre.y) < 0.03
        # Wait: nothing happens until she is bumped.
        w.step(int(5.0 / w.time_step))
        assert script.status is Status.RUNNING
        assert math.dist(lily.true_pose()[:2], stop[:2]) < 1e-3
        # Bumped: TOMMY's guarded move runs into her.
        g = w.run(GuardedMove(tommy, 4.0), timeout_s=30)
        assert g.ok and g.reason == "bumped"
        assert tommy.bumper.last_contact == "lily"
        # Leave: back off, turn around, drive out into the corridor.
        r = w.run_until(lambda: script.status is not Status.RUNNING, timeout_s=60)
        assert r.ok and script.status is Status.SUCCEEDED
        x, y, th = lily.true_pose()
        door_x = 11.0
        assert x > door_x + 0.5  # out of the room, in the corridor
        assert abs(y - 6.0) < 0.1
        assert abs(wrap_angle(th)) < math.radians(5)  # facing east: turned by 180 degrees
        assert [k for _, k in script.events] == PHASES
        times = [t for t, _ in script.events]
        assert times == sorted(times)
        bumped = next(e for e in w.events if e.kind == "bumped")
        assert bumped.robot == "lily" and bumped.data == {"by": "tommy"}
        kinds = [(e.robot, e.kind) for e in w.events]
        assert ("lily", "bumper") in kinds and ("tommy", "bumper") in kinds


def test_lily_is_bumped_by_a_pushed_body():
    with World(LAB, seed=0) as w:
        lily = w.add_robot(LILY, LILY_START)
        script = w.spawn(lily_script(LAB, lily))
        w.run_until(lambda: script.index == 1, timeout_s=30)  # waiting for the bump
        x, y, _ = lily.true_pose()
        w.bullet.add_compound(
            "crate",
            [Shape("box", (0.1, 0.1, 0.1), rgba=(0.2, 0.8, 0.2, 1))],
            position=(x - 0.8, y, 0.101),
            mass=3.0,
            lateral_friction=0.0,
        )
        w.bullet.set_velocity("crate", (1.0, 0.0, 0.0))
        r = w.run_until(lambda: script.status is not Status.RUNNING, timeout_s=60)
        assert r.ok and script.status is Status.SUCCEEDED
        assert lily.bumper.last_contact == "crate"
        assert lily.true_pose()[0] > 11.5


def test_lily_script_distance_comes_from_the_map():
    with World(LAB) as w:
        lily = w.add_robot(LILY, LILY_START)
        script = lily_script(LAB, lily)
        assert script.steps[0].distance == pytest.approx(12.0 - 10.5)
        behind = w.add_robot(LILY, (12.0, 6.0, 0.0), name="lily-2")
        with pytest.raises(ValueError, match="behind"):
            lily_script(LAB, behind)


# -- people ------------------------------------------------------------------------------------


def test_person_path_timing_by_hand():
    path = PersonPath(
        ((0.0, 0.0), (2.0, 0.0), (2.0, 1.0)), speed=1.0, pauses=((1, 3.0),), start_delay=1.0
    )
    assert path.duration == pytest.approx(1.0 + 2.0 + 3.0 + 1.0)
    assert path.pose_at(0.5)[:2] == pytest.approx((0.0, 0.0))
    assert path.pose_at(2.0)[:2] == pytest.approx((1.0, 0.0))
    assert path.pose_at(4.5)[:2] == pytest.approx((2.0, 0.0))  # pausing at the corner
    assert path.pose_at(6.5) == pytest.approx((2.0, 0.5, math.pi / 2))
    assert path.pose_at(100.0)[:2] == pytest.approx((2.0, 1.0))


def test_people_walk_through_and_stop_in_the_doorway():
    with World(LAB) as w:
        walker = w.add_person(through_door(LAB, inside=1.5, outside=1.6, pause=1.0, speed=1.0))
        stopper = w.add_person(stop_in_door(LAB, wait=4.0, depth=-0.5, speed=1.0))
        passer = w.add_person(walk([(6.5, 1.5), (6.5, 6.5)], speed=1.2))
        # The door is at x = 11, y = 6 (midpoint); outside = east.
        assert walker.true_pose()[:2] == pytest.approx((12.6, 6.0), abs=1e-6)
        w.step(round(3.1 / w.time_step))  # 3.1 m walked: 1.6 out -> 1.5 in
        assert walker.true_pose()[:2] == pytest.approx((9.5, 6.0), abs=1e-3)
        assert _in_doorway(stopper.true_pose())  # stopped 0.5 m inside the door
        w.step(round(1.0 / w.time_step))
        assert _in_doorway(stopper.true_pose())
        assert passer.true_pose()[1] == pytest.approx(1.5 + 1.2 * 4.1, abs=1e-3)
        w.step(round(10.0 / w.time_step))
        assert walker.true_pose()[0] > 12.5 and stopper.true_pose()[0] > 12.5


def test_a_person_is_solid_to_the_robots():
    with World(LAB) as w:
        w.add_person(walk([(6.0, 6.2)]), name="bystander")
        tommy = w.add_robot(TOMMY, (4.0, 6.2, 0.0))
        r = w.run(GuardedMove(tommy, 3.0), timeout_s=30)
        assert r.ok and r.reason == "bumped" and tommy.bumper.last_contact == "bystander"
        assert tommy.true_pose()[0] == pytest.approx(6.0 - 0.22 - TOMMY.radius, abs=0.02)

"""Drive accuracy of the motion primitives and odometry drift (sim.motion, sim.sensors).

Oracles: the simulator's ground truth (``robot.true_pose()``), which the primitives never read;
hand-derived answers for systematic odometry errors (a wheel believed 1 % too large makes the
robot stop 1 % short); a pure-Python dead-reckoning case with known wheel increments.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.follow_path import FollowPath
from sim.motion import GuardedMove, Rotate, Translate
from sim.robots import LILY, TOMMY
from sim.sensors import Odometry, OdometryNoise
from sim.world import World
from visplan import load_scene
from visplan.geometry import wrap_angle

LAB = load_scene("cornell_lab")
# A clear east-west strip of the lab: y = 6.2 from x = 3.3 to x = 8.4 (radius 0.2 fits).
STRIP = (3.5, 6.2, 0.0)

POSITION_TOL = 0.02  # [m] end of a commanded 2 m straight vs the truth
HEADING_TOL = math.radians(1.0)  # [rad] end of a commanded turn vs the truth


def _drive_straight(seed: int = 0, noise: OdometryNoise | None = None, spec=TOMMY):
    with World(LAB, seed=seed) as w:
        robot = w.add_robot(spec, STRIP, noise=noise)
        result = w.run(Translate(robot, 2.0), timeout_s=30)
        return result, robot.true_pose(), robot.odometry.pose


@pytest.mark.parametrize("spec", [TOMMY, LILY], ids=["tommy", "lily"])
def test_two_metres_straight_ends_within_tolerance_of_the_truth(spec):
    result, truth, odo = _drive_straight(spec=spec)
    assert result.ok and result.status == "succeeded"
    # 2 m at up to 0.3 m/s with 0.5 m/s^2 ramps: at least 2/0.3 + 0.3/0.5 s.
    assert result.time == result.end and result.duration > 2.0 / 0.3 + 0.3 / 0.5 - 0.05
    x0, y0, _ = STRIP
    assert abs(truth[0] - x0 - 2.0) < POSITION_TOL
    assert abs(truth[1] - y0) < POSITION_TOL
    assert abs(wrap_angle(truth[2])) < HEADING_TOL
    # Without configured slip the odometry agrees with the truth to millimetres.
    assert math.hypot(odo[0] - truth[0], odo[1] - truth[1]) < 0.005


@pytest.mark.parametrize("angle", [math.pi / 2, -math.pi / 2, math.pi])
def test_turns_end_within_tolerance_of_the_truth(angle):
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (6.0, 6.2, 0.3))
        assert w.run(Rotate(tommy, angle), timeout_s=20).ok
        x, y, th = tommy.true_pose()
    assert abs(wrap_angle(th - 0.3 - angle)) < HEADING_TOL
    assert math.hypot(x - 6.0, y - 6.2) < 0.01  # turned on the spot


@pytest.mark.parametrize("heading", [0.0, 2.5, -2.5, math.pi])
def test_rotate_to_a_world_heading_takes_the_short_way(heading):
    from sim.motion import RotateTo

    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (6.0, 6.2, -2.0))
        turn = RotateTo(tommy, heading)
        assert w.run(turn, timeout_s=20).ok
        th = tommy.true_pose()[2]
    assert abs(wrap_angle(th - heading)) < HEADING_TOL
    assert abs(turn.angle) <= math.pi + 1e-9


def test_reverse_translate_goes_backwards():
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (6.0, 6.2, 0.0))
        assert w.run(Translate(tommy, -1.0), timeout_s=20).ok
        x, y, _ = tommy.true_pose()
    assert abs(x - 5.0) < POSITION_TOL and abs(y - 6.2) < POSITION_TOL


def test_square_of_four_translates_and_turns_closes():
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (4.0, 6.2, 0.0))
        for _ in range(4):
            assert w.run(Translate(tommy, 1.0), timeout_s=20).ok
            assert w.run(Rotate(tommy, math.pi / 2), timeout_s=20).ok
        x, y, th = tommy.true_pose()
    assert math.hypot(x - 4.0, y - 6.2) < 0.05
    assert abs(wrap_angle(th)) < math.radians(2.0)


def test_follow_path_reaches_the_last_waypoint_around_a_corner():
    # From the strip north of the centre desks, east then south between chair-c-3 and the
    # workstation... kept to open floor: (3.5, 6.2) -> (7.5, 6.2) -> (7.5, 4.0), final heading.
    path = [(5.5, 6.2), (7.5, 6.2), (7.5, 4.0)]
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, STRIP)
        follow = FollowPath(tommy, path, final_heading=math.pi)
        result = w.run(follow, timeout_s=60)
        x, y, th = tommy.true_pose()
        bumps = tommy.bumper.presses
    assert result.ok, result
    assert math.hypot(x - 7.5, y - 4.0) < 0.05
    assert abs(wrap_angle(th - math.pi)) < math.radians(2.0)
    assert bumps == 0
    assert follow.length == pytest.approx(2.0 + 2.0 + 2.2, abs=0.01)


def test_follow_path_turns_in_place_for_a_waypoint_behind():
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (6.0, 6.2, 0.0))
        assert w.run(FollowPath(tommy, [(4.5, 6.2)]), timeout_s=40).ok
        x, y, _ = tommy.true_pose()
    assert math.hypot(x - 4.5, y - 6.2) < 0.05


def test_guarded_move_stops_at_the_range_limit_in_the_open():
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, STRIP)
        result = w.run(GuardedMove(tommy, 1.5), timeout_s=30)
        x, _, _ = tommy.true_pose()
    assert result.status == "failed" and result.reason == "range limit"
    assert abs(x - STRIP[0] - 1.5) < POSITION_TOL


def test_guarded_move_stops_on_bump_against_a_wall():
    # Facing north at x = 7.5: the first thing ahead is the north wall (y = 8) ... cabinet-north
    # spans x 7.0-7.8 from y = 7.5, so the bump is against it, 0.2 m before (y = 7.3).
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (7.5, 6.0, math.pi / 2))
        result = w.run(GuardedMove(tommy, 3.0), timeout_s=30)
        _, y, _ = tommy.true_pose()
        by = tommy.bumper.last_contact
    assert result.ok and result.reason == "bumped"
    assert by == "cabinet-north"
    assert abs(y - (7.5 - TOMMY.radius)) < 0.02


# -- odometry ----------------------------------------------------------------------------------


def test_dead_reckoning_of_known_wheel_increments():
    """Pure arithmetic: equal increments go straight; opposite ones turn in place."""
    odo = Odometry(0.05, 0.30, (1.0, 2.0, 0.0), OdometryNoise(), np.random.default_rng(0))
    odo.update(0.0, 0.0)
    for k in range(1, 101):  # 100 steps of 0.2 rad on both wheels: 100 * 0.2 * 0.05 = 1 m
        odo.update(0.2 * k, 0.2 * k)
    assert odo.pose == pytest.approx((2.0, 2.0, 0.0), abs=1e-12)
    # Right wheel forward, left wheel back by s each: rotation 2 s / track.
    s = 0.05 * 1.0
    odo.update(20.0 - 1.0, 20.0 + 1.0)
    assert odo.pose[2] == pytest.approx(2 * s / 0.30, abs=1e-12)
    assert odo.pose[:2] == pytest.approx((2.0, 2.0), abs=1e-12)
    # An arc: constant unequal increments trace a circle of radius R = L/2 (r+l)/(r-l).
    odo = Odometry(0.05, 0.30, (0.0, 0.0, 0.0), OdometryNoise(), np.random.default_rng(0))
    odo.update(0.0, 0.0)
    n = 2000
    dl, dr = 0.01, 0.03  # wheel angle increments [rad]
    for k in range(1, n + 1):
        odo.update(dl * k, dr * k)
    big_r = 0.30 / 2 * (dr + dl) / (dr - dl)
    phi = n * 0.05 * (dr - dl) / 0.30
    assert odo.pose[0] == pytest.approx(big_r * math.sin(phi), abs=1e-6)
    assert odo.pose[1] == pytest.approx(big_r * (1 - math.cos(phi)), abs=1e-6)


def test_wheel_radius_error_makes_the_robot_stop_short_by_that_fraction():
    # The robot believes its wheels 1 % larger: when odometry says 2 m, it has driven 2/1.01.
    e = 0.01
    result, truth, odo = _drive_straight(noise=OdometryNoise(wheel_radius_error=(e, e)))
    assert result.ok
    assert truth[0] - STRIP[0] == pytest.approx(2.0 / (1 + e), abs=0.004)
    assert odo[0] - STRIP[0] == pytest.approx(2.0, abs=0.004)


def test_track_error_makes_turns_wrong_by_that_fraction():
    # Believing the track 5 % wider, it over-turns by 5 %.
    e = 0.05
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (6.0, 6.2, 0.0), noise=OdometryNoise(track_error=e))
        assert w.run(Rotate(tommy, math.pi / 2), timeout_s=20).ok
        th = tommy.true_pose()[2]
    assert th == pytest.approx(math.pi / 2 * (1 + e), abs=math.radians(1.0))


def _final_errors(noise: OdometryNoise, seeds: range) -> np.ndarray:
    """Along-track, cross-track and heading error of odometry vs truth after 2 m."""
    out = []
    for seed in seeds:
        _, truth, odo = _drive_straight(seed=seed, noise=noise)
        out.append((odo[0] - truth[0], odo[1] - truth[1], wrap_angle(odo[2] - truth[2])))
    return np.array(out)


def test_odometry_error_grows_with_slip_and_is_zero_mean_ish():
    seeds = range(8)
    clean = _final_errors(OdometryNoise(), seeds)
    slippy = _final_errors(OdometryNoise(slip=0.05), seeds)
    very = _final_errors(OdometryNoise(slip=0.15), seeds)
    err = [float(np.mean(np.hypot(e[:, 0], e[:, 1]))) for e in (clean, slippy, very)]
    assert err[0] < 0.005
    assert err[0] < err[1] < err[2]
    # The random slip is zero-mean: the mean signed errors are within three standard errors
    # of zero, and the spread across seeds is real (not one systematic offset).
    for e in (slippy, very):
        for col in range(3):
            spread = float(np.std(e[:, col], ddof=1))
            assert spread > 0
            assert abs(float(np.mean(e[:, col]))) < 3.0 * spread / math.sqrt(len(seeds))


def test_follow_path_does_not_cut_corners():
    """The true track stays within a few cm of the polyline, corners included (planned paths
    hug obstacles at their corners). Oracle: shapely distance of each true position."""
    from shapely.geometry import LineString, Point

    path = [(3.5, 6.2), (5.5, 6.2), (6.2, 7.0), (7.5, 7.0), (7.5, 4.0), (6.8, 3.3)]
    line = LineString(path)
    worst = 0.0
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        follow = w.spawn(FollowPath(tommy, path[1:]))
        while follow.status == "running" and w.time < 90:
            w.step(4)
            x, y, _ = tommy.true_pose()
            worst = max(worst, line.distance(Point(x, y)))
        end = tommy.true_pose()
        bumps = tommy.bumper.presses
    assert follow.status == "succeeded"
    assert worst < 0.04
    assert math.hypot(end[0] - 6.8, end[1] - 3.3) < 0.05
    assert bumps == 0


def test_follow_a_densely_sampled_jittery_path_without_stopping_at_every_sample():
    """A sampled plan: points every 5 cm with 7 mm of noise. It has one real corner; the run
    takes about as long as along the clean path (simulated time, not wall)."""
    from shapely.geometry import LineString, Point

    rng = np.random.default_rng(0)
    pts = [(float(x), 6.2 + float(rng.normal(0, 0.007))) for x in np.linspace(3.5, 7.5, 81)]
    pts += [(7.5, float(y)) for y in np.linspace(6.2, 4.0, 45)[1:]]
    clean = LineString([(3.5, 6.2), (7.5, 6.2), (7.5, 4.0)])
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, STRIP)
        follow = w.spawn(FollowPath(tommy, pts[1:]))
        worst = 0.0
        while follow.status == "running" and w.time < 120:
            w.step(4)
            x, y, _ = tommy.true_pose()
            worst = max(worst, clean.distance(Point(x, y)))
        end = tommy.true_pose()
        t = w.time
    assert follow.status == "succeeded"
    assert math.hypot(end[0] - 7.5, end[1] - 4.0) < 0.05
    assert worst < 0.04
    # 6.2 m at 0.3 m/s and one stop-and-turn take 23.5 s along the clean path; stopping at
    # jitter "corners" takes 30 s and more.
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, STRIP)
        clean_run = w.run(FollowPath(tommy, [(7.5, 6.2), (7.5, 4.0)]), timeout_s=60)
    assert t < clean_run.duration + 2.0

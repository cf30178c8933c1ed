"""TOMMY's drives and what the world shows it: bumps are recovered from, ground truth is locked,
the camera's noise is seeded, people wear their outfits and decoys look like LILY.

Oracles: the simulator's ground truth (read here, in tests, through the robot's explicit
``ground_truth()`` window), the map's own geometry, and pixel colours of rendered frames.
"""

from __future__ import annotations

import math

import pytest

from sim.behaviour import Status
from sim.drive import BumpMap, DriveSettings, DriveTo
from sim.follow_path import FollowPath
from sim.guards import StopOnBump
from sim.people import Outfit, PersonPath
from sim.robots import LILY, TOMMY, GroundTruthError
from sim.world import World
from visplan import load_scene
from visplan.conditions import CameraValues, LightingValues

LAB = load_scene("cornell_lab")


def test_stop_on_bump_ends_a_drive_into_a_wall():
    with World(LAB, seed=0) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, math.pi / 2))
        drive = StopOnBump(tommy, FollowPath(tommy, [(3.5, 9.0)], speed=0.3))
        r = w.run(drive, timeout_s=30.0)
        assert r.status is Status.FAILED and drive.bumped and drive.reason == "bumped"
        # It stopped at the wall (y = 8) and stays there: no pushing on.
        y_stop = tommy.true_pose()[1]
        assert 8.0 - 0.35 < y_stop < 8.0
        w.step(240)
        assert abs(tommy.true_pose()[1] - y_stop) < 0.01


def test_a_drive_bumps_into_what_the_map_does_not_know_backs_off_replans_and_arrives():
    """A drum the map does not have stands on the straight path: the drive bumps it, learns an
    obstacle there, plans round it on the map, and ends where it was going."""
    start, goal = (4.0, 6.6, 0.0), (7.6, 6.6)
    with World(LAB, seed=0) as w:
        w.add_decoy("block", (5.8, 6.6, 0.0), name="drum")
        tommy = w.add_robot(TOMMY, start)
        drive = DriveTo(
            tommy,
            LAB.environment,
            [start[:2], goal],
            0.0,
            radius=0.23,
            settings=DriveSettings(seed=1),
        )
        r = w.run(drive, timeout_s=240.0)
        assert r.status is Status.SUCCEEDED, drive.reason
        assert len(drive.bumps) >= 1 and drive.replans >= 1
        assert drive.map.learned  # the bump taught an obstacle
        x, y, _ = tommy.true_pose()
        assert math.dist((x, y), goal) < 0.1
        kinds = [e.kind for e in w.events if e.robot == "tommy"]
        assert "drive-bumped" in kinds and "drive-replanned" in kinds


def test_a_drive_that_keeps_bumping_gives_up_with_a_reason():
    start = (3.5, 6.2, math.pi / 2)
    with World(LAB, seed=0) as w:
        tommy = w.add_robot(TOMMY, start)
        # A goal beyond the north wall: every replan ends on the wall.
        drive = DriveTo(
            tommy,
            LAB.environment,
            [start[:2], (3.5, 7.55)],
            None,
            radius=0.23,
            settings=DriveSettings(max_replans=1),
        )
        w.add_decoy("block", (3.5, 7.3, 0.0), name="drum")
        r = w.run(drive, timeout_s=240.0)
        assert r.status is Status.FAILED and drive.reason


def test_bump_map_adds_a_disc_ahead_of_the_robot():
    m = BumpMap(LAB.environment)
    m.add_bump((5.0, 6.6, 0.0), 0.23)
    assert len(m.learned) == 1
    c = m.learned[0].centroid
    assert c.x == pytest.approx(5.0 + 0.23 + 0.25, abs=1e-3) and c.y == pytest.approx(6.6)
    assert not m.env.is_free(c.x, c.y) and LAB.environment.is_free(c.x, c.y)


def test_locked_ground_truth_is_readable_only_inside_its_window():
    with World(LAB, seed=0) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        tommy.lock_ground_truth()
        with pytest.raises(GroundTruthError, match="behaviours perceive only"):
            tommy.true_pose()
        with tommy.ground_truth():
            assert tommy.true_pose()[:2] == pytest.approx((3.5, 6.2), abs=1e-3)
        with pytest.raises(GroundTruthError):
            tommy.true_speed()


def _frame(noise, seed=0, lighting=None):
    with World(LAB, seed=seed, lighting=lighting) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0), camera_noise=noise)
        w.step(5)
        return tommy.camera.capture(), tommy.camera.capture()


def test_camera_noise_is_seeded_and_has_the_drawn_strength():
    clean, _ = _frame(None)
    noise = CameraValues(sigma=5.0, gain=1.0, bias=0.0, blur=0.0, flicker=0.0)
    a1, a2 = _frame(noise, seed=3)
    b1, _ = _frame(noise, seed=3)
    assert (a1 == b1).all()  # the same seed, the same noise
    assert not (a1 == a2).all()  # a new frame, new noise
    diff = a1.astype(float) - clean.astype(float)
    flat = (clean > 10) & (clean < 245)  # away from clipping
    assert abs(diff[flat].std() - 5.0) < 0.6 and abs(diff[flat].mean()) < 0.5
    bright, _ = _frame(CameraValues(gain=1.2, bias=10.0))
    assert bright[flat].mean() > clean[flat].mean() + 15
    dim, _ = _frame(None, lighting=LightingValues(ambient=0.4, diffuse=0.3))
    assert dim.mean() < clean.mean() - 5


def test_people_wear_their_outfits_and_decoys_look_like_lily():
    red, yellow = (0.8, 0.08, 0.08), (0.95, 0.78, 0.1)
    with World(LAB, seed=0) as w:
        tommy = w.add_robot(TOMMY, (7.2, 6.0, 0.0))
        w.add_person(PersonPath(((9.0, 6.0),)), name="fan", outfit=Outfit(red, yellow, 1.7))
        w.step(5)
        img = tommy.camera.capture().astype(int)
    u = img.shape[1] // 2
    column = img[:, u - 2 : u + 3].reshape(-1, 3)
    is_red = (column[:, 0] > 120) & (column[:, 1] < 60) & (column[:, 2] < 60)
    is_yellow = (column[:, 0] > 150) & (column[:, 1] > 110) & (column[:, 2] < 70)
    assert is_red.sum() > 20 and is_yellow.sum() > 20
    with World(LAB, seed=0) as w:
        tommy = w.add_robot(TOMMY, (7.2, 6.0, 0.0))
        w.add_decoy("lily", (9.0, 6.0, math.pi), name="twin")
        w.step(5)
        twin = tommy.camera.capture().astype(int)
        w.add_robot(LILY, (9.0, 4.0, math.pi))
        assert "twin" in w.robots
    yellow_twin = (twin[:, :, 0] > 150) & (twin[:, :, 1] > 110) & (twin[:, :, 2] < 70)
    assert yellow_twin.sum() > 200

"""Determinism and reset (sim.world): same seed, same trajectories and images, bit for bit.

Oracle: a second, independent run (in a fresh world, or after ``reset``) compared with ``==``
on every sampled pose and ``numpy.array_equal`` on every image; a different seed must differ
(so that the comparison can fail).
"""

from __future__ import annotations

import math

import numpy as np

from sim.follow_path import FollowPath
from sim.lily import lily_script
from sim.motion import GuardedMove, Rotate
from sim.people import through_door
from sim.robots import LILY, TOMMY
from sim.sensors import OdometryNoise
from sim.world import World
from visplan import load_scene

LAB = load_scene("cornell_lab")
NOISE = OdometryNoise(slip=0.03, wheel_radius_error=(0.004, -0.003))


def _scenario(w: World) -> tuple[list, list, list]:
    """TOMMY follows a path and turns while LILY runs her script and a person walks."""
    tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0), noise=NOISE)
    lily = w.add_robot(LILY, (12.0, 6.0, math.pi), noise=NOISE)
    w.add_person(through_door(LAB, start_delay=8.0))
    return _play(w, tommy, lily)


def _play(w: World, tommy, lily) -> tuple[list, list, list]:
    script = w.spawn(lily_script(LAB, lily))
    truth: list = []
    odometry: list = []
    images: list = []

    def record() -> bool:
        if w.steps % 4 == 0:
            truth.append((tommy.true_pose3d(), lily.true_pose3d()))
            odometry.append((tommy.odometry.pose, lily.odometry.pose))
        if w.steps % 240 == 0:
            images.append(tommy.camera.capture())
        return False

    follow = FollowPath(tommy, [(6.0, 6.2), (8.0, 6.0)])
    w.spawn(follow)
    w.run_until(lambda: record() or follow.status != "running", timeout_s=40)
    turn = w.spawn(Rotate(tommy, -0.4))
    w.run_until(lambda: record() or turn.status != "running", timeout_s=10)
    w.spawn(GuardedMove(tommy, 3.0))
    w.run_until(lambda: record() or script.status != "running", timeout_s=60)
    return truth, odometry, images


def _same(a, b) -> bool:
    ta, oa, ia = a
    tb, ob, ib = b
    return (
        ta == tb
        and oa == ob
        and len(ia) == len(ib)
        and all(np.array_equal(x, y) for x, y in zip(ia, ib, strict=True))
    )


def test_two_runs_with_one_seed_are_identical_and_another_seed_differs():
    with World(LAB, seed=7) as w:
        first = _scenario(w)
    with World(LAB, seed=7) as w:
        second = _scenario(w)
    with World(LAB, seed=8) as w:
        other = _scenario(w)
    assert len(first[0]) > 1000 and len(first[2]) > 10
    assert _same(first, second)
    assert first[1] != other[1]  # the slip noise is seeded


def test_reset_rebuilds_a_reproducible_world():
    with World(LAB, seed=3) as w:
        first = _scenario(w)
        assert w.time > 10
        w.reset()
        assert w.time == 0.0 and not w.events and not w.behaviours
        tommy, lily = w.robots["tommy"], w.robots["lily"]
        assert (
            tommy.true_pose()[:2] == (3.5, 6.2)
            or math.dist(tommy.true_pose()[:2], (3.5, 6.2)) < 1e-3
        )
        again = _play(w, tommy, lily)
    assert _same(first, again)

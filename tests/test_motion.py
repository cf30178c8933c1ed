"""Tests of visplan.motion: exact disc checks, OMPL planning, path helpers (paper 6.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracles_motion import assert_path_free, clearance, path_clearance

from visplan import Environment, PlanningError
from visplan.motion import (
    DiscChecker,
    motion_check_step,
    path_length,
    plan_motion,
    poses_along,
    shortcut,
    thinnest_obstacle,
)
from visplan.scene import load_scene
from visplan.testing import random_environment

R = 0.2

#: A 6 x 4 m room split by a 1 cm thin wall from the floor to y = 3 (a gap of 1 m above it).
THIN = Environment([[0, 0], [6, 0], [6, 4], [0, 4]], [[[3.0, 0], [3.01, 0], [3.01, 3], [3.0, 3]]])

#: A closed box (four touching walls, merged into one obstacle with a hole) in a 6 x 6 room.
BOX = Environment(
    [[0, 0], [6, 0], [6, 6], [0, 6]],
    [
        [[2, 2], [4, 2], [4, 2.1], [2, 2.1]],
        [[2, 3.9], [4, 3.9], [4, 4], [2, 4]],
        [[2, 2], [2.1, 2], [2.1, 4], [2, 4]],
        [[3.9, 2], [4, 2], [4, 4], [3.9, 4]],
    ],
)


@pytest.mark.parametrize("seed", range(4))
def test_disc_free_agrees_with_numpy_oracle(seed: int) -> None:
    env = random_environment(seed, n_obstacles=6, room="L" if seed % 2 else "rect")
    check = DiscChecker(env, R)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = env.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(800, 2))
    oracle = clearance(env, pts)
    got = np.array([check.disc_free(x, y) for x, y in pts])
    clear = np.abs(oracle - R) > 1e-6
    assert clear.sum() > 700
    np.testing.assert_array_equal(got[clear], (oracle >= R)[clear])


@pytest.mark.parametrize("seed", [200, 201, 202, 205])
def test_segment_free_agrees_with_dense_sampling(seed: int) -> None:
    env = random_environment(seed, n_obstacles=5, room="L" if seed % 2 else "rect")
    check = DiscChecker(env, R)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = env.bounds
    n_free = n_blocked = 0
    for _ in range(100):
        a, b = rng.uniform([x0, y0], [x1, y1], size=(2, 2))
        sampled = path_clearance(env, np.array([a, b]), step=0.004)
        free = check.segment_free(a, b)
        if free:
            n_free += 1
            assert sampled >= R - 1e-6
        elif sampled > R + 1e-4:  # sampling can only over-estimate the true clearance
            pytest.fail(f"segment {a} -> {b} rejected but clearance is {sampled:.5f} m")
        else:
            n_blocked += 1
    assert n_free >= 5 and n_blocked >= 5


def test_touching_is_allowed_and_thin_walls_block() -> None:
    check = DiscChecker(THIN, 0.5)
    assert check.disc_free(2.5, 1.0)  # touches the thin wall's west face
    assert not check.disc_free(2.501, 1.0)
    assert not check.segment_free((1.0, 1.0), (5.0, 1.0))
    assert check.segment_free((1.0, 3.5), (5.0, 3.5))  # through the gap, touching the ceiling
    assert not check.segment_free((1.0, 3.4), (5.0, 3.4))
    assert not check.disc_free(7.0, 1.0)  # outside the room


def test_check_step_is_finer_than_the_thinnest_obstacle() -> None:
    assert thinnest_obstacle(THIN) == pytest.approx(0.01)
    assert motion_check_step(THIN, 0.3) == pytest.approx(0.005)
    lab = load_scene("cornell_lab").environment
    assert motion_check_step(lab, 0.2) <= 0.5 * min(0.4, 2 * 0.2)
    assert thinnest_obstacle(Environment([[0, 0], [1, 0], [1, 1]])) == math.inf


def test_plan_through_the_gap_over_a_thin_wall() -> None:
    m = plan_motion(THIN, (1.0, 1.0), [(5.0, 1.0)], robot_radius=R, seed=3)
    assert m.found, m.reason
    assert m.points[0] == (1.0, 1.0) and m.points[-1] == (5.0, 1.0)
    assert_path_free(THIN, np.array(m.points), R)
    # It must climb over y = 3 + r to pass the wall.
    assert max(p[1] for p in m.points) >= 3.0 + R - 1e-6
    assert m.length == pytest.approx(path_length(m.points))
    assert m.length > 4.0


def test_same_seed_same_path() -> None:
    office = load_scene("office").environment
    a = plan_motion(office, (1.6, 1.8), [(12.0, 9.0), (11.0, 9.5)], robot_radius=0.25, seed=7)
    plan_motion(office, (1.6, 1.8), [(12.0, 9.0)], robot_radius=0.25, seed=8)
    b = plan_motion(office, (1.6, 1.8), [(12.0, 9.0), (11.0, 9.5)], robot_radius=0.25, seed=7)
    assert a.found and a.points == b.points and a.goal_index == b.goal_index
    assert_path_free(office, np.array(a.points), 0.25)


def test_unreachable_answers_are_values_not_exceptions() -> None:
    inside_box = (3.0, 3.0)
    m = plan_motion(BOX, inside_box, [(5.0, 5.0)], robot_radius=R, time_limit=0.3)
    assert not m.found and "no path" in m.reason and m.points == ()
    m = plan_motion(BOX, (2.05, 3.0), [(5.0, 5.0)], robot_radius=R)
    assert not m.found and m.reason == "start not free"
    m = plan_motion(BOX, (1.0, 1.0), [(3.0, 2.05), (9.0, 9.0)], robot_radius=R)
    assert not m.found and "no goal point" in m.reason


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"robot_radius": -0.1}, "robot_radius"),
        ({"robot_radius": float("nan")}, "robot_radius"),
        ({"robot_radius": 0.2, "seed": -1}, "seed"),
        ({"robot_radius": 0.2, "time_limit": 0.0}, "time_limit"),
        ({"robot_radius": 0.2, "start": (float("nan"), 1.0)}, "start"),
        ({"robot_radius": 0.2, "goals": [(1.0, "x")]}, "goals"),
    ],
)
def test_bad_input_raises_planning_error(kwargs: dict, match: str) -> None:
    args = {"start": (1.0, 1.0), "goals": [(5.0, 1.0)], **kwargs}
    with pytest.raises(PlanningError, match=match):
        plan_motion(THIN, args.pop("start"), args.pop("goals"), **args)


def test_poses_along_and_length() -> None:
    poses = poses_along([(0, 0), (0, 0), (3, 0), (3, 4)], 1.0, 4.0)
    assert poses[0] == (0.0, 0.0, 1.0)
    assert poses[1] == (3.0, 0.0, 0.0)
    assert poses[2][:2] == (3.0, 4.0) and poses[2][2] == pytest.approx(4.0 - 2 * math.pi)
    assert path_length([(0, 0), (3, 0), (3, 4)]) == 7.0
    assert path_length([(1, 1)]) == 0.0


def test_shortcut_drops_vertices_and_keeps_the_path_free() -> None:
    check = DiscChecker(THIN, R)
    zigzag = [(1.0, 1.0), (1.5, 2.0), (2.0, 3.5), (2.5, 3.6), (4.0, 3.6), (5.0, 1.0)]
    assert check.path_free(zigzag)
    short = shortcut(zigzag, check)
    assert short[0] == zigzag[0] and short[-1] == zigzag[-1]
    assert len(short) < len(zigzag)
    assert path_length(short) <= path_length(zigzag)
    assert_path_free(THIN, np.array(short), R)


@pytest.mark.parametrize("exact", [True, False])
def test_both_motion_checkers_give_verified_paths_in_the_office(exact: bool) -> None:
    office = load_scene("office").environment
    m = plan_motion(
        office, (1.6, 1.8), [(12.0, 9.0)], robot_radius=0.25, seed=2, exact_motions=exact
    )
    assert m.found, m.reason
    assert_path_free(office, np.array(m.points), 0.25)
    assert m.check_step <= 0.5 * 0.15  # the side room's walls are 0.15 m thick


def test_more_restarts_never_lengthen_the_path() -> None:
    office = load_scene("office").environment
    lengths = [
        plan_motion(office, (1.6, 1.8), [(12.0, 9.0)], robot_radius=0.25, seed=4, restarts=n).length
        for n in (1, 2, 4)
    ]
    assert lengths[0] >= lengths[1] >= lengths[2] > 0

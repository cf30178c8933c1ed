"""The gymnasium environments (sim.envs): the gymnasium contract and the sensing objective.

Oracles: gymnasium's own ``check_env``; a second environment built and stepped the same way
(bit-for-bit determinism); the definition of complete visibility evaluated directly (the convex
hull of the position and the goal polygon meets no obstacle and stays in the room, section
3.1) and a hand-computed heading error, for every success the environment reports; hand-made
poses (inside facing the goal, inside facing away, in front of a wall); PyBullet's own
connection table for leaked clients.
"""

from __future__ import annotations

import math
import pickle

import gymnasium
import numpy as np
import pybullet
import pytest
import shapely
from gymnasium.utils.env_checker import check_env
from oracles_envs import heading_error, sees_goal

import sim.envs
from sim.envs.viewpoint import ActionError, ViewpointEnv
from visplan import SceneError, load_scene

# The action space is in physical units (m/s, rad/s) on purpose; check_env suggests [-1, 1].
pytestmark = [
    pytest.mark.filterwarnings("ignore:.*symmetric and normalized space"),
    pytest.mark.filterwarnings("ignore:.*not in the possible render_modes"),
]

IDS = sorted(sim.envs.ENV_IDS)
LAB = load_scene("cornell_lab")
DOORWAY_CENTROID = (10.5, 6.0)  # the doorway region is [10.25, 10.75] x [5.7, 6.3]


def _same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    return a.keys() == b.keys() and all(
        a[k].dtype == b[k].dtype and a[k].tobytes() == b[k].tobytes() for k in a
    )


# -- registration and the gymnasium contract ------------------------------------------------------


def test_every_id_is_registered_by_string_entry_point_to_the_one_class():
    for env_id in IDS:
        spec = gymnasium.spec(env_id)
        assert spec.entry_point == "sim.envs.viewpoint:ViewpointEnv"
        assert env_id.endswith("-v0")
        assert spec.max_episode_steps == sim.envs.MAX_EPISODE_STEPS[env_id]
    assert gymnasium.spec("visplan/LabViewpoint-v0").max_episode_steps == 400
    assert gymnasium.spec("visplan/OfficeViewpoint-v0").max_episode_steps == 600


def test_an_episode_is_truncated_at_the_registered_length_and_not_before():
    env = gymnasium.make("visplan/LabViewpoint-v0")
    try:
        env.reset(seed=0)
        still = np.zeros(2, dtype=np.float32)
        for k in range(1, 401):
            _, _, term, trunc, _ = env.step(still)
            assert not term
            assert trunc == (k == 400)
    finally:
        env.close()
    short = gymnasium.make("visplan/OfficeViewpoint-v0", max_episode_steps=3)
    try:
        short.reset(seed=0)
        assert [short.step(np.zeros(2, dtype=np.float32))[3] for _ in range(3)] == [
            False,
            False,
            True,
        ]
    finally:
        short.close()


def test_the_docstring_states_the_values_the_code_uses():
    """Reward terms, tolerance and episode lengths in the docstring are the defaults in force."""
    doc = " ".join(ViewpointEnv.__doc__.split())
    defaults = sim.envs.viewpoint.env_config("visplan/LabViewpoint-v0")
    assert f"``progress_weight`` = {defaults['progress_weight']:.1f} per metre" in doc
    assert f"``+ success_bonus`` = +{defaults['success_bonus']:.1f}" in doc
    assert f"``- bump_penalty`` = -{defaults['bump_penalty']:.1f}" in doc
    assert f"``facing_tolerance`` ({defaults['facing_tolerance']:.1f} rad)" in doc
    lab = sim.envs.MAX_EPISODE_STEPS["visplan/LabViewpoint-v0"]
    office = sim.envs.MAX_EPISODE_STEPS["visplan/OfficeViewpoint-v0"]
    period = defaults["control_period"]
    assert f"{lab} steps ({lab * period:.0f} s of simulated time) for the lab ids" in doc
    assert f"{office} ({office * period:.0f} s) for the office" in doc
    assert set(IDS) >= {
        "visplan/LabViewpoint-v0",
        "visplan/LabViewpointRandom-v0",
        "visplan/OfficeViewpoint-v0",
    }


@pytest.mark.parametrize("env_id", IDS)
def test_check_env(env_id):
    env = gymnasium.make(env_id)
    try:
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


def test_check_env_with_camera_and_rendering():
    env = gymnasium.make("visplan/LabViewpoint-v0", camera=True, render_mode="rgb_array")
    try:
        check_env(env.unwrapped)
        obs, _ = env.reset(seed=3)
        assert obs["image"].shape == (60, 80, 3) and obs["image"].dtype == np.uint8
        assert obs["image"].std() > 1.0  # a picture, not a blank frame
        frame = env.render()
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 4  # a drawn map
    finally:
        env.close()


def test_camera_render_view_gives_the_camera_image():
    env = ViewpointEnv(render_mode="rgb_array", render_view="camera", image_size=(40, 30))
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.shape == (30, 40, 3) and frame.dtype == np.uint8
        assert ViewpointEnv().render() is None  # no render mode: nothing
    finally:
        env.close()


def _rollout(env_id: str, seed: int, n: int, **kwargs) -> list[tuple]:
    env = gymnasium.make(env_id, **kwargs)
    env.action_space.seed(seed)
    out = []
    try:
        obs, info = env.reset(seed=seed)
        out.append((obs, 0.0, False, False, info["true_pose"]))
        for _ in range(n):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            out.append((obs, r, term, trunc, info["true_pose"]))
            if term or trunc:
                obs, info = env.reset()
                out.append((obs, 0.0, False, False, info["true_pose"]))
    finally:
        env.close()
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_rollout_bit_for_bit(env_id):
    a = _rollout(env_id, 7, 40)
    b = _rollout(env_id, 7, 40)
    assert len(a) == len(b)
    for sa, sb in zip(a, b, strict=True):
        assert _same(sa[0], sb[0])
        assert sa[1:] == sb[1:]  # reward, terminated, truncated, true pose: exactly equal
    moved = {s[4] for s in a}
    assert len(moved) > 5  # the robot really moved: the comparison compared something


def test_same_seed_same_images():
    a = _rollout("visplan/LabViewpointRandom-v0", 2, 6, camera=True)
    b = _rollout("visplan/LabViewpointRandom-v0", 2, 6, camera=True)
    assert all(_same(sa[0], sb[0]) for sa, sb in zip(a, b, strict=True))


def test_odometry_noise_is_seeded_by_reset():
    """With slip the odometry drifts from the truth, the same way for the same seed only."""

    def odometry(seed: int) -> tuple[bytes, tuple]:
        last = _rollout("visplan/LabViewpoint-v0", seed, 12, odometry_slip=0.05)[-1]
        return last[0]["odometry"].tobytes(), last[4]

    a, b = odometry(5), odometry(5)
    assert a == b
    env = gymnasium.make("visplan/LabViewpoint-v0", odometry_slip=0.05)
    try:
        finals = []
        for seed in (1, 2):
            env.reset(seed=seed)
            for _ in range(12):
                obs, *_ = env.step(np.array([0.3, 0.4], dtype=np.float32))
            finals.append(obs["odometry"].tobytes())
        assert finals[0] != finals[1]  # same actions, other seed: other slip draws
    finally:
        env.close()


def test_random_starts_depend_on_the_seed_and_lie_outside_the_region():
    env = gymnasium.make("visplan/LabViewpointRandom-v0")
    try:
        starts = []
        for seed in range(8):
            _, info = env.reset(seed=seed)
            x, y, _ = info["true_pose"]
            starts.append((round(x, 6), round(y, 6)))
            assert LAB.environment.disc_is_free(x, y, 0.215)
            assert not info["success"] and info["distance"] > 0.0
            _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
            assert not info["success"]
        assert len(set(starts)) == 8
    finally:
        env.close()


def test_pickle_round_trip_gives_the_same_environment_fresh():
    env = gymnasium.make("visplan/LabViewpointRandom-v0")
    try:
        env.reset(seed=4)
        env.step(np.array([0.3, 0.5], dtype=np.float32))
        copy = pickle.loads(pickle.dumps(env))
        try:
            assert copy.unwrapped is not env.unwrapped
            assert copy.unwrapped.world.bullet.client != env.unwrapped.world.bullet.client
            o1, _ = env.reset(seed=11)
            o2, _ = copy.reset(seed=11)
            assert _same(o1, o2)
            s1 = env.step(np.array([0.4, -0.2], dtype=np.float32))
            s2 = copy.step(np.array([0.4, -0.2], dtype=np.float32))
            assert _same(s1[0], s2[0]) and s1[1:4] == s2[1:4]
        finally:
            copy.close()
    finally:
        env.close()


# -- the sensing objective ------------------------------------------------------------------------


def test_a_start_outside_gives_no_success_at_step_zero():
    env = gymnasium.make("visplan/LabViewpoint-v0")
    try:
        _, info = env.reset(seed=0)
        assert not sees_goal("cornell_lab", "doorway", *info["true_pose"][:2])
        assert not info["success"]
        _, reward, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        assert not (term or trunc or info["success"])
        assert abs(reward) < 1e-3  # standing still: no progress, no bonus
    finally:
        env.close()


def test_a_start_inside_facing_the_goal_succeeds_on_the_first_step():
    x, y = 6.0, 6.3
    assert sees_goal("cornell_lab", "doorway", x, y)  # the hand-made pose is a viewpoint
    facing = math.atan2(DOORWAY_CENTROID[1] - y, DOORWAY_CENTROID[0] - x)
    env = gymnasium.make("visplan/LabViewpoint-v0", start=(x, y, facing))
    try:
        obs, info = env.reset(seed=0)
        assert info["success"] and info["distance"] == 0.0
        # The goal is straight ahead in the robot frame.
        assert obs["goal"][0] > 4.0 and abs(obs["goal"][1]) < 1e-3
        _, reward, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        assert term and not trunc and info["success"]
        assert reward == pytest.approx(10.0, abs=1e-2)
    finally:
        env.close()


def test_inside_but_facing_away_is_not_success():
    env = gymnasium.make("visplan/LabViewpoint-v0", start=(6.0, 6.3, math.pi))
    try:
        _, info = env.reset(seed=0)
        assert info["distance"] == 0.0 and not info["success"]
        _, _, term, _, info = env.step(np.zeros(2, dtype=np.float32))
        assert not term and info["heading_error"] > 2.5
    finally:
        env.close()


def test_a_scripted_controller_reaches_a_viewpoint_and_succeeds():
    """Waypoints round the west bookshelf (checked clear by hand below), then turn to the goal.

    The controller reads only the observation (odometry and the goal in the robot frame)."""
    waypoints = [(1.8, 2.4), (3.6, 2.4), (3.6, 6.3), (6.0, 6.3)]
    legs = zip([(1.8, 4.2), *waypoints], waypoints, strict=False)
    free = LAB.environment.free_space
    assert all(shapely.LineString([a, b]).buffer(0.3).within(free) for a, b in legs)
    env = gymnasium.make("visplan/LabViewpoint-v0")
    try:
        obs, info = env.reset(seed=0)
        start_distance = info["distance"]
        assert start_distance > 1.0
        i = 0
        term = trunc = False
        total = 0.0
        for _ in range(400):
            x, y, t = (float(v) for v in obs["odometry"])
            while (
                i < len(waypoints) and math.hypot(waypoints[i][0] - x, waypoints[i][1] - y) < 0.15
            ):
                i += 1
            if i < len(waypoints):
                bearing = math.atan2(waypoints[i][1] - y, waypoints[i][0] - x) - t
            else:
                bearing = math.atan2(float(obs["goal"][1]), float(obs["goal"][0]))
            bearing = math.atan2(math.sin(bearing), math.cos(bearing))
            v = 0.4 if abs(bearing) < 0.3 and i < len(waypoints) else 0.0
            obs, reward, term, trunc, info = env.step(
                np.array([v, np.clip(2.0 * bearing, -2.0, 2.0)], dtype=np.float32)
            )
            total += reward
            if term or trunc:
                break
        assert term and not trunc and info["success"] and not info["bumped"]
        pose = info["true_pose"]
        assert sees_goal("cornell_lab", "doorway", pose[0], pose[1])
        assert heading_error(pose, DOORWAY_CENTROID) <= 0.2
        # Dense progress telescopes: the sum is the start's distance plus the bonus.
        assert total == pytest.approx(start_distance + 10.0, abs=1e-9)
    finally:
        env.close()


def test_driving_into_a_wall_is_a_bump_and_ends_the_episode():
    env = gymnasium.make("visplan/LabViewpoint-v0", start=(1.8, 4.2, math.pi))
    try:
        env.reset(seed=0)
        for _ in range(40):
            _, reward, term, trunc, info = env.step(np.array([0.6, 0.0], dtype=np.float32))
            if term or trunc:
                break
        assert term and info["bumped"] and not info["success"]
        assert reward < 0.0
        assert info["true_pose"][0] < 0.215 + 0.05  # against the west wall at x = 0
    finally:
        env.close()


def test_bumping_can_be_configured_not_to_end_the_episode():
    env = gymnasium.make(
        "visplan/LabViewpoint-v0", start=(1.8, 4.2, math.pi), terminate_on_bump=False, max_steps=20
    )
    try:
        env.reset(seed=0)
        bumps = 0
        for _ in range(20):
            _, _, term, trunc, info = env.step(np.array([0.6, 0.0], dtype=np.float32))
            bumps += info["bumped"]
            assert not term
        assert trunc and bumps >= 1  # truncated at the step limit
    finally:
        env.close()


def test_office_goal_and_start():
    env = gymnasium.make("visplan/OfficeViewpoint-v0")
    try:
        _, info = env.reset(seed=0)
        assert info["true_pose"][:2] == pytest.approx((1.6, 1.8), abs=1e-3)
        assert not sees_goal("office", "printer-bay", 1.6, 1.8)
        assert info["distance"] > 5.0  # the printer bay is round a corner from the side room
    finally:
        env.close()


# -- bad input and lifetime -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"scene": "no-such-scene"}, "no-such-scene"),
        ({"goal": "kitchen"}, "goal 'kitchen'"),
        ({"start": "nowhere"}, "start 'nowhere'"),
        ({"start": (2.8, 4.0, 0.0)}, "collision"),
        ({"start": "left"}, "start 'left'"),
        ({"start": (1.0, 2.0)}, "start"),
        ({"control_period": 0.0}, "control_period"),
        ({"control_period": float("nan")}, "control_period"),
        ({"max_steps": 0}, "max_steps"),
        ({"shaping": "geodesic"}, "shaping"),
        ({"start_distance": (2.0, 1.0)}, "start_distance"),
        ({"start_distance": 3.0}, "start_distance"),
        ({"facing_tolerance": -0.1}, "facing_tolerance"),
        ({"position_uncertainty": -1.0}, "position_uncertainty"),
        ({"position_uncertainty": 5.0}, "no pose sees"),
        ({"camera": "yes"}, "camera"),
        ({"image_size": (0, 60)}, "image_size"),
        ({"render_mode": "ansi"}, "render_mode"),
        ({"render_view": "top"}, "render_view"),
        ({"bump_penalty": -1.0}, "bump_penalty"),
        ({"odometry_slip": -0.1}, "odometry_slip"),
    ],
)
def test_bad_kwargs_give_a_clear_error(kwargs, match):
    with pytest.raises(SceneError, match=match):
        gymnasium.make("visplan/LabViewpoint-v0", **kwargs)


def test_unknown_kwarg_is_an_error_not_ignored():
    with pytest.raises(TypeError, match="max_stepz"):
        gymnasium.make("visplan/LabViewpoint-v0", max_stepz=10)


def test_bad_actions_and_order_of_calls():
    """Protocol misuse raises gymnasium's own errors; a bad action is an ActionError."""
    env = ViewpointEnv()
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ActionError, match="not finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(SceneError, match="options"):
        env.reset(options={"goal": "doorway"})
    env.close()
    env.close()  # idempotent
    assert env.world.closed
    with pytest.raises(gymnasium.error.ClosedEnvironmentError, match="close"):
        env.reset()
    with pytest.raises(gymnasium.error.ClosedEnvironmentError, match="close"):
        env.step(np.zeros(2))


def test_fifty_reset_close_cycles_leak_no_client():
    ids = set()
    for i in range(50):
        env = gymnasium.make("visplan/LabViewpointRandom-v0")
        env.reset(seed=i)
        env.step(env.action_space.sample())
        env.reset()
        cid = env.unwrapped.world.bullet.client
        ids.add(cid)
        env.close()
        assert not pybullet.getConnectionInfo(physicsClientId=cid)["isConnected"]
    # PyBullet hands out the lowest free client id: a leaked client would push the ids up.
    assert len(ids) <= 2, ids

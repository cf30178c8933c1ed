"""What the environments add for learning, tested without torch: evaluation, wrappers, the
curriculum on start distance and the path-shaped reward.

Oracles: hand-made policies with known outcomes (standing still: zero return, truncated at the
registered length; driving into a wall: one bump per episode; the expert: success); the
environment's own ``reset(seed)`` for the evaluation's seeding; the inverse of each feature by
hand (position from the floor bounds, heading from its cosine and sine); the bare action space
for the rescaling; shapely distances from a freshly computed region for the start band; the
sum of rewards against the potential at both ends.
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
import shapely
from gymnasium.utils.env_checker import check_env

import sim.envs  # noqa: F401  (registers the ids)
from sim.envs.evaluation import evaluate
from sim.envs.expert import ViewpointExpert
from sim.envs.wrappers import FEATURES, LearnedPolicy, PolicyObservation, learning_env
from visplan import SceneError, complete_visibility, load_scene, shrink

pytestmark = pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")

LAB = "visplan/LabViewpoint-v0"
RANDOM = "visplan/LabViewpointRandom-v0"


def _still(obs):
    return np.zeros(2, dtype=np.float32)


def _ram(obs):
    return np.array([0.6, 0.0], dtype=np.float32)


# -- evaluation -----------------------------------------------------------------------------------


def test_standing_still_scores_nothing_and_runs_to_the_time_limit():
    ev = evaluate(_still, RANDOM, episodes=3, max_episode_steps=12)
    assert ev.success_rate == 0.0 and ev.bumps == 0
    assert [e.length for e in ev.episodes] == [12, 12, 12]
    assert all(e.truncated for e in ev.episodes)
    assert ev.mean_return == pytest.approx(0.0, abs=1e-3)  # no progress, no bonus
    assert math.isnan(ev.mean_success_length)
    assert ev.to_dict()["mean_success_length"] is None


def test_driving_into_the_west_wall_is_one_bump_an_episode():
    ev = evaluate(_ram, LAB, episodes=2, start=(1.0, 4.2, math.pi))
    assert ev.bumps == 2 and ev.success_rate == 0.0
    assert all(not e.truncated and e.ret < 0 for e in ev.episodes)


def test_episodes_are_seeded_as_the_environment_is():
    starts = []

    class Recorder:
        def reset(self):
            self.first = True

        def __call__(self, obs):
            if self.first:
                starts.append(obs["odometry"].tobytes())
                self.first = False
            return np.zeros(2, dtype=np.float32)

    evaluate(Recorder(), RANDOM, episodes=3, seed=40, max_episode_steps=1)
    env = gymnasium.make(RANDOM)
    try:
        direct = [env.reset(seed=s)[0]["odometry"].tobytes() for s in (40, 41, 42)]
    finally:
        env.close()
    assert starts == direct and len(set(starts)) == 3


def test_the_expert_evaluation_is_reproducible():
    a = evaluate(ViewpointExpert.for_id(RANDOM), RANDOM, episodes=3, seed=7)
    b = evaluate(ViewpointExpert.for_id(RANDOM), RANDOM, episodes=3, seed=7)
    assert a == b and a.success_rate == 1.0
    # A successful episode returns its start's distance plus the bonus (the reward telescopes).
    assert all(9.9 < e.ret < 20.0 for e in a.episodes)


def test_bad_episode_counts_are_refused():
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="episodes"):
            evaluate(_still, LAB, episodes=bad)


# -- wrappers -------------------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
def test_the_learning_env_passes_check_env_and_is_normalised():
    env = learning_env(RANDOM)
    try:
        check_env(env, skip_render_check=True)  # the wrapped env: normalised, no warning
        assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
        assert env.observation_space.shape == (len(FEATURES),)
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        for _ in range(5):
            obs, *_ = env.step(env.action_space.sample())
            assert env.observation_space.contains(obs)
    finally:
        env.close()


def test_features_invert_to_the_observation():
    env = learning_env(RANDOM)
    try:
        wrapper = env
        assert isinstance(wrapper, PolicyObservation)
        bare = env.unwrapped
        x0, y0, x1, y1 = bare.world.floor_bounds
        reach = math.hypot(x1 - x0, y1 - y0)
        inner = gymnasium.make(RANDOM)
        raw, _ = inner.reset(seed=3)
        inner.close()
        f = wrapper.features(raw)
        x, y, th = (float(v) for v in raw["odometry"])
        assert (x0 + x1) / 2 + f[0] * (x1 - x0) / 2 == pytest.approx(x, abs=1e-5)
        assert (y0 + y1) / 2 + f[1] * (y1 - y0) / 2 == pytest.approx(y, abs=1e-5)
        assert math.atan2(f[3], f[2]) == pytest.approx(th, abs=1e-6)
        assert f[4] * reach == pytest.approx(float(raw["goal"][0]), abs=1e-4)
        assert f[5] * reach == pytest.approx(float(raw["goal"][1]), abs=1e-4)
        bearing = math.atan2(float(raw["goal"][1]), float(raw["goal"][0]))
        assert math.atan2(f[7], f[6]) == pytest.approx(bearing, abs=1e-6)
    finally:
        env.close()


def test_normalised_actions_reach_the_robot_at_full_scale():
    env = learning_env(LAB)
    try:
        env.reset(seed=0)
        env.step(np.array([1.0, -1.0], dtype=np.float32))
        v, w = env.unwrapped._tommy.commanded
        assert v == pytest.approx(0.6, abs=1e-6) and w == pytest.approx(-2.0, abs=1e-6)
        env.step(np.array([-0.5, 0.25], dtype=np.float32))
        v, w = env.unwrapped._tommy.commanded
        assert v == pytest.approx(-0.3, abs=1e-6) and w == pytest.approx(0.5, abs=1e-6)
    finally:
        env.close()


class _Constant:
    """A stand-in for a trained model: always the same normalised action."""

    def __init__(self, action):
        self.action = np.asarray(action, dtype=np.float32)
        self.seen = []

    def predict(self, observation, deterministic=True):
        self.seen.append(observation)
        return self.action, None


def test_a_learned_policy_maps_back_to_the_bare_action_space():
    model = _Constant([0.5, -0.25])
    policy = LearnedPolicy(model, LAB)
    env = gymnasium.make(LAB)
    try:
        obs, _ = env.reset(seed=0)
        assert policy(obs).tolist() == pytest.approx([0.3, -0.5])
        assert model.seen[-1].shape == (len(FEATURES),)
        # Out-of-range outputs are clipped to the box, as the training wrapper clips them.
        model.action = np.array([3.0, -7.0], dtype=np.float32)
        assert policy(obs).tolist() == pytest.approx([0.6, -2.0])
    finally:
        env.close()


def test_a_learned_policy_with_the_camera_sees_image_and_vector():
    model = _Constant([0.0, 0.0])
    policy = LearnedPolicy(model, LAB, camera=True)
    env = gymnasium.make(LAB, camera=True)
    try:
        obs, _ = env.reset(seed=0)
        policy(obs)
        seen = model.seen[-1]
        assert set(seen) == {"image", "vector"}
        assert seen["image"] is obs["image"] and seen["vector"].shape == (len(FEATURES),)
    finally:
        env.close()


def test_policy_observation_refuses_another_environment():
    with pytest.raises(ValueError, match="odometry"):
        PolicyObservation(gymnasium.make("CartPole-v1"))


# -- the curriculum and the path-shaped reward ----------------------------------------------------


def test_random_starts_keep_to_the_start_distance_band():
    scene = load_scene("cornell_lab")
    region = shrink(complete_visibility(scene.environment, scene.region("doorway")), 0.1)
    env = gymnasium.make(RANDOM, start_distance=(0.5, 1.0))
    try:
        near = []
        for seed in range(10):
            _, info = env.reset(seed=seed)
            x, y, _ = info["true_pose"]
            near.append(region.distance(shapely.Point(x, y)))
        env.unwrapped.set_start_distance((3.0, 4.0))
        far = []
        for seed in range(10):
            _, info = env.reset(seed=seed)
            x, y, _ = info["true_pose"]
            far.append(region.distance(shapely.Point(x, y)))
        env.unwrapped.set_start_distance(None)
        anywhere = [env.reset(seed=s)[1]["distance"] for s in range(30)]
    finally:
        env.close()
    assert all(0.5 - 1e-9 <= d <= 1.0 + 1e-9 for d in near)
    assert all(3.0 - 1e-9 <= d <= 4.0 + 1e-9 for d in far)
    assert min(anywhere) < 0.5 and max(anywhere) > 1.0  # the band was really lifted


def test_the_path_shaped_reward_telescopes_to_the_potentials():
    env = gymnasium.make(LAB, shaping="path", max_episode_steps=30)
    rng = np.random.default_rng(1)
    try:
        _, info = env.reset(seed=0)
        first = info["potential"]
        assert first > info["distance"] + 0.1  # furniture in the way: longer than straight
        total, bumps = 0.0, 0
        for _ in range(30):
            action = rng.uniform([-0.2, -1.0], [0.5, 1.0]).astype(np.float32)
            _, r, term, trunc, info = env.step(action)
            total += r
            bumps += info["bumped"]
            if term or trunc:
                break
        bonus = 10.0 * info["success"] - 1.0 * bumps
        assert total == pytest.approx(first - info["potential"] + bonus, abs=1e-9)
    finally:
        env.close()


def test_a_clearance_in_the_path_potential_takes_the_wide_way_round():
    """From tommy-west the shortest path squeezes west of the coffee table (0.6 m between it and
    the cabinet for a 0.43 m disc); 0.1 m of clearance closes that gap: the way is longer."""
    from sim.envs.geodesic import PathDistance
    from sim.envs.viewpoint_region import viewpoint_region

    potentials = []
    for clearance in (0.0, 0.1):
        env = gymnasium.make(LAB, shaping="path", shaping_clearance=clearance)
        try:
            _, info = env.reset(seed=0)
            potentials.append(info["potential"])
        finally:
            env.close()
    region = viewpoint_region("cornell_lab", "doorway", 0.1)
    scene = load_scene("cornell_lab")
    for clearance, value in zip((0.0, 0.1), potentials, strict=True):
        assert value == pytest.approx(
            PathDistance(scene.environment, region, 0.215 + clearance)(1.8, 4.2), abs=1e-9
        )
    assert potentials[1] > potentials[0] + 2.0
    with pytest.raises(SceneError, match="shaping_clearance"):
        gymnasium.make(LAB, shaping="path", shaping_clearance=-0.1)

"""sim.envs.expert: the paper's pipeline as a policy, the bar for learned ones.

Oracles: complete visibility by its definition (``oracles_envs.sees_goal``: the hull of the
position and the goal in the room, clear of obstacles) and a hand-computed heading error at the
end of every episode, independent of the environment's own success flag; the region's
boundary distance for the margin; a replay of the recorded observations into a fresh expert
that never saw an environment (the actions are a function of the observations alone); an ideal
unicycle integrated in closed form for the follower.
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
import shapely
from oracles_envs import heading_error, sees_goal

import sim.envs
from sim.envs.evaluation import evaluate
from sim.envs.expert import ViewpointExpert, WaypointFollower
from sim.envs.viewpoint import env_config
from sim.envs.viewpoint_region import viewpoint_region

IDS = sorted(sim.envs.ENV_IDS)


def _episode(env_id: str, seed: int, expert: ViewpointExpert, **kwargs):
    """Run one episode; returns the (observation, action) pairs and the last info."""
    env = gymnasium.make(env_id, **kwargs)
    pairs = []
    try:
        obs, info = env.reset(seed=seed)
        while True:
            action = expert(obs)
            pairs.append((obs, action))
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                return pairs, info, term
    finally:
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_the_expert_reaches_a_true_viewpoint_on_every_id(env_id):
    config = env_config(env_id)
    goal = config["goal"]
    seeds = range(4) if config["start"] is None else range(1)
    for seed in seeds:
        expert = ViewpointExpert.for_id(env_id)
        pairs, info, terminated = _episode(env_id, seed, expert)
        assert terminated and info["success"] and not info["bumped"], (env_id, seed, info)
        x, y, t = info["true_pose"]
        # Checked by the definitions, not by the environment's flag.
        assert sees_goal(config["scene"], goal, x, y)
        target = expert.goal_centroid
        assert heading_error((x, y, t), target) <= config["facing_tolerance"]
        assert expert.plans == 1 and not expert.failures
        assert len(pairs) < sim.envs.MAX_EPISODE_STEPS[env_id] // 2


def test_actions_are_a_function_of_the_observations_alone():
    """Replay the observations into an expert built from the configuration only: same actions."""
    env_id = "visplan/LabViewpointRandom-v0"
    pairs, info, _ = _episode(env_id, 5, ViewpointExpert.for_id(env_id))
    assert info["success"] and len(pairs) > 10
    replay = ViewpointExpert(env_config(env_id))
    for obs, action in pairs:
        assert replay(obs).tobytes() == action.tobytes()


def test_lying_odometry_misleads_it():
    """The expert believes the observation: shift the odometry and the actions change."""
    env_id = "visplan/LabViewpoint-v0"
    pairs, _, _ = _episode(env_id, 0, ViewpointExpert.for_id(env_id))
    honest = ViewpointExpert.for_id(env_id)
    shifted = ViewpointExpert.for_id(env_id)
    differ = 0
    for obs, _ in pairs[:20]:
        moved = dict(obs, odometry=obs["odometry"] + np.array([0.0, 0.8, 0.0], np.float32))
        differ += honest(obs).tobytes() != shifted(moved).tobytes()
    assert differ > 5


def test_the_viewpoint_lies_a_margin_inside_the_region_the_env_checks():
    config = env_config("visplan/LabViewpoint-v0")
    region = viewpoint_region(config["scene"], config["goal"], config["position_uncertainty"])
    for margin in (0.05, 0.1, 0.2):
        expert = ViewpointExpert(config, margin=margin)
        expert({"odometry": np.array([1.8, 4.2, 0.0], np.float32), "goal": np.zeros(2, np.float32)})
        assert expert.plan is not None and expert.plan.reachable
        vx, vy, _ = expert.plan.viewpoint
        p = shapely.Point(vx, vy)
        assert region.contains(p)
        assert region.exterior.distance(p) >= margin - 1e-6


def test_a_new_episode_is_noticed_without_reset():
    """An auto-resetting vector environment does not call reset(): a jump in odometry replans."""
    env_id = "visplan/LabViewpointRandom-v0"
    env = gymnasium.make(env_id)
    expert = ViewpointExpert.for_id(env_id)
    successes = 0
    try:
        for seed in (1, 2):
            obs, _ = env.reset(seed=seed)
            while True:
                obs, _, term, trunc, info = env.step(expert(obs))
                if term or trunc:
                    successes += info["success"]
                    break
    finally:
        env.close()
    assert expert.plans == 2 and successes == 2


def test_no_plan_means_standing_still_and_a_recorded_failure():
    config = env_config("visplan/LabViewpoint-v0", position_uncertainty=1.5)
    expert = ViewpointExpert(config)
    obs = {"odometry": np.array([1.8, 4.2, 0.0], np.float32), "goal": np.ones(2, np.float32)}
    assert expert(obs).tolist() == [0.0, 0.0]
    assert expert.failures == ["region-empty"]


def test_the_expert_is_also_the_bar_under_odometry_slip():
    """With 2 % wheel slip the plan is made from a drifting belief; it still mostly works."""
    ev = evaluate(
        ViewpointExpert.for_id("visplan/LabViewpointRandom-v0"),
        "visplan/LabViewpointRandom-v0",
        episodes=6,
        odometry_slip=0.02,
    )
    assert ev.success_rate >= 0.5


# -- the follower --------------------------------------------------------------------------------


def _unicycle(pose, v, w, dt):
    """Exact integration of a unicycle holding (v, w) for dt."""
    x, y, t = pose
    if abs(w) < 1e-12:
        return x + v * dt * math.cos(t), y + v * dt * math.sin(t), t
    r = v / w
    return (
        x + r * (math.sin(t + w * dt) - math.sin(t)),
        y - r * (math.cos(t + w * dt) - math.cos(t)),
        t + w * dt,
    )


def test_the_follower_drives_an_ideal_unicycle_through_every_waypoint():
    square = [(2.0, 0.0), (2.0, 2.0), (0.0, 2.0), (0.0, 0.0)]
    f = WaypointFollower(square, 0.25, speed=0.6, turn_rate=2.0)
    pose = (0.0, 0.0, 0.0)
    closest = [math.inf] * len(square)
    for _ in range(200):
        v, w = f(pose)
        assert 0.0 <= v <= 0.6 + 1e-12 and abs(w) <= 2.0 + 1e-12
        pose = _unicycle(pose, v, w, 0.25)
        for i, q in enumerate(square):
            closest[i] = min(closest[i], math.dist(q, pose[:2]))
        if f.done:
            break
    assert f.done
    assert max(closest) <= f.reach + 1e-9


def test_the_follower_turns_on_the_spot_when_far_off_the_heading():
    f = WaypointFollower([(-1.0, 0.0)], 0.25)
    v, w = f((0.0, 0.0, 0.0))  # the waypoint is straight behind
    assert v == 0.0 and w == pytest.approx(2.0)  # the turn-rate limit
    v, w = f((0.0, 0.0, math.pi - 0.01))  # nearly aligned: drives, steering out the rest
    assert v > 0.0 and abs(w) < 0.1

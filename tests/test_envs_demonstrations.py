"""The expert's demonstrations for behaviour cloning, tested without torch.

Oracles: a separate replay of the same seeded episodes, written here with ``gymnasium.make``, a
fresh :class:`PolicyObservation` and a fresh expert (the features must be that wrapper's output,
bit for bit, and the actions the expert's own); the affine map from the bare action box's
bounds written out by hand (``low + (a + 1) (high - low) / 2``) to undo the normalisation;
a fresh expert per state for the labels of states another driver reached.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import sim.envs  # noqa: F401  (registers the ids)
from sim.envs.demonstrations import (
    DemonstrationError,
    Demonstrations,
    collect,
    normalise,
    rollout,
)
from sim.envs.expert import ViewpointExpert
from sim.envs.wrappers import FEATURES, PolicyObservation

pytestmark = pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")

LAB = "visplan/LabViewpoint-v0"
RANDOM = "visplan/LabViewpointRandom-v0"


def _replay(env_id, episodes, seed, **kwargs):
    """The expert's episodes, step by step: (features, bare actions) by hand."""
    env = gymnasium.make(env_id, **kwargs)
    wrapper = PolicyObservation(gymnasium.make(env_id, **kwargs))
    feats, acts = [], []
    for i in range(episodes):
        expert = ViewpointExpert.for_id(env_id, **kwargs)
        obs, _ = env.reset(seed=seed + i)
        done = False
        while not done:
            a = expert(obs)
            feats.append(wrapper.observation(obs))
            acts.append(np.array(a, dtype=np.float64))
            obs, _, terminated, truncated, _ = env.step(a)
            done = terminated or truncated
    low = env.unwrapped.action_space.low.astype(np.float64)
    high = env.unwrapped.action_space.high.astype(np.float64)
    env.close()
    wrapper.close()
    return np.array(feats), np.array(acts), low, high


def _unscale(a, low, high):
    return low + (np.asarray(a, dtype=np.float64) + 1.0) * (high - low) / 2.0


def test_features_and_actions_are_the_wrapper_and_the_expert_of_a_separate_replay():
    d = collect(RANDOM, 3, seed=5)
    feats, acts, low, high = _replay(RANDOM, 3, 5)
    assert d.features.shape == (len(feats), len(FEATURES)) and d.features.dtype == np.float32
    np.testing.assert_array_equal(d.features, feats)
    assert d.actions.shape == (len(acts), 2)
    assert np.all(np.abs(d.actions) <= 1.0)
    np.testing.assert_allclose(_unscale(d.actions, low, high), acts, atol=1e-6)
    # The expert moves: the normalised actions are not all one value.
    assert np.ptp(d.actions[:, 0]) > 0.5 and np.ptp(d.actions[:, 1]) > 0.5


def test_episodes_lengths_and_success_are_consistent():
    d = collect(RANDOM, 4, seed=2)
    assert len(d) == int(d.lengths.sum())
    assert d.episode.tolist() == [i for i, n in enumerate(d.lengths) for _ in range(n)]
    assert d.success.tolist() == [True] * 4  # the expert succeeds on every lab episode
    # Each episode starts where env.reset(seed) puts the robot.
    env = PolicyObservation(gymnasium.make(RANDOM))
    starts = np.flatnonzero(np.diff(np.r_[-1, d.episode]))
    for i, k in enumerate(starts):
        first, _ = env.reset(seed=2 + i)
        np.testing.assert_array_equal(d.features[k], first)
    env.close()


def test_the_normalisation_maps_the_box_onto_minus_one_one():
    low, high = np.array([-0.6, -2.0]), np.array([0.6, 2.0])
    np.testing.assert_allclose(normalise(low, low, high), [-1.0, -1.0])
    np.testing.assert_allclose(normalise(high, low, high), [1.0, 1.0])
    np.testing.assert_allclose(normalise([0.3, -0.5], low, high), [0.5, -0.25], atol=1e-7)
    # Outside the box: clipped, as the environment clips it.
    np.testing.assert_allclose(normalise([5.0, -9.0], low, high), [1.0, -1.0])


def test_the_same_seed_gives_the_same_arrays_and_another_seed_others():
    a, b = collect(RANDOM, 2, seed=7), collect(RANDOM, 2, seed=7)
    for name in ("features", "actions", "episode", "success", "lengths"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    c = collect(RANDOM, 2, seed=8)
    assert c.features.shape != a.features.shape or not np.array_equal(c.features, a.features)
    # Episode i is seed + i: the second episode of seed 7 is the first of seed 8.
    second = a.features[a.episode == 1]
    np.testing.assert_array_equal(second, c.features[c.episode == 0])


def test_another_driver_is_labelled_by_a_fresh_plan_at_every_state():
    # A driver that backs away from the region: the labels are the first action of a fresh
    # expert's plan from each pose, not what the expert would do on its start-of-episode plan.
    back = np.array([-0.6, 0.0], dtype=np.float32)

    def reverse(obs, features):
        return back

    steps = 9
    d = rollout(LAB, 1, reverse, seed=0, max_episode_steps=steps)
    env = gymnasium.make(LAB, max_episode_steps=steps)
    wrapper = PolicyObservation(gymnasium.make(LAB))
    low = env.unwrapped.action_space.low.astype(np.float64)
    high = env.unwrapped.action_space.high.astype(np.float64)
    persistent = ViewpointExpert.for_id(LAB)
    obs, _ = env.reset(seed=0)
    labels, kept, feats = [], [], []
    for _ in range(steps):
        labels.append(ViewpointExpert.for_id(LAB)(obs))
        kept.append(persistent(obs))
        feats.append(wrapper.observation(obs))
        obs, *_ = env.step(back)
    env.close()
    wrapper.close()
    assert d.lengths.tolist() == [steps] and d.success.tolist() == [False]
    np.testing.assert_array_equal(d.features, np.array(feats))
    np.testing.assert_allclose(_unscale(d.actions, low, high), np.array(labels), atol=1e-6)
    # The case discriminates: the start-of-episode plan would have labelled some steps otherwise.
    assert not np.allclose(np.array(kept), np.array(labels), atol=1e-4)
    # The robot moved (the driver drove): the position changes along the episode.
    assert np.ptp(d.features[:, 0]) + np.ptp(d.features[:, 1]) > 0.02


def test_concatenate_renumbers_the_episodes():
    a, b = collect(RANDOM, 2, seed=0), collect(RANDOM, 1, seed=10)
    c = Demonstrations.concatenate([a, b])
    assert len(c) == len(a) + len(b)
    assert c.episode.tolist() == a.episode.tolist() + [2] * len(b)
    assert c.lengths.tolist() == a.lengths.tolist() + b.lengths.tolist()
    with pytest.raises(DemonstrationError, match="parts"):
        Demonstrations.concatenate([])


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [
        ((RANDOM, 0), {}, "episodes"),
        ((RANDOM, 1.5), {}, "episodes"),
        ((RANDOM, True), {}, "episodes"),
        ((RANDOM, 1), {"seed": -1}, "seed"),
        ((RANDOM, 1), {"seed": "0"}, "seed"),
        (("visplan/NoSuch-v0", 1), {}, "env_id"),
        ((3, 1), {}, "env_id"),
        ((RANDOM, 1), {"camera": True}, "camera"),
    ],
)
def test_bad_arguments_are_a_value_error_naming_them(args, kwargs, name):
    with pytest.raises(DemonstrationError, match=name) as info:
        collect(*args, **kwargs)
    assert isinstance(info.value, ValueError)

"""Demonstrations of the planner's expert, as a learner sees them: for behaviour cloning.

:func:`collect` runs :class:`sim.envs.expert.ViewpointExpert` (the paper's pipeline, sections
6.2-6.3: ``plan_viewpoint`` from the observed pose, then the path follower) on seeded episodes
and records, at every step, what a policy trained on :func:`sim.envs.wrappers.learning_env`
would see and should do:

- the *features*: exactly :meth:`sim.envs.wrappers.PolicyObservation.observation` of the
  observation the expert acted on (a float32 vector in [-1, 1], see
  :data:`sim.envs.wrappers.FEATURES`);
- the *action*: the expert's ``(v [m/s], omega [rad/s])`` normalised to [-1, 1] by the affine
  map of the bare action box onto [-1, 1], the inverse of :class:`~sim.envs.wrappers.
  LearnedPolicy`'s scaling, so a model that reproduces these numbers drives as the expert does.

The expert drives the environment under ``learning_env``'s wrappers (the registered id with its
time limit), so the episodes are the ones :func:`sim.envs.evaluation.evaluate` would run with
the same seeds: episode ``i`` is reset with ``seed + i``.

:func:`label` gives the expert's normalised action for states it did not reach itself (a
learner drove there; DAgger): it forgets its plan and plans afresh from each observed pose,
because a plan made at the start of the episode no longer fits a robot the learner has moved.

No torch here: tested in CI without the ``rl`` extra.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.wrappers import RescaleAction

from sim.envs.expert import ViewpointExpert
from sim.envs.wrappers import FEATURES, PolicyObservation, learning_env

__all__ = [
    "DemonstrationError",
    "Demonstrations",
    "collect",
    "label",
    "normalise",
    "rollout",
]


#: Arguments of ``gymnasium.make`` itself, not of the environment (the expert does not take them).
_MAKE_ARGS = ("max_episode_steps", "disable_env_checker", "render_mode")


class DemonstrationError(ValueError):
    """A bad argument to :func:`collect` or :func:`rollout` (the message names it)."""


@dataclass(frozen=True)
class Demonstrations:
    """Steps of seeded episodes: what the policy saw and the normalised action taken.

    Attributes
    ----------
    features : ndarray, shape (n, 8), float32
        :class:`PolicyObservation`'s vector of each observation acted on, in [-1, 1].
    actions : ndarray, shape (n, 2), float32
        The action taken, normalised to [-1, 1] (``-1`` the bare box's low bound, ``+1`` its
        high bound).
    episode : ndarray, shape (n,), int64
        Which episode (0-based) each step belongs to.
    success : ndarray, shape (episodes,), bool
        Whether each episode ended in success.
    lengths : ndarray, shape (episodes,), int64
        Steps of each episode.
    seed : int
        Episode ``i`` was reset with ``seed + i``.
    """

    features: np.ndarray
    actions: np.ndarray
    episode: np.ndarray
    success: np.ndarray
    lengths: np.ndarray
    seed: int

    def __len__(self) -> int:
        return int(self.features.shape[0])

    @staticmethod
    def concatenate(parts: Sequence[Demonstrations]) -> Demonstrations:
        """The steps of several sets, one after the other (episodes renumbered in order)."""
        if not parts:
            raise DemonstrationError("Demonstrations.concatenate: parts must not be empty")
        offsets = np.cumsum([0, *(len(p.lengths) for p in parts[:-1])])
        return Demonstrations(
            np.concatenate([p.features for p in parts]),
            np.concatenate([p.actions for p in parts]),
            np.concatenate([p.episode + o for p, o in zip(parts, offsets, strict=True)]),
            np.concatenate([p.success for p in parts]),
            np.concatenate([p.lengths for p in parts]),
            parts[0].seed,
        )


def _box(env: Any) -> tuple[np.ndarray, np.ndarray]:
    space = env.unwrapped.action_space
    assert isinstance(space, spaces.Box)
    return space.low.astype(np.float64), space.high.astype(np.float64)


def normalise(action: Any, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """``action`` in the box ``[low, high]`` mapped affinely onto [-1, 1] (clipped to it first,
    as the environment clips what it is given)."""
    a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), low, high)
    return (2.0 * (a - low) / (high - low) - 1.0).astype(np.float32)


def _check(episodes: Any, seed: Any, env_kwargs: Mapping[str, Any], who: str) -> None:
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise DemonstrationError(f"{who}: episodes must be an integer >= 1, got {episodes!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise DemonstrationError(f"{who}: seed must be an integer >= 0, got {seed!r}")
    if env_kwargs.get("camera"):
        raise DemonstrationError(
            f"{who}: camera=True is not supported (the demonstrations are the feature vector)"
        )


def _wrapped(env_id: Any, env_kwargs: Mapping[str, Any], who: str) -> PolicyObservation:
    if not isinstance(env_id, str):
        raise DemonstrationError(f"{who}: env_id must be a registered id (str), got {env_id!r}")
    import gymnasium

    if env_id not in gymnasium.registry:
        raise DemonstrationError(f"{who}: env_id {env_id!r} is not a registered id")
    env = learning_env(env_id, **env_kwargs)
    assert isinstance(env, PolicyObservation)
    return env


def label(expert: ViewpointExpert, observation: Mapping[str, np.ndarray]) -> np.ndarray:
    """The expert's bare action at a state it did not drive to: planned afresh from its pose."""
    expert.reset()
    return np.asarray(expert(observation), dtype=np.float32)


def rollout(
    env_id: str,
    episodes: int,
    driver: Callable[[Mapping[str, np.ndarray], np.ndarray], np.ndarray] | None = None,
    *,
    seed: int = 0,
    **env_kwargs: Any,
) -> Demonstrations:
    """Seeded episodes labelled by the expert; the expert drives, or ``driver`` does (DAgger).

    Parameters
    ----------
    env_id
        A registered viewpoint id.
    episodes
        How many episodes (>= 1); episode ``i`` is reset with ``seed + i``.
    driver
        ``None``: the expert drives and labels its own steps, keeping its plan through the
        episode (as :func:`sim.envs.evaluation.evaluate` runs it). Otherwise ``driver(obs,
        features)`` returns the bare action taken, and each step is labelled by :func:`label`
        (the expert's plan made afresh from the observed pose).
    seed
        Seed of the first episode (>= 0).
    **env_kwargs
        Passed to :func:`learning_env` (and so to ``gymnasium.make``).

    Returns
    -------
    Demonstrations
        The expert's normalised actions (not the driver's) at every step.
    """
    _check(episodes, seed, env_kwargs, "rollout")
    env = _wrapped(env_id, env_kwargs, "rollout")
    # The expert acts in the environment under RescaleAction: the registered id, bare actions.
    rescale = env.env
    assert isinstance(rescale, RescaleAction)
    bare = rescale.env
    low, high = _box(env)
    expert = ViewpointExpert.for_id(
        env_id, **{k: v for k, v in env_kwargs.items() if k not in _MAKE_ARGS}
    )
    feats: list[np.ndarray] = []
    acts: list[np.ndarray] = []
    which: list[int] = []
    success: list[bool] = []
    lengths: list[int] = []
    try:
        for i in range(episodes):
            expert.reset()
            obs, _ = bare.reset(seed=seed + i)
            n = 0
            while True:
                f = np.asarray(env.observation(obs), dtype=np.float32)
                if driver is None:
                    taken = expert(obs)
                    wanted = taken
                else:
                    wanted = label(expert, obs)
                    taken = driver(obs, f)
                feats.append(f)
                acts.append(normalise(wanted, low, high))
                which.append(i)
                obs, _, terminated, truncated, info = bare.step(taken)
                n += 1
                if terminated or truncated:
                    success.append(bool(info["success"]))
                    lengths.append(n)
                    break
    finally:
        env.close()
    return Demonstrations(
        np.stack(feats).reshape(-1, len(FEATURES)),
        np.stack(acts).reshape(-1, 2),
        np.asarray(which, dtype=np.int64),
        np.asarray(success, dtype=bool),
        np.asarray(lengths, dtype=np.int64),
        int(seed),
    )


def collect(env_id: str, episodes: int, seed: int = 0, **env_kwargs: Any) -> Demonstrations:
    """The expert's own seeded episodes of ``env_id`` (see :func:`rollout` with no driver).

    Examples
    --------
    >>> import sim.envs
    >>> d = collect("visplan/LabViewpoint-v0", 1)
    >>> d.features.shape[1], d.actions.shape[1], bool(d.success[0]), len(d) == int(d.lengths[0])
    (8, 2, True, True)
    """
    _check(episodes, seed, env_kwargs, "collect")
    return rollout(env_id, episodes, None, seed=seed, **env_kwargs)

"""Measuring a policy on a viewpoint environment: success rate, return, episode length, bumps.

One procedure for every policy, the classical expert (:class:`sim.envs.expert.ViewpointExpert`)
and a learned one alike, so their figures compare: episode ``i`` of an evaluation starts with
``env.reset(seed=seed + i)``, the policy sees only the observations, and the figures come from
what the environment returns (rewards, ``terminated``, ``truncated``, ``info["success"]``,
``info["bumped"]``).

A *policy* is a callable ``action = policy(observation)``; if it has a ``reset()`` method, it
is called before each episode.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

__all__ = ["Episode", "Evaluation", "evaluate", "run_episode"]

Policy = Callable[[Mapping[str, np.ndarray]], Any]


@dataclass(frozen=True)
class Episode:
    """One episode: ``ret`` (sum of rewards), ``length`` [steps], ``success``, ``bumps``
    (steps during which the bumper was pressed), ``truncated`` (ended by the step limit)."""

    ret: float
    length: int
    success: bool
    bumps: int
    truncated: bool


@dataclass(frozen=True)
class Evaluation:
    """The figures of a policy over seeded episodes of one environment id.

    Attributes
    ----------
    env_id : str
    seed : int
        Episode ``i`` was reset with ``seed + i``.
    episodes : tuple of Episode
    """

    env_id: str
    seed: int
    episodes: tuple[Episode, ...]

    @property
    def success_rate(self) -> float:
        """Fraction of episodes that ended in success, in [0, 1]."""
        return float(np.mean([e.success for e in self.episodes]))

    @property
    def mean_return(self) -> float:
        """Mean of the episodes' returns."""
        return float(np.mean([e.ret for e in self.episodes]))

    @property
    def mean_length(self) -> float:
        """Mean episode length [steps], every episode counted."""
        return float(np.mean([e.length for e in self.episodes]))

    @property
    def mean_success_length(self) -> float:
        """Mean length of the successful episodes [steps] (NaN when none succeeded)."""
        ok = [e.length for e in self.episodes if e.success]
        return float(np.mean(ok)) if ok else math.nan

    @property
    def bumps(self) -> int:
        """Steps with a bump, summed over the episodes."""
        return sum(e.bumps for e in self.episodes)

    def to_dict(self) -> dict[str, Any]:
        """The summary figures as plain JSON-ready values."""
        msl = self.mean_success_length
        return {
            "env_id": self.env_id,
            "seed": self.seed,
            "episodes": len(self.episodes),
            "success_rate": self.success_rate,
            "mean_return": self.mean_return,
            "mean_length": self.mean_length,
            "mean_success_length": None if math.isnan(msl) else msl,
            "bumps": self.bumps,
            "truncated": sum(e.truncated for e in self.episodes),
        }


def run_episode(env: gymnasium.Env[Any, Any], policy: Policy, seed: int | None) -> Episode:
    """Run ``policy`` in ``env`` for one episode reset with ``seed``."""
    reset = getattr(policy, "reset", None)
    if callable(reset):
        reset()
    obs, _ = env.reset(seed=seed)
    ret = 0.0
    length = bumps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        ret += float(reward)
        length += 1
        bumps += bool(info["bumped"])
        if terminated or truncated:
            return Episode(ret, length, bool(info["success"]), bumps, bool(truncated))


def evaluate(
    policy: Policy,
    env_id: str,
    *,
    episodes: int = 100,
    seed: int = 0,
    **env_kwargs: Any,
) -> Evaluation:
    """Run ``episodes`` seeded episodes of ``gymnasium.make(env_id, **env_kwargs)``.

    Parameters
    ----------
    policy
        ``action = policy(observation)``, with an optional ``reset()``.
    env_id
        A registered id.
    episodes
        How many episodes (>= 1).
    seed
        Episode ``i`` is reset with ``seed + i``.
    **env_kwargs
        Passed to ``gymnasium.make`` (``max_episode_steps`` included).

    Returns
    -------
    Evaluation
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"evaluate: episodes must be an integer >= 1, got {episodes!r}")
    env = gymnasium.make(env_id, **env_kwargs)
    try:
        runs = tuple(run_episode(env, policy, seed + i) for i in range(episodes))
    finally:
        env.close()
    return Evaluation(env_id, seed, runs)

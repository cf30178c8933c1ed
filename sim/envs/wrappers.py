"""What a learning agent sees and does: normalised observations and actions in [-1, 1].

Neural policies learn faster from inputs of order one and from a symmetric, normalised action
box; the viewpoint environments speak in metres and radians. These wrappers change the units,
never the information or the task:

- :class:`PolicyObservation` turns the ``Dict`` observation into a vector in [-1, 1]: the
  odometry position scaled to the floor's bounds, the heading as ``(cos, sin)`` (no jump at
  pi), the goal's centroid in the robot frame scaled by the floor's diagonal, and its bearing
  as ``(cos, sin)``. Every entry is a function of the observation alone. With the camera, the
  observation stays a ``Dict`` of ``"image"`` (unchanged) and ``"vector"``.
- :func:`learning_env` makes an id and wraps it: ``RescaleAction`` to [-1, 1] (gymnasium's
  own), then :class:`PolicyObservation`.
- :class:`LearnedPolicy` turns a model trained on :func:`learning_env` (anything with
  Stable-Baselines3's ``predict``) back into a policy for the bare environment, so that it is
  evaluated by exactly the procedure the expert is (:func:`sim.envs.evaluation.evaluate`).

None of this imports torch: it is tested without the ``rl`` extra.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.wrappers import RescaleAction

__all__ = ["FEATURES", "LearnedPolicy", "PolicyObservation", "learning_env"]

#: The entries of the feature vector, in order.
FEATURES = ("x", "y", "cos_theta", "sin_theta", "goal_ahead", "goal_left", "cos_goal", "sin_goal")


class PolicyObservation(
    gymnasium.ObservationWrapper[Any, Any, Any], gymnasium.utils.RecordConstructorArgs
):
    """The viewpoint environment's observation as a vector in [-1, 1] (see :data:`FEATURES`).

    Parameters
    ----------
    env
        A viewpoint environment (possibly wrapped), whose observation space is the ``Dict`` of
        ``"odometry"``, ``"goal"`` and optionally ``"image"``.
    """

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self)  # so that env.spec can rebuild it
        gymnasium.ObservationWrapper.__init__(self, env)
        space = env.observation_space
        if not isinstance(space, spaces.Dict) or "odometry" not in space.spaces:
            raise ValueError(
                f"PolicyObservation: expected a viewpoint environment's Dict observation with "
                f"'odometry' and 'goal', got {space}"
            )
        odo = space["odometry"]
        goal = space["goal"]
        assert isinstance(odo, spaces.Box) and isinstance(goal, spaces.Box)
        self._centre = ((odo.low[:2] + odo.high[:2]) / 2).astype(np.float64)
        self._half = ((odo.high[:2] - odo.low[:2]) / 2).astype(np.float64)
        self._reach = float(goal.high[0])
        vector = spaces.Box(-1.0, 1.0, shape=(len(FEATURES),), dtype=np.float32)
        self._image = "image" in space.spaces
        if self._image:
            self.observation_space = spaces.Dict({"image": space["image"], "vector": vector})
        else:
            self.observation_space = vector

    def features(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """The feature vector (float32, in [-1, 1]) of one ``Dict`` observation."""
        x, y, th = (float(v) for v in observation["odometry"])
        gx, gy = (float(v) for v in observation["goal"])
        bearing = math.atan2(gy, gx)
        f = np.array(
            [
                (x - self._centre[0]) / self._half[0],
                (y - self._centre[1]) / self._half[1],
                math.cos(th),
                math.sin(th),
                gx / self._reach,
                gy / self._reach,
                math.cos(bearing),
                math.sin(bearing),
            ],
            dtype=np.float32,
        )
        return np.clip(f, -1.0, 1.0)

    def observation(self, observation: Mapping[str, np.ndarray]) -> Any:
        """The wrapped observation: the vector, or ``{"image", "vector"}`` with the camera."""
        f = self.features(observation)
        if self._image:
            return {"image": observation["image"], "vector": f}
        return f


def learning_env(env_id: str, **kwargs: Any) -> gymnasium.Env[Any, Any]:
    """``gymnasium.make(env_id, **kwargs)`` with actions in [-1, 1] and :class:`PolicyObservation`.

    Examples
    --------
    >>> import sim.envs
    >>> env = learning_env("visplan/LabViewpoint-v0")
    >>> env.action_space, env.observation_space.shape
    (Box(-1.0, 1.0, (2,), float32), (8,))
    >>> env.close()
    """
    env = gymnasium.make(env_id, **kwargs)
    one = np.ones(2, dtype=np.float32)  # float32 bounds, as the bare space's
    env = RescaleAction(env, -one, one)
    return PolicyObservation(env)


class LearnedPolicy:
    """A model trained on :func:`learning_env` as a policy of the bare environment.

    ``policy(observation)`` computes the features, asks ``model.predict(features,
    deterministic=deterministic)`` for a normalised action, clips it to [-1, 1] and scales it to
    the bare action space (``(v [m/s], omega [rad/s])``).

    Parameters
    ----------
    model
        Anything with ``predict(observation, deterministic=...) -> (action, state)``, such as a
        Stable-Baselines3 model.
    env_id
        The id it was trained on (its spaces are read from a throwaway instance).
    deterministic
        Use the policy's mean action (True) or sample it.
    **kwargs
        Arguments the training environment was made with (``camera=True``...).
    """

    def __init__(
        self, model: Any, env_id: str, *, deterministic: bool = True, **kwargs: Any
    ) -> None:
        self.model = model
        self.deterministic = bool(deterministic)
        probe = learning_env(env_id, **kwargs)
        try:
            assert isinstance(probe, PolicyObservation)
            self._wrapper = probe
            bare = probe.unwrapped.action_space
            assert isinstance(bare, spaces.Box)
            self._low = bare.low.astype(np.float64)
            self._high = bare.high.astype(np.float64)
        finally:
            probe.close()

    def __call__(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """The bare action for one bare observation."""
        action, _ = self.model.predict(
            self._wrapper.observation(observation), deterministic=self.deterministic
        )
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        return (self._low + (a + 1.0) * 0.5 * (self._high - self._low)).astype(np.float32)

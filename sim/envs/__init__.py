"""Gymnasium environments on the PyBullet testbed (paper sections 3.1 and 6.2-6.3).

Importing this package registers every environment id below; all of them are the one class
:class:`sim.envs.viewpoint.ViewpointEnv` with other keyword arguments (a variant is data, not a
subclass)::

    import gymnasium, sim.envs
    env = gymnasium.make("visplan/LabViewpoint-v0")

================================= =========== =========== ==================== =====
id                                scene       goal region start                steps
================================= =========== =========== ==================== =====
``visplan/LabViewpoint-v0``       cornell_lab doorway     pose tommy-west      400
``visplan/LabViewpointRandom-v0`` cornell_lab doorway     random free poses    400
``visplan/OfficeViewpoint-v0``    office      printer-bay pose tommy-side-room 600
================================= =========== =========== ==================== =====

*steps* is the registered ``max_episode_steps`` (gymnasium's ``TimeLimit``; 0.25 s a step).
:class:`sim.envs.expert.ViewpointExpert` is a classical policy for every id (the paper's
planner and a path follower) and :mod:`sim.envs.evaluation` measures a policy on an id.
"""

from __future__ import annotations

from typing import Any

import gymnasium

__all__ = ["ENV_IDS", "MAX_EPISODE_STEPS"]

_ENTRY = "sim.envs.viewpoint:ViewpointEnv"

#: Every registered id and the keyword arguments it passes to ``ViewpointEnv``.
ENV_IDS: dict[str, dict[str, Any]] = {
    "visplan/LabViewpoint-v0": {"scene": "cornell_lab", "goal": "doorway", "start": "tommy-west"},
    "visplan/LabViewpointRandom-v0": {"scene": "cornell_lab", "goal": "doorway", "start": None},
    "visplan/OfficeViewpoint-v0": {
        "scene": "office",
        "goal": "printer-bay",
        "start": "tommy-side-room",
    },
}

#: The episode length of each id in steps (``TimeLimit``): the office's route is longer.
MAX_EPISODE_STEPS: dict[str, int] = {
    "visplan/LabViewpoint-v0": 400,
    "visplan/LabViewpointRandom-v0": 400,
    "visplan/OfficeViewpoint-v0": 600,
}

for _id, _kwargs in ENV_IDS.items():
    if _id not in gymnasium.registry:  # importing twice (reload) must not warn
        gymnasium.register(
            id=_id,
            entry_point=_ENTRY,
            kwargs=dict(_kwargs),
            max_episode_steps=MAX_EPISODE_STEPS[_id],
        )

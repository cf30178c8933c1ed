"""Gymnasium environments on the PyBullet testbed (paper sections 3.1 and 6.2-6.3).

Importing this package registers every environment id below; all of them are the one class
:class:`sim.envs.viewpoint.ViewpointEnv` with other keyword arguments (a variant is data, not a
subclass)::

    import gymnasium, sim.envs
    env = gymnasium.make("visplan/LabViewpoint-v0")

=============================== ============ ============= ==================
id                              scene        goal region   start
=============================== ============ ============= ==================
``visplan/LabViewpoint-v0``       cornell_lab  doorway       pose tommy-west
``visplan/LabViewpointRandom-v0`` cornell_lab  doorway       random free poses
``visplan/OfficeViewpoint-v0``    office       printer-bay   pose tommy-side-room
=============================== ============ ============= ==================
"""

from __future__ import annotations

from typing import Any

import gymnasium

__all__ = ["ENV_IDS"]

_ENTRY = "sim.envs.viewpoint:ViewpointEnv"

#: Every registered id and the keyword arguments it passes to ``ViewpointEnv``.
ENV_IDS: dict[str, dict[str, Any]] = {
    "visplan/LabViewpoint-v0": {"scene": "cornell_lab", "goal": "doorway", "start": "tommy-west"},
    "visplan/LabViewpointRandom-v0": {"scene": "cornell_lab", "goal": "doorway", "start": None},
    "visplan/OfficeViewpoint-v0": {
        "scene": "office",
        "goal": "printer-bay",
        "start": "tommy-side-room",
        "max_steps": 600,
    },
}

for _id, _kwargs in ENV_IDS.items():
    if _id not in gymnasium.registry:  # importing twice (reload) must not warn
        gymnasium.register(id=_id, entry_point=_ENTRY, kwargs=dict(_kwargs))

"""The PyBullet surveillance testbed (paper section 6). Imports visplan, never the reverse.

Only :mod:`sim.bullet` imports pybullet; everything else speaks in poses, images and scene
objects. The usual entry points are re-exported here::

    from sim import World, TOMMY, LILY, FollowPath, RotateTo, GuardedMove, lily_script
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# Where each re-exported name lives. Imported on first use (PEP 562), so that a sweep's driver,
# which only hands out runs, does not load PyBullet and the behaviours it never uses.
_HOMES = {
    "LilyScript": "sim.lily",
    "lily_script": "sim.lily",
    **dict.fromkeys(
        ("Behaviour", "Sequence", "Status", "Wait", "WaitForBump", "WaitUntil"), "sim.behaviour"
    ),
    "FollowPath": "sim.follow_path",
    **dict.fromkeys(("GuardedMove", "Rotate", "RotateTo", "Translate"), "sim.motion"),
    **dict.fromkeys(("LILY", "TOMMY", "Robot", "RobotSpec"), "sim.robots"),
    **dict.fromkeys(("Event", "RunResult", "World"), "sim.world"),
}

if TYPE_CHECKING:
    from sim.behaviour import Behaviour, Sequence, Status, Wait, WaitForBump, WaitUntil
    from sim.follow_path import FollowPath
    from sim.lily import LilyScript, lily_script
    from sim.motion import GuardedMove, Rotate, RotateTo, Translate
    from sim.robots import LILY, TOMMY, Robot, RobotSpec
    from sim.world import Event, RunResult, World


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


__all__ = [
    "LILY",
    "TOMMY",
    "Behaviour",
    "Event",
    "FollowPath",
    "GuardedMove",
    "LilyScript",
    "Robot",
    "RobotSpec",
    "Rotate",
    "RotateTo",
    "RunResult",
    "Sequence",
    "Status",
    "Translate",
    "Wait",
    "WaitForBump",
    "WaitUntil",
    "World",
    "lily_script",
]

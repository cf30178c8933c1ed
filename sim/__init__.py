"""The PyBullet surveillance testbed (paper section 6). Imports visplan, never the reverse.

Only :mod:`sim.bullet` imports pybullet; everything else speaks in poses, images and scene
objects. The usual entry points are re-exported here::

    from sim import World, TOMMY, LILY, FollowPath, RotateTo, GuardedMove, lily_script
"""

from sim.lily import LilyScript, lily_script
from sim.motion import (
    Behaviour,
    FollowPath,
    GuardedMove,
    Rotate,
    RotateTo,
    Sequence,
    Status,
    Translate,
    Wait,
    WaitForBump,
    WaitUntil,
)
from sim.robots import LILY, TOMMY, Robot, RobotSpec
from sim.world import Event, RunResult, World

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

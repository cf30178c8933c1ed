"""LILY's script (paper 6.4).

    "She is programmed to translate a fixed distance and stop (in the center of the doorway).
    She then waits until her bump sensors are activated. When a bumper is pressed, LILY
    translates a fixed distance in reverse, rotates by 180 degrees, and then translates forward
    a fixed distance in order to leave the room."

:class:`LilyScript` is that sequence of primitives (:mod:`sim.motion`, :mod:`sim.behaviour`),
all on odometry; it logs the events ``entering``, ``in-doorway``, ``waiting``, ``bumped``,
``backing-off``, ``turning``, ``leaving`` and ``left`` on the world's timeline, and keeps its
own list ``(t, kind)`` in :attr:`LilyScript.events`. :func:`lily_script` computes the fixed
entry distance from the map: from her start pose to the centre of the ``doorway`` region.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from sim.behaviour import Behaviour, Sequence, Status, WaitForBump
from sim.motion import Rotate, Translate
from visplan.errors import SceneError

if TYPE_CHECKING:
    from sim.robots import Robot
    from visplan.scene import Scene

__all__ = ["LilyScript", "lily_script"]


class LilyScript(Sequence):
    """Enter, wait for a bump, back off, turn around, leave.

    Parameters
    ----------
    robot : Robot
        LILY.
    enter_distance : float
        Fixed forward distance into the doorway [m].
    back_distance : float
        Fixed distance reversed after the bump [m].
    leave_distance : float
        Fixed forward distance after turning 180 degrees [m].
    speed : float
        Driving speed [m/s].

    Attributes
    ----------
    events : list of (float, str)
        ``(time [s], kind)`` of each phase as it starts, and ``left`` at the end.
    """

    name = "lily-script"
    _PHASES = ("in-doorway", "bumped", "backed-off", "turned", "left")

    def __init__(
        self,
        robot: Robot,
        enter_distance: float,
        *,
        back_distance: float = 0.5,
        leave_distance: float = 1.0,
        speed: float = 0.25,
    ) -> None:
        self.events: list[tuple[float, str]] = []
        super().__init__(
            Translate(robot, enter_distance, speed=speed),
            WaitForBump(robot),
            Translate(robot, -back_distance, speed=speed),
            Rotate(robot, math.pi),
            Translate(robot, leave_distance, speed=speed),
            robot=robot,
            on_step=self._on_step,
        )
        self._next = ("waiting", "backing-off", "turning", "leaving", None)

    def _event(self, now: float, kind: str, **data: object) -> None:
        self.events.append((now, kind))
        assert self.robot is not None
        self.robot.log(kind, **data)

    def on_start(self, now: float) -> None:
        self._event(now, "entering")

    def _on_step(self, index: int, step: Behaviour, now: float) -> None:
        if step.status is not Status.SUCCEEDED:
            self._event(now, "failed", phase=step.name, reason=step.reason)
            return
        data: dict[str, object] = {}
        if self._PHASES[index] == "bumped":
            assert self.robot is not None
            data["by"] = self.robot.bumper.last_contact
        self._event(now, self._PHASES[index], **data)
        following = self._next[index]
        if following is not None:
            self._event(now, following)


def lily_script(
    scene: Scene,
    robot: Robot,
    *,
    region: str = "doorway",
    back_distance: float = 0.5,
    leave_distance: float = 1.0,
    speed: float = 0.25,
) -> LilyScript:
    """LILY's script with the entry distance from her start pose to the region's centre [m].

    The start heading should point at the region (e.g. start at (12.0, 6.0) facing pi in the
    lab's corridor); only the distance along it is used.
    """
    c = scene.region(region).centroid
    x, y, th = robot.start
    enter = (c.x - x) * math.cos(th) + (c.y - y) * math.sin(th)
    if enter <= 0:
        raise SceneError(f"lily_script: region {region!r} is behind LILY's start pose")
    return LilyScript(
        robot, enter, back_distance=back_distance, leave_distance=leave_distance, speed=speed
    )

"""The behaviour protocol and the behaviours that script a run (paper 6.2-6.4).

A *behaviour* is an object with ``tick(now) -> Status``; the world calls it once per control
period (:attr:`sim.world.World.control_period`) until it returns something other than
``Status.RUNNING``, and ``halt()`` when it is abandoned (timeout, reset). Behaviours perceive
the world only through a robot's sensors (:attr:`~sim.robots.Robot.odometry`,
:attr:`~sim.robots.Robot.bumper`, :attr:`~sim.robots.Robot.camera`) and the map; they act
through :meth:`~sim.robots.Robot.command`. None of them reads the ground truth.

- :class:`Status`, :class:`Behaviour`: the protocol; :class:`Periodic`: a background behaviour
  with nothing to do before its ``due`` time (:mod:`sim.schedule` lets it sleep until then).
- :class:`Wait`, :class:`WaitForBump`, :class:`WaitUntil`, :class:`Sequence`: for scripts.

The motion primitives that drive a robot are in :mod:`sim.motion` and :mod:`sim.follow_path`.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sim.robots import Robot

__all__ = [
    "Behaviour",
    "Periodic",
    "Sequence",
    "Status",
    "Wait",
    "WaitForBump",
    "WaitUntil",
]


class Status(str, enum.Enum):
    """The state of a behaviour (a ``str``, so ``status == "succeeded"`` works)."""

    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    TIMEOUT = "timeout"


class Behaviour:
    """Base class: subclasses implement :meth:`on_start` and :meth:`on_tick`.

    Attributes
    ----------
    robot : Robot or None
        The robot it drives (None for pure waits).
    status : Status
    reason : str
        Why it ended (empty while running).
    started_at, finished_at : float or None
        Simulated times [s].
    """

    name = "behaviour"

    def __init__(self, robot: Robot | None = None) -> None:
        self.robot = robot
        self.status = Status.RUNNING
        self.reason = ""
        self.started_at: float | None = None
        self.finished_at: float | None = None

    def on_start(self, now: float) -> None:
        """Called on the first tick, at simulated time ``now`` [s]."""

    def on_tick(self, now: float) -> Status:
        """One control step; return RUNNING to continue."""
        return Status.SUCCEEDED

    def tick(self, now: float) -> Status:
        """Advance the behaviour by one control step at simulated time ``now`` [s]."""
        if self.status is not Status.RUNNING:
            return self.status
        if self.started_at is None:
            self.started_at = now
            self.on_start(now)
        status = self.on_tick(now)
        if status is not Status.RUNNING:
            self.finish(now, status)
        return status

    def finish(self, now: float, status: Status, reason: str | None = None) -> None:
        """Mark the behaviour ended."""
        self.status = status
        self.finished_at = now
        if reason is not None:
            self.reason = reason
        elif not self.reason:
            self.reason = status.value

    def halt(self) -> None:
        """Abandon the behaviour: stop the robot."""
        if self.robot is not None:
            self.robot.stop()


class Periodic(Behaviour):
    """A background behaviour with nothing to do before :attr:`due` [s] of simulated time.

    Until then its :meth:`tick` returns RUNNING without calling :meth:`on_tick`, which must
    itself do nothing and return RUNNING before ``due`` (the skip is only a shortcut, for the
    recorders and stage hands ticked on every control tick of a run); subclasses move ``due``
    on when they act. The first tick always runs.
    """

    due = -math.inf

    def tick(self, now: float) -> Status:
        if now < self.due and self.started_at is not None and self.status is Status.RUNNING:
            return Status.RUNNING
        return super().tick(now)


class Wait(Behaviour):
    """Do nothing for ``duration`` [s] of simulated time."""

    name = "wait"

    def __init__(self, duration: float, robot: Robot | None = None) -> None:
        super().__init__(robot)
        self.duration = float(duration)

    def on_tick(self, now: float) -> Status:
        assert self.started_at is not None
        return (
            Status.SUCCEEDED if now - self.started_at >= self.duration - 1e-12 else Status.RUNNING
        )


class WaitUntil(Behaviour):
    """Succeed once ``predicate()`` is true (checked every control period)."""

    name = "wait-until"

    def __init__(self, predicate: Callable[[], bool], robot: Robot | None = None) -> None:
        super().__init__(robot)
        self.predicate = predicate

    def on_tick(self, now: float) -> Status:
        return Status.SUCCEEDED if self.predicate() else Status.RUNNING


class WaitForBump(Behaviour):
    """Stand still until the robot's bumper is pressed (a new press after the start)."""

    name = "wait-for-bump"

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self._presses = 0

    def on_start(self, now: float) -> None:
        assert self.robot is not None
        self.robot.stop()
        self._presses = self.robot.bumper.presses

    def on_tick(self, now: float) -> Status:
        assert self.robot is not None
        if self.robot.bumper.presses > self._presses:
            self.reason = f"bumped by {self.robot.bumper.last_contact}"
            return Status.SUCCEEDED
        return Status.RUNNING


class Sequence(Behaviour):
    """Run behaviours one after the other; fail as soon as one fails.

    ``on_step(index, behaviour, now)`` (optional) is called when each one ends.
    """

    name = "sequence"

    def __init__(
        self,
        *steps: Behaviour,
        robot: Robot | None = None,
        on_step: Callable[[int, Behaviour, float], None] | None = None,
    ) -> None:
        super().__init__(robot)
        self.steps = list(steps)
        self.index = 0
        self.on_step = on_step

    @property
    def current(self) -> Behaviour | None:
        """The behaviour running now (None when all are done)."""
        return self.steps[self.index] if self.index < len(self.steps) else None

    def on_tick(self, now: float) -> Status:
        while self.index < len(self.steps):
            step = self.steps[self.index]
            status = step.tick(now)
            if status is Status.RUNNING:
                return status
            if self.on_step is not None:
                self.on_step(self.index, step, now)
            if status is not Status.SUCCEEDED:
                self.reason = f"{step.name}: {step.reason}"
                return status
            self.index += 1
            # Start the next step on the next control tick: the previous one has settled.
            return Status.RUNNING if self.index < len(self.steps) else Status.SUCCEEDED
        return Status.SUCCEEDED

    def halt(self) -> None:
        step = self.current
        if step is not None:
            step.halt()
        super().halt()

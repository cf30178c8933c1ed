"""Guards around a run: a bump stops a drive, and limits stop a run that would not end.

- :class:`StopOnBump` runs a drive and fails it on the first bumper press (TOMMY's drives: the
  guarded move to LILY is the only drive meant to touch anything).
- :class:`WallGuard` is the run's wall-clock *safety cap*: nothing in a run depends on the wall
  clock, but a run that would take longer than ``limits.wall_s`` is stopped and reported as
  such (:class:`WallTimeError`), so a broken scenario cannot hang a sweep.
- :class:`SimTimeError` is raised when the simulated-time budget of the whole run is spent.
"""

from __future__ import annotations

import time

from sim.behaviour import Behaviour, Periodic, Status
from sim.robots import Robot

__all__ = ["SimTimeError", "StopOnBump", "WallGuard", "WallTimeError"]


class WallTimeError(Exception):
    """The run's wall-clock safety cap fired."""


class SimTimeError(Exception):
    """The run's simulated-time budget is spent."""

    def __init__(self, stage: str) -> None:
        super().__init__(f"simulated-time limit reached during {stage}")


class StopOnBump(Behaviour):
    """Run ``inner`` and fail as soon as the robot's bumper is pressed.

    Attributes
    ----------
    bumped : bool
        Whether the bumper ended it.
    """

    name = "stop-on-bump"

    def __init__(self, robot: Robot, inner: Behaviour) -> None:
        super().__init__(robot)
        self.inner = inner
        self.bumped = False
        self._presses = 0

    def on_start(self, now: float) -> None:
        assert self.robot is not None
        self._presses = self.robot.bumper.presses

    def on_tick(self, now: float) -> Status:
        assert self.robot is not None
        bumper = self.robot.bumper
        if bumper.presses > self._presses:
            self.inner.halt()
            self.bumped = True
            self.reason = "bumped"
            return Status.FAILED
        status = self.inner.tick(now)
        if status is not Status.RUNNING:
            self.reason = self.inner.reason
        return status

    def halt(self) -> None:
        self.inner.halt()
        super().halt()


class WallGuard(Periodic):
    """Stops the run when the wall clock passes its cap (raises out of the world's step).

    The clock is read every ``every`` [s] of simulated time (a fraction of a millisecond of
    wall time at the testbed's speed): a cap, not a measurement.
    """

    name = "wall-guard"

    def __init__(self, limit: float, every: float = 0.1) -> None:
        super().__init__(None)
        self.limit = float(limit)
        self.every = float(every)
        self.deadline = time.perf_counter() + self.limit

    def on_tick(self, now: float) -> Status:
        if time.perf_counter() > self.deadline:
            raise WallTimeError(f"wall-clock safety cap of {self.limit:g} s exceeded")
        self.due = now + self.every
        return Status.RUNNING

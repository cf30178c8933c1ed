"""What a sweep backend tells the driver about a run: it finished, it failed, or it was lost.

A *lost* run is one whose worker (a process, a Ray actor, a whole node) died under it: the run
itself is not to blame, so the driver retries it (a bounded number of times) elsewhere. A
*failed* run raised inside a healthy worker: it is recorded as an ``error`` run, not retried.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sim.sweep_work import Task

__all__ = ["Done", "Event", "Failed", "Lost"]


@dataclass(frozen=True)
class Done:
    """The run finished: its report and files (``(name, bytes)``), and where it ran."""

    task: Task
    report: dict[str, Any]
    files: tuple[tuple[str, bytes], ...]
    node: str


@dataclass(frozen=True)
class Failed:
    """The run raised inside its worker (``reason``: the exception's type and first line)."""

    task: Task
    reason: str


@dataclass(frozen=True)
class Lost:
    """The run's worker died under it (``reason`` says how); it may be retried."""

    task: Task
    reason: str


Event = Done | Failed | Lost

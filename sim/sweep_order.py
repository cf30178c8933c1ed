"""The order in which a sweep hands out its runs: sweep order, the last ones longest first.

A sweep's workers take runs one at a time, so its wall time ends when the *last* run ends: if
that run is a long one, the other workers idle while it runs (the *tail*; with ``lab_east``'s
runs lasting 0.6 to 3.4 s on one core, up to a run of idle time per worker). The classic
remedy for scheduling independent jobs on identical machines is *longest processing time
first* (Graham 1969: within 4/3 of the best makespan), which leaves the short runs for the end,
where they fill the gaps. A sweep is a stream (the driver holds no list of its runs), so the
order is applied to a bounded *window*: every run but the last ``window`` goes out in sweep
order, and those last ones longest first (:func:`dispatch_order`).

"Longest" is an estimate that depends only on the scenario and the seed, never on the wall
clock or the machine (:func:`run_estimate`): the simulated time at which LILY reaches her stop
in the doorway, as the seed draws it (paper 6.5: TOMMY watches until she comes, taking frames
all the while, so a late LILY means a long run). Which run goes first changes no report (each
depends only on its scenario and seed) and no summary file (written in sweep order).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Iterator

from sim.sweep_work import Task
from visplan.conditions import draw_conditions
from visplan.scenario import Scenario

__all__ = ["WINDOW", "dispatch_order", "run_estimate"]

#: How many of a sweep's last runs are handed out longest first (at least; see :func:`window`).
WINDOW = 256


def window(workers: int) -> int:
    """The window for ``workers`` workers: :data:`WINDOW`, or eight runs a worker if more (so
    that every worker's last runs are short ones)."""
    return max(WINDOW, 8 * max(1, workers))


def run_estimate(scenario: Scenario, seed: int) -> float:
    """How long [simulated s] a run of ``scenario`` with ``seed`` is expected to last.

    LILY's arrival at her stop, ``start_time + enter / speed`` as
    :func:`visplan.conditions.draw_conditions` draws them (TOMMY watches until she is seen);
    without LILY, the scenario's simulated-time limit (TOMMY watches to the end). Only an
    ordering hint: it depends on nothing but the scenario and the seed.
    """
    c = draw_conditions(scenario, seed)
    if c.lily_start_time is None or c.lily_enter is None or not c.lily_speed:
        return float(scenario.limits.sim_s)
    return float(c.lily_start_time) + float(c.lily_enter) / float(c.lily_speed)


def dispatch_order(
    tasks: Iterable[Task], estimate: Callable[[Task], float], size: int
) -> Iterator[Task]:
    """``tasks`` in their order, except the last ``size`` (all of them if fewer): those by
    ``estimate`` descending, ties in their order. Holds at most ``size + 1`` tasks (the stream
    is read ahead by ``size``), and calls ``estimate`` once a task, as it is read."""
    if size < 1:
        raise ValueError(f"dispatch_order: size must be at least 1, got {size!r}")
    held: deque[tuple[float, int, Task]] = deque()
    for i, task in enumerate(tasks):
        held.append((estimate(task), i, task))
        if len(held) > size:
            yield held.popleft()[2]
    for _, _, task in sorted(held, key=lambda e: (-e[0], e[1])):
        yield task

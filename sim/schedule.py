"""Which behaviours a control tick calls: every running one, in the order they were started,
except :class:`sim.behaviour.Periodic` ones that are asleep until their ``due`` time.

A :class:`sim.behaviour.Periodic` behaviour's ``tick`` returns RUNNING at once before ``due`` [s]
of simulated time (once it has started and while it runs). :class:`TickSchedule` keeps the
earliest ``due`` of the sleeping ones, so on the ticks before it only the other behaviours are
called: the same calls, in the same order, with the same results as calling ``tick`` on every
behaviour on every control tick (the plain loop this replaces), without a Python call per
sleeping recorder per tick. A round that may wake one (the earliest ``due`` reached, or the
list changed) calls every behaviour in order, as the plain loop does, and the schedule is
worked out again after it.

A sleeping behaviour's ``due``, ``status`` and ``started_at`` are changed only by its own tick
(the contract of :class:`sim.behaviour.Periodic`), so nothing can wake it between two rounds but
the clock.
"""

from __future__ import annotations

import math

from sim.behaviour import Behaviour, Periodic, Status

__all__ = ["TickSchedule"]


class TickSchedule:
    """The running background behaviours of a world, ticked in the order they were started.

    Attributes
    ----------
    behaviours : list of Behaviour
        In the order they were started; read it, change it only through :meth:`add`,
        :meth:`remove` and :meth:`clear`.
    """

    def __init__(self) -> None:
        self.behaviours: list[Behaviour] = []
        self._wake = -math.inf  # before this time [s] every Periodic one sleeps
        self._awake: tuple[Behaviour, ...] = ()  # the others, in order

    def add(self, behaviour: Behaviour) -> None:
        """Start ticking ``behaviour`` (after the ones started before it)."""
        self.behaviours.append(behaviour)
        self._wake = -math.inf

    def remove(self, behaviour: Behaviour) -> None:
        """Stop ticking ``behaviour`` (nothing if it is not ticked)."""
        if behaviour in self.behaviours:
            self.behaviours.remove(behaviour)
        self._wake = -math.inf

    def clear(self) -> None:
        """Stop ticking every behaviour."""
        self.behaviours.clear()
        self._wake = -math.inf

    def tick(self, now: float) -> None:
        """One control tick at simulated time ``now`` [s]: call ``tick(now)`` on every
        behaviour that is not asleep, in order, and drop those that end.

        A behaviour started or stopped by another one's tick is ticked (or not) from the next
        round on, as when the plain loop walks a copy of the list.
        """
        if now < self._wake:
            for behaviour in self._awake:
                if behaviour.tick(now) is not Status.RUNNING:
                    self.remove(behaviour)
            return
        for behaviour in tuple(self.behaviours):
            if behaviour.tick(now) is not Status.RUNNING:
                self.remove(behaviour)
        self._plan()

    def _plan(self) -> None:
        """The earliest time a sleeping behaviour wakes and the behaviours that never sleep."""
        wake, awake = math.inf, []
        for behaviour in self.behaviours:
            if (
                isinstance(behaviour, Periodic)
                and behaviour.started_at is not None
                and behaviour.status is Status.RUNNING
            ):
                wake = min(wake, behaviour.due)
            else:
                awake.append(behaviour)
        self._wake, self._awake = wake, tuple(awake)

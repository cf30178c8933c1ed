"""The world's tick schedule calls what the plain loop calls, in the same order.

The oracle is the loop :class:`sim.schedule.TickSchedule` replaces, written out here: on every
control tick, walk a copy of the list of behaviours and call ``tick`` on each, dropping those
that end. Random mixes of behaviours that act on every tick, :class:`sim.behaviour.Periodic` ones
with random periods (some that never sleep), behaviours that start others or cancel one while
they tick, and behaviours that end; the log of every ``on_tick`` call (time, name) and every
final status must be the same under both.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from sim.behaviour import Behaviour, Periodic, Status
from sim.schedule import TickSchedule

Log = list[tuple[float, str]]


class _World:
    """The two ways of ticking, behind one interface for the behaviours below."""

    def __init__(self, plain: bool) -> None:
        self.plain = plain
        self.list: list[Behaviour] = []
        self.schedule = TickSchedule()

    @property
    def behaviours(self) -> list[Behaviour]:
        return self.list if self.plain else self.schedule.behaviours

    def spawn(self, b: Behaviour) -> None:
        if self.plain:
            self.list.append(b)
        else:
            self.schedule.add(b)

    def cancel(self, b: Behaviour) -> None:
        if self.plain:
            if b in self.list:
                self.list.remove(b)
        else:
            self.schedule.remove(b)
        b.halt()

    def tick(self, now: float) -> None:
        if not self.plain:
            self.schedule.tick(now)
            return
        for b in list(self.list):
            if b.tick(now) is not Status.RUNNING and b in self.list:
                self.list.remove(b)


class _Eager(Behaviour):
    """Acts on every tick; may start a new behaviour, cancel one, and end."""

    def __init__(self, name: str, rng: np.random.Generator, world: _World, log: Log, make) -> None:
        super().__init__(None)
        self.name, self.rng, self.world, self.log, self.make = name, rng, world, log, make
        self.life = int(rng.integers(1, 200))

    def on_tick(self, now: float) -> Status:
        self.log.append((now, self.name))
        self.life -= 1
        roll = self.rng.random()
        if roll < 0.02:
            self.world.spawn(self.make())
        elif roll < 0.03 and self.world.behaviours:
            others = self.world.behaviours
            self.world.cancel(others[int(self.rng.integers(len(others)))])
        if self.life <= 0:
            return Status.SUCCEEDED if self.rng.random() < 0.5 else Status.FAILED
        return Status.RUNNING


class _Sleeper(Periodic):
    """Acts every ``period`` [s] (0: on every tick, never asleep); may start one and end."""

    def __init__(self, name: str, rng: np.random.Generator, world: _World, log: Log, make) -> None:
        super().__init__(None)
        self.name, self.rng, self.world, self.log, self.make = name, rng, world, log, make
        self.period = 0.0 if rng.random() < 0.2 else float(rng.uniform(0.005, 1.5))
        self.acts = int(rng.integers(1, 40))
        self._next = float(rng.uniform(0.0, 1.0))

    def on_tick(self, now: float) -> Status:
        if now < self._next - 1e-12:
            return Status.RUNNING  # the Periodic contract: nothing to do before it is due
        self.log.append((now, self.name))
        self._next = now + self.period
        if self.period > 0:
            self.due = self._next - 1e-12
        self.acts -= 1
        if self.rng.random() < 0.05:
            self.world.spawn(self.make())
        return Status.SUCCEEDED if self.acts <= 0 else Status.RUNNING


def _run(seed: int, plain: bool, ticks: int) -> tuple[Log, list[tuple[str, str]], list[int]]:
    world, log = _World(plain), []
    made: list[Behaviour] = []
    rng = np.random.default_rng(seed)

    def make() -> Behaviour:
        i = len(made)
        sub = np.random.default_rng([seed, i])
        kind: Callable[..., Behaviour] = _Sleeper if rng.random() < 0.6 else _Eager
        b = kind(f"b{i}", sub, world, log, make)
        made.append(b)
        return b

    for _ in range(int(rng.integers(1, 8))):
        world.spawn(make())
    counts = []
    for k in range(ticks):
        if k % 97 == 13:
            world.spawn(make())  # started from outside, between ticks
        world.tick(k / 60.0)
        counts.append(len(world.behaviours))
    return log, [(b.name, b.status.value) for b in made], counts


@pytest.mark.parametrize("seed", range(40))
def test_schedule_makes_the_calls_of_the_plain_loop(seed):
    want = _run(seed, plain=True, ticks=1500)
    got = _run(seed, plain=False, ticks=1500)
    assert got[0] == want[0]  # every on_tick, in order, at the same times
    assert got[1] == want[1]  # every behaviour ends (or not) the same way
    assert got[2] == want[2]  # the same behaviours are ticked after every tick
    assert len(want[0]) > 100


def test_sleeping_behaviours_are_not_called():
    """The point of the schedule: a recorder asleep until 1 s is not called before then."""
    calls: list[float] = []

    class Rec(Periodic):
        due = 1.0

        def tick(self, now: float) -> Status:
            calls.append(now)
            return super().tick(now)

        def on_tick(self, now: float) -> Status:
            return Status.RUNNING

    s = TickSchedule()
    r = Rec(None)
    s.add(r)
    for k in range(120):
        s.tick(k / 60.0)
    # Ticked at 0 (its first tick always runs), then asleep until 1 s, then on every tick
    # (its due stays at 1 s).
    assert calls[0] == 0.0
    assert [t for t in calls[1:] if t < 1.0] == []
    assert [t for t in calls if t >= 1.0] == [k / 60.0 for k in range(60, 120)]
    assert math.isclose(calls[1], 1.0)


def test_cleared_behaviours_are_not_called():
    """After ``clear`` (a world's reset) nothing is ticked, asleep or not."""
    log: Log = []
    world = _World(plain=False)

    class Sleepy(Periodic):
        def on_tick(self, now: float) -> Status:
            self.due = now + 10.0
            return Status.RUNNING

    class Busy(Behaviour):
        def on_tick(self, now: float) -> Status:
            log.append((now, "busy"))
            return Status.RUNNING

    world.spawn(Sleepy(None))
    world.spawn(Busy(None))
    world.tick(0.0)
    world.tick(1 / 60)
    world.schedule.clear()
    world.tick(2 / 60)
    assert log == [(0.0, "busy"), (1 / 60, "busy")]
    assert world.schedule.behaviours == []

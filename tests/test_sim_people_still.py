"""A person standing still is not teleported again, and nothing in the world notices.

:meth:`sim.people.Person._move` skips the teleport when the walk's pose is the one it set
last. The oracle is the plain code it replaces, written out here (teleport on every physics
step): TOMMY drives into a person who stands waiting, is stopped by the bump, and the person
then walks off; TOMMY's true poses, the bumper's events and the person's pose after every
step must be the same bit for bit under both, and the person must stand where the walk says.
"""

from __future__ import annotations

import math

import pytest

from sim.motion import GuardedMove
from sim.people import Person, PersonPath
from sim.robots import TOMMY
from sim.world import World
from visplan import load_scene

LAB = load_scene("cornell_lab")
WALK = PersonPath(((4.6, 6.2), (4.6, 7.6), (3.2, 7.6)), pauses=((1, 1.5),), start_delay=7.0)


def _plain_move(self: Person, now: float) -> None:
    assert self._client is not None
    x, y, h = self.path.pose_at(now)
    self._client.reset_pose(self.name, (x, y, self._legs / 2), h)


def _play() -> tuple[list, list, list, int]:
    teleports = 0
    with World(LAB, seed=3) as w:
        reset_pose = w.bullet.reset_pose

        def counting(*args, **kw):
            nonlocal teleports
            teleports += 1
            reset_pose(*args, **kw)

        w.bullet.reset_pose = counting  # type: ignore[method-assign]
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        person = w.add_person(WALK)
        w.spawn(GuardedMove(tommy, 3.0))
        tommy_poses, person_poses = [], []
        while w.time < 14.0:
            w.step()
            tommy_poses.append(tommy.true_pose())
            person_poses.append((w.time, person.true_pose()))
        bumps = [(e.t, e.kind, e.data) for e in w.events]
    return tommy_poses, person_poses, bumps, teleports


def test_a_person_standing_still_changes_nothing(monkeypatch: pytest.MonkeyPatch):
    got = _play()
    monkeypatch.setattr(Person, "_move", _plain_move)
    want = _play()
    assert any(kind == "bumper" for _, kind, _ in want[2])  # TOMMY did touch the person
    assert got[0] == want[0]
    assert got[1] == want[1]
    assert got[2] == want[2]
    steps = len(want[0])
    assert want[3] == steps
    assert got[3] < steps / 2  # the point: most steps the person stands still
    for t, (x, y, h) in got[1]:
        px, py, ph = WALK.pose_at(t)
        assert math.hypot(x - px, y - py) < 1e-9
        assert abs(math.remainder(h - ph, 2 * math.pi)) < 1e-6

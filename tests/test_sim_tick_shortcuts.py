"""The per-tick shortcuts of the behaviours give what the plain code gives.

- :class:`sim.behaviour.Periodic` skips ``on_tick`` only before ``due``: a recorder ticked on every
  control tick records at the times a plain "is it due?" check over every tick gives;
- :class:`sim.follow_path.FollowPath` finds its stretch by bisection: its point at an arc length and
  its projection equal a scan over every stretch (the oracle, written here as a plain loop), on
  random polylines with repeated vertices and at the ends.
"""

from __future__ import annotations

import contextlib
import itertools
import math

import numpy as np
import pytest

from sim.behaviour import Periodic, Status
from sim.follow_path import FollowPath
from sim.tommy import TrackRecorder


class _Counting(Periodic):
    def __init__(self, period: float) -> None:
        super().__init__(None)
        self.period = period
        self.calls: list[float] = []
        self.acted: list[float] = []
        self._next = 0.0

    def on_tick(self, now: float) -> Status:
        self.calls.append(now)
        if now >= self._next - 1e-12:
            self.acted.append(now)
            self._next = now + self.period
            self.due = self._next - 1e-12
        return Status.RUNNING


def _plain_times(ticks: list[float], period: float) -> list[float]:
    out, nxt = [], 0.0
    for t in ticks:
        if t >= nxt - 1e-12:
            out.append(t)
            nxt = t + period
    return out


@pytest.mark.parametrize("period", [0.05, 0.1, 0.07])
def test_periodic_acts_at_the_plain_times_and_skips_the_rest(period):
    ticks = [k / 60.0 for k in range(600)]
    b = _Counting(period)
    for t in ticks:
        assert b.tick(t) is Status.RUNNING
    want = _plain_times(ticks, period)
    assert b.acted == want
    assert b.calls == want  # on_tick ran only when it had something to do
    assert b.started_at == 0.0


class _Robot:
    def __init__(self) -> None:
        self.t = 0.0

    @contextlib.contextmanager
    def ground_truth(self):
        yield

    def true_pose(self):
        return (self.t, 2.0 * self.t, -self.t)


def test_track_recorder_records_every_period_as_before():
    robot = _Robot()
    rec = TrackRecorder(robot, 0.1)  # type: ignore[arg-type]
    ticks = [k / 60.0 for k in range(300)]
    for t in ticks:
        robot.t = t
        rec.tick(t)
    want = _plain_times(ticks, 0.1)
    assert [p[0] for p in rec.poses] == want
    assert rec.poses[3] == (want[3], want[3], 2.0 * want[3], -want[3])


def _point_scan(path, cum, s):
    s = min(max(s, 0.0), cum[-1])
    for i in range(1, len(path)):
        if s <= cum[i] or i == len(path) - 1:
            seg = cum[i] - cum[i - 1]
            t = 0.0 if seg <= 0 else (s - cum[i - 1]) / seg
            (ax, ay), (bx, by) = path[i - 1], path[i]
            return ax + t * (bx - ax), ay + t * (by - ay)
    return path[-1]


def _project_scan(path, cum, s0, lookahead, x, y):
    best_s, best_d = s0, math.inf
    window = s0 + 1.0 + lookahead
    for i in range(1, len(path)):
        if cum[i] < s0 - 1e-9:
            continue
        if cum[i - 1] > window:
            break
        (ax, ay), (bx, by) = path[i - 1], path[i]
        dx, dy = bx - ax, by - ay
        seg2 = dx * dx + dy * dy
        t = 0.0 if seg2 <= 0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / seg2))
        d = math.hypot(ax + t * dx - x, ay + t * dy - y)
        s = cum[i - 1] + t * math.sqrt(seg2)
        if d < best_d and s >= s0 - 1e-9:
            best_s, best_d = s, d
    return best_s


@pytest.mark.parametrize("seed", range(6))
def test_follow_path_bisection_equals_the_scan(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 9))
    pts = [tuple(map(float, p)) for p in np.round(rng.uniform(0, 4, (n, 2)), 1)]
    if n > 2:
        pts[2] = pts[1]  # a repeated vertex: a stretch of length 0
    f = FollowPath(object(), [(0.0, 0.0)])  # type: ignore[arg-type]
    f._path = pts
    f._cum = [0.0]
    for a, b in itertools.pairwise(pts):
        f._cum.append(f._cum[-1] + math.hypot(b[0] - a[0], b[1] - a[1]))
    total = f._cum[-1]
    for s in [-1.0, 0.0, total, total + 1.0, *rng.uniform(0, max(total, 1e-9), 40), *f._cum]:
        assert f._point_at(float(s)) == _point_scan(pts, f._cum, float(s))
    for _ in range(60):
        f._s = float(rng.uniform(0, total)) if total > 0 else 0.0
        if rng.random() < 0.3:
            f._s = float(rng.choice(f._cum))
        x, y = (float(v) for v in rng.uniform(-1, 5, 2))
        assert f._project(x, y) == _project_scan(pts, f._cum, f._s, f.lookahead, x, y)

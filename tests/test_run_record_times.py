"""sim.run_record.RunRecord.lily_times: LILY's first times in the goal, from her true track.

Oracle: one shapely Point per recorded position, tested one at a time (distance to the goal
within her radius; inside the goal), on tracks that cross the goal's edge, touch it, and miss it.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from shapely.geometry import Point, box

from sim.robots import LILY
from sim.run_record import RunRecord

GOAL = box(11.3, 3.6, 11.95, 4.4)


def _record(poses):
    rec = RunRecord.__new__(RunRecord)
    rec.region = GOAL
    rec.truth = {}
    rec.director = SimpleNamespace(track=SimpleNamespace(poses=poses), script=None)
    return rec


def _oracle(poses):
    reach = inside = None
    for t, x, y, _ in poses:
        if reach is None and GOAL.distance(Point(x, y)) <= LILY.radius:
            reach = t
        if inside is None and GOAL.contains(Point(x, y)):
            inside = t
    return reach, inside


@pytest.mark.parametrize("y", [4.0, 3.6, 3.6 - LILY.radius, 3.6 - LILY.radius - 1e-6, 2.0])
def test_first_times_equal_the_point_by_point_oracle(y):
    xs = np.linspace(13.0, 10.5, 120)
    poses = [(0.05 * i, float(x), y, 3.14159) for i, x in enumerate(xs)]
    reach, inside, rest = _record(poses).lily_times()
    assert (reach, inside) == _oracle(poses)
    assert rest is None
    if y == 4.0:
        assert reach is not None and inside is not None and reach < inside


def test_no_track_no_times():
    assert _record([]).lily_times() == (None, None, None)

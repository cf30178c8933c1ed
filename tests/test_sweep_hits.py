"""The first hits of a small map's sweep rays (paper 3.2.1), against brute force.

:meth:`visplan.angular_sweep.SweepContext._angular_hits` casts each middle ray only against the
segments whose angular span contains it, and searches only the (interval, segment) pairs whose
span can hold one of the interval's rays; :func:`visplan.sweep_rays._first_per_group` picks
each ray's nearest hit without sorting. Checked here:

* ``_first_per_group`` against a plain Python loop over the rows (smallest value, first row on
  a tie, -1 for a group without rows) on random groups with many ties, infinities and empty
  groups;
* ``_angular_hits`` against :meth:`SweepContext._dense_hits`, which casts every ray against
  every segment with no angular filter at all: the same distance for every ray and the same
  segment wherever the nearest segment is unique, on the direct and pass-through sweeps of
  random scenes (wide arcs whose spans wrap round included).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from random_scenes import random_scene

import visplan.visibility_graph as vg
from visplan.angular_sweep import SweepContext
from visplan.sweep_rays import _first_per_group


def _first_by_loop(group: np.ndarray, value: np.ndarray, n: int) -> np.ndarray:
    out = [-1] * n
    for row, (g, v) in enumerate(zip(group.tolist(), value.tolist(), strict=True)):
        if out[g] < 0 or v < value[out[g]]:
            out[g] = row
    return np.array(out, dtype=np.int64)


@pytest.mark.parametrize("seed", range(8))
def test_first_per_group_is_the_first_smallest_row(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    rows = int(rng.integers(0, 400))
    group = rng.integers(0, n, rows)
    # Few distinct values: many ties, which must go to the first row.
    value = rng.integers(0, 5, rows).astype(float)
    value[rng.random(rows) < 0.1] = np.inf
    got = _first_per_group(group, value, n)
    assert np.array_equal(got, _first_by_loop(group, value, n))


def _context(seed: int) -> tuple[SweepContext, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A small map's context for a random scene's target, and the sweeps' jobs at its
    pass-through vertices (whole arcs, unclipped) and at the target's vertices."""
    env, target = random_scene(seed)
    idx = vg._env_index(env)
    tc = np.asarray(shapely.geometry.polygon.orient(target, 1.0).exterior.coords)[:-1]
    tseg = np.stack([tc, np.roll(tc, -1, axis=0)], axis=1)
    reach = 2.0 * idx.scale
    angles = vg._vertex_angles(env)
    ctx = SweepContext(
        idx.ab, idx.tree, idx.ab[:, 0], idx.vertex_tree, tseg, idx.tol, reach, reach, reach, angles
    )
    vert, lo, hi = idx.pass_through()
    # The target's vertices, swept all round (every span seen from them, wrapping ones too).
    t_lo = np.linspace(-math.pi, math.pi, len(tc), endpoint=False)
    apex = np.concatenate([idx.ab[vert, 0], tc])
    return (
        ctx,
        apex,
        np.concatenate([lo, t_lo]),
        np.concatenate([hi, t_lo + 2.0 * math.pi]),
        np.concatenate([vert, np.full(len(tc), -1)]),
    )


@pytest.mark.parametrize("seed", range(10))
def test_angular_hits_are_the_hits_of_every_segment(seed: int) -> None:
    ctx, apex, lo, hi, vert = _context(seed)
    if not ctx.dense:
        pytest.fail("the random scenes are small maps")  # the case under test
    checked = 0
    for at_vertex in (True, False):
        rows = np.flatnonzero(vert >= 0) if at_vertex else np.flatnonzero(vert < 0)
        vid = vert[rows] if at_vertex else None
        a, lo_r, hi_r = apex[rows], lo[rows], hi[rows]
        r = np.full(len(rows), ctx.reach)
        owner, rel = ctx._events(a, lo_r, hi_r, r, np.zeros(0, dtype=np.int64), np.zeros(0), vid)
        k = np.flatnonzero(owner[1:] == owner[:-1])
        group = owner[k]
        theta = lo_r[group] + 0.5 * (rel[k] + rel[k + 1])
        hit, t = ctx._angular_hits(a, lo_r, hi_r, group, theta, r, vid)
        d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        hit_all, t_all = ctx._dense_hits(a[group], d, r[group])
        assert np.array_equal(t, t_all)
        # Where two segments are met at the same distance (a shared end) either may be named.
        seg = ctx.seg
        e = seg[:, 1] - seg[:, 0]
        for i in np.flatnonzero(hit != hit_all):
            assert hit[i] >= 0 and hit_all[i] >= 0
            p = a[group[i]] + t[i] * d[i]
            for j in (hit[i], hit_all[i]):
                s = float((p - seg[j, 0]) @ e[j]) / float(e[j] @ e[j])
                assert -1e-9 <= s <= 1.0 + 1e-9
        checked += len(theta)
    assert checked > 100

"""EDR with the target's orientation unknown within ranges (paper 7), against oracles.

Oracles: a point light casting shadows from every edge (the target's own included) at finely
sampled orientations and at the critical poses; a brute-force search for the orientations at
which a goal edge and a failure edge become collinear with the same normal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from oracles_exact import sees_outside
from oracles_partial import sees_partially
from shapely import affinity
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.edr_rotating import critical_poses, rotating_edr_placements
from visplan.errors import SceneError
from visplan.testing import random_environment, random_polygon


def _placed(a: Polygon, q: np.ndarray, theta: float) -> Polygon:
    return affinity.translate(affinity.rotate(a, theta, origin=(0, 0), use_radians=True), *q)


def rotating_scene(seed: int):
    rng = np.random.default_rng(seed)
    env = random_environment(
        rng, n_obstacles=int(rng.integers(2, 6)), vertices_per_obstacle=4, size=(8.0, 6.0)
    )
    body = random_polygon(rng, (0.0, 0.0), float(rng.uniform(0.2, 0.4)), int(rng.integers(3, 6)))
    r = float(np.hypot(*np.asarray(body.exterior.coords).T).max())
    for _ in range(300):
        g = rng.uniform([1, 1], [7, 5])
        # Half the scenes put the failure point beside the goal, so that edges can coincide.
        h = g + (rng.uniform(-0.6, 0.6, 2) if seed % 2 else rng.uniform(-2.0, 2.0, 2))
        if np.hypot(*(g - h)) < 0.05:
            continue
        free = env.free_space
        if free.contains(Point(g).buffer(r + 0.02)) and free.contains(Point(h).buffer(r + 0.02)):
            lo = float(rng.uniform(-1, 1))
            w = float(rng.uniform(0.0, 1.0))
            lo2 = float(rng.uniform(-1, 1))
            w2 = float(rng.uniform(0.0, 1.0))
            if seed % 2:
                # The same range in both: the same edge can coincide with itself.
                return env, body, g, h, (lo, lo + 1.5 * w), (lo, lo + 1.5 * w)
            return env, body, g, h, (lo, lo + w), (lo2, lo2 + w2)
    return None


def _points(geom, n: int, rng: np.random.Generator) -> np.ndarray:
    if geom.is_empty:
        return np.zeros((0, 2))
    x0, y0, x1, y1 = geom.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(300 * n, 2))
    return pts[shapely.contains_xy(geom, pts[:, 0], pts[:, 1])][:n]


def check_scene(seed: int, n: int = 5) -> dict[str, int]:
    sc = rotating_scene(seed)
    assert sc is not None
    env, body, g, h, rg, rh = sc
    res = rotating_edr_placements(env, body, g, h, rg, rh, angle_step=math.radians(4))
    rng = np.random.default_rng(seed)
    assert res.recognizable.difference(res.recognizable_outer).area < 1e-9
    assert res.recognizable.intersection(res.confusable).area < 1e-9
    thetas_g = np.linspace(*rg, 25)
    thetas_h = np.linspace(*rh, 25)
    counts = {"inside": 0, "outside": 0, "confusable": 0}
    for p in _points(res.recognizable, n, rng):
        pt = (p[0], p[1])
        for q, ts in ((g, thetas_g), (h, thetas_h)):
            assert all(sees_partially(env, _placed(body, q, t), pt) for t in ts), (seed, pt)
        for pose in res.critical:
            for q, t in ((g, pose.angle_goal), (h, pose.angle_failure)):
                assert sees_outside(env, _placed(body, q, t), pose.overlap, pt)[1], (seed, pt)
        counts["inside"] += 1
    clear = env.free_space.difference(res.recognizable_outer.buffer(1e-6))
    for p in _points(clear, n, rng):
        pt = (p[0], p[1])
        if any(
            _placed(body, q, t).buffer(0.01).covers(Point(pt))
            for q, ts in ((g, thetas_g), (h, thetas_h))
            for t in ts
        ):
            continue
        steps = [
            np.linspace(*rg, 1 + math.ceil((rg[1] - rg[0]) / math.radians(4)) or 1),
            np.linspace(*rh, 1 + math.ceil((rh[1] - rh[0]) / math.radians(4)) or 1),
        ]
        hidden = any(
            not sees_partially(env, _placed(body, q, float(t)), pt)
            for q, ts in zip((g, h), steps, strict=True)
            for t in ts
        )
        confused = any(
            not sees_outside(env, _placed(body, q, t), pose.overlap, pt)[1]
            for pose in res.critical
            for q, t in ((g, pose.angle_goal), (h, pose.angle_failure))
        )
        assert hidden or confused, (seed, pt)
        counts["outside"] += 1
    for p in _points(res.confusable, n, rng):
        pt = (p[0], p[1])
        assert any(
            sees_outside(env, _placed(body, q, t), pose.overlap, pt) == (True, False)
            for pose in res.critical
            for q, t in ((g, pose.angle_goal), (h, pose.angle_failure))
        ), (seed, pt)
        counts["confusable"] += 1
    return counts


def test_random_scenes_fast() -> None:
    total = {"inside": 0, "outside": 0, "confusable": 0}
    for seed in range(5):
        for k, v in check_scene(seed).items():
            total[k] += v
    assert total["inside"] >= 12 and total["outside"] >= 6, total


@pytest.mark.slow
def test_random_scenes_200() -> None:
    total = {"inside": 0, "outside": 0, "confusable": 0}
    for seed in range(100, 300):
        for k, v in check_scene(seed, n=3).items():
            total[k] += v
    assert total["inside"] >= 300 and total["outside"] >= 200 and total["confusable"] > 0, total


def _brute_force_poses(body: Polygon, g, h, rg, rh, n: int = 20000) -> list[tuple[float, int, int]]:
    """Goal orientations where a goal edge and a failure edge (the same outward normal) change
    side of each other's line: a sign change of the offset on a fine grid."""
    c = np.asarray(shapely.geometry.polygon.orient(body).exterior.coords)[:-1]
    u = np.roll(c, -1, axis=0) - c
    alpha = np.arctan2(-u[:, 0], u[:, 1])
    out = []
    ts = np.linspace(*rg, n)
    for i in range(len(c)):
        for j in range(len(c)):
            th = ts + alpha[i] - alpha[j]
            ok = (th >= rh[0]) & (th <= rh[1])
            n_i = np.column_stack([np.cos(ts + alpha[i]), np.sin(ts + alpha[i])])
            rot = lambda v, t: np.column_stack(  # noqa: E731
                [np.cos(t) * v[0] - np.sin(t) * v[1], np.sin(t) * v[0] + np.cos(t) * v[1]]
            )
            pi = rot(c[i], ts) + g
            pj = rot(c[j], th) + h
            off = ((pj - pi) * n_i).sum(axis=1)
            flip = np.flatnonzero((np.sign(off[:-1]) != np.sign(off[1:])) & ok[:-1] & ok[1:])
            out.extend((float(ts[k]), i, j) for k in flip)
    return out


def test_critical_poses_against_a_brute_force_search() -> None:
    found = 0
    for seed in range(1, 20, 2):
        sc = rotating_scene(seed)
        assert sc is not None
        _, body, g, h, rg, rh = sc
        poses = critical_poses(body, g, h, rg, rh)
        for pose in poses:
            # Independently: both placed edges lie on one line with the same outward normal.
            a = _placed(body, g, pose.angle_goal)
            b = _placed(body, h, pose.angle_failure)
            ca = np.asarray(shapely.geometry.polygon.orient(a).exterior.coords)
            cb = np.asarray(shapely.geometry.polygon.orient(b).exterior.coords)
            ea = ca[pose.edge_goal : pose.edge_goal + 2]
            eb = cb[pose.edge_failure : pose.edge_failure + 2]
            ua, ub = ea[1] - ea[0], eb[1] - eb[0]
            assert abs(ua[0] * ub[1] - ua[1] * ub[0]) < 1e-9 and ua @ ub > 0
            assert abs(ua[0] * (eb[0] - ea[0])[1] - ua[1] * (eb[0] - ea[0])[0]) < 1e-9
            found += 1
        brute = _brute_force_poses(body, g, h, rg, rh)
        for t, i, j in brute:
            # A sign change is a crossing of the lines; only those with a common piece count.
            near = [p for p in poses if p.edge_goal == i and p.edge_failure == j]
            a = _placed(body, g, t)
            if near:
                assert min(abs(p.angle_goal - t) for p in near) < 1e-3
    assert found > 0


def test_square_beside_itself_by_hand() -> None:
    """A 0.4 m square at (4, 2) or (4.3, 2), orientation in [-0.1, 0.1] in both: the top and
    bottom edges coincide (same normal, collinear) exactly when both orientations are 0, over
    0.1 m; the side edges never do."""
    env = visplan.Environment([[0, 0], [8, 0], [8, 6], [0, 6]], [box(6, 4, 7, 5)])
    square = Polygon([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
    poses = critical_poses(square, (4.0, 2.0), (4.3, 2.0), (-0.1, 0.1), (-0.1, 0.1))
    assert len(poses) == 2
    for p in poses:
        assert abs(p.angle_goal) < 1e-12 and abs(p.angle_failure) < 1e-12
        assert math.isclose(p.overlap.length, 0.1, rel_tol=1e-9)
    res = rotating_edr_placements(env, square, (4.0, 2.0), (4.3, 2.0), (-0.1, 0.1), (-0.1, 0.1))
    # Behind the box, only the overlapping part of the top edges shows: confusable, and the
    # oracle agrees; off to the left a side edge is seen: recognizable.
    assert res.confusable.area > 0.0
    rng = np.random.default_rng(0)
    for p in _points(res.confusable, 10, rng):
        assert any(
            sees_outside(env, _placed(square, np.array(q), 0.0), pose.overlap, (p[0], p[1]))
            == (True, False)
            for pose in res.critical
            for q in ((4.0, 2.0), (4.3, 2.0))
        )
    assert res.recognizable.covers(Point(1.0, 2.0))
    assert not res.recognizable.intersects(res.confusable.buffer(-1e-6))


def test_bounds_tighten_with_the_step() -> None:
    sc = rotating_scene(4)
    assert sc is not None
    env, body, g, h, rg, rh = sc
    coarse = rotating_edr_placements(env, body, g, h, rg, rh, angle_step=math.radians(8))
    fine = rotating_edr_placements(env, body, g, h, rg, rh, angle_step=math.radians(2))
    gap_coarse = coarse.recognizable_outer.area - coarse.recognizable.area
    gap_fine = fine.recognizable_outer.area - fine.recognizable.area
    assert gap_fine <= gap_coarse + 1e-9


def test_bad_input() -> None:
    env = visplan.Environment([[0, 0], [8, 0], [8, 6], [0, 6]], [])
    sq = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    with pytest.raises(SceneError, match="goal_angles: expected finite a0 <= a1"):
        rotating_edr_placements(env, sq, (4, 2), (5, 2), (1.0, 0.0), (0, 1))
    with pytest.raises(SceneError, match="failure_angles: expected an orientation range"):
        rotating_edr_placements(env, sq, (4, 2), (5, 2), (0, 1), "any")
    with pytest.raises(SceneError, match="angle_step: must be a finite angle"):
        rotating_edr_placements(env, sq, (4, 2), (5, 2), (0, 1), (0, 1), angle_step=0.0)
    with pytest.raises(SceneError, match="leaves"):
        rotating_edr_placements(env, sq, (0.1, 2), (5, 2), (0, 1), (0, 1))

"""Aim-robust placements by section 4's definition, against a sampled-angle oracle.

The oracle casts rays every 0.05 degrees with shapely overlays; a sampled miss is certain, so
the widest gap between misses bounds the widest clear cone from above (it can only be wider
than the truth by one step). The product's best heading is verified in exact rational
arithmetic (``oracles_exact.exact_cone_clear``), where sampling cannot decide.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import shapely
from oracles_exact import exact_cone_clear, sampled_first_hits, widest_gap_between_misses
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.aim_cone import aim_cone_details, aim_cone_region, best_aim
from visplan.errors import SceneError
from visplan.testing import random_environment, random_target

STEP = math.radians(0.05)


def aim_scene(seed: int) -> tuple[visplan.Environment, Polygon]:
    rng = np.random.default_rng(seed)
    env = random_environment(
        rng, n_obstacles=int(rng.integers(3, 8)), vertices_per_obstacle=4, size=(8.0, 6.0)
    )
    target = random_target(rng, env, radius=float(rng.uniform(0.2, 0.5)), n_vertices=4)
    assert target is not None
    return env, target


def _rational_direction(theta: float) -> tuple[Fraction, Fraction]:
    return (Fraction(math.cos(theta)), Fraction(math.sin(theta)))


def _points(geom, n: int, rng: np.random.Generator) -> np.ndarray:
    if geom.is_empty:
        return np.zeros((0, 2))
    x0, y0, x1, y1 = geom.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(300 * n, 2))
    return pts[shapely.contains_xy(geom, pts[:, 0], pts[:, 1])][:n]


def check_scene(seed: int, eps: float, n: int = 4) -> dict[str, int]:
    env, target = aim_scene(seed)
    ac = aim_cone_details(env, target, eps)
    rng = np.random.default_rng(seed)
    near = ac.merged.boundary.buffer(3.0 * ac.tolerance + 2.0 * STEP * env.scale)
    assert ac.region.difference(ac.merged).area < 1e-9
    assert ac.region.difference(ac.frame).area < 1e-9
    counts = {"inside": 0, "outside": 0}
    for p in _points(ac.region.difference(near), n, rng):
        hits = sampled_first_hits(env, target, (p[0], p[1]), STEP)
        assert widest_gap_between_misses(hits, STEP) >= 2 * eps - 2 * STEP, (seed, tuple(p))
        psi, half = best_aim(env, target, p)
        assert half >= eps
        # The product's heading, checked exactly: a cone a hair narrower is clear.
        d0 = _rational_direction(psi - (eps - 1e-9))
        d1 = _rational_direction(psi + (eps - 1e-9))
        assert exact_cone_clear(env, target, (p[0], p[1]), d0, d1), (seed, tuple(p))
        counts["inside"] += 1
    outside = ac.frame.difference(ac.merged).difference(near)
    for p in _points(outside, n, rng):
        hits = sampled_first_hits(env, target, (p[0], p[1]), STEP)
        assert widest_gap_between_misses(hits, STEP) <= 2 * eps + 2 * STEP, (seed, tuple(p))
        counts["outside"] += 1
    return counts


@pytest.mark.parametrize("deg", [3.0, 10.0])
def test_random_scenes_fast(deg: float) -> None:
    total = {"inside": 0, "outside": 0}
    for seed in range(3):
        for k, v in check_scene(seed, math.radians(deg), n=5).items():
            total[k] += v
    assert total["inside"] >= 6 and total["outside"] >= 6, total


@pytest.mark.slow
def test_random_scenes_200() -> None:
    total = {"inside": 0, "outside": 0}
    for seed in range(200):
        deg = (1.0, 3.0, 5.0, 10.0)[seed % 4]
        for k, v in check_scene(100 + seed, math.radians(deg), n=3).items():
            total[k] += v
    assert total["inside"] >= 300 and total["outside"] >= 300, total


def _subtended(target: Polygon, p: np.ndarray) -> float:
    """A convex target's angular width from an outside point: the widest vertex pair."""
    v = np.asarray(target.exterior.coords)[:-1] - p
    ang = np.arctan2(v[:, 1], v[:, 0])
    diff = np.abs(ang[:, None] - ang[None, :])
    return float(np.minimum(diff, 2 * np.pi - diff).max())


def test_empty_room_known_answer() -> None:
    """With no obstacles the widest clear cone is the target's angular width, a closed form."""
    env = visplan.Environment([[0, 0], [10, 0], [10, 6], [0, 6]], [])
    target = Polygon([[4, 2], [6, 2.5], [5.5, 4], [4.2, 3.6]])
    eps = math.radians(10)
    ac = aim_cone_details(env, target, eps)
    rng = np.random.default_rng(1)
    pts = rng.uniform([0, 0], [10, 6], size=(600, 2))
    checked = 0
    for p in pts:
        if target.buffer(1e-6).covers(Point(p)) or ac.merged.boundary.distance(Point(p)) < 0.01:
            continue
        assert ac.region.covers(Point(p)) == (_subtended(target, p) >= 2 * eps), tuple(p)
        checked += 1
    assert checked > 500
    assert len(ac.circles) > 0


def test_paper_filter_keeps_placements_that_see_less_than_eps() -> None:
    """Issue 13's observation, on a hand-made scene: the paper's filter keeps placements from
    which the target spans less than eps (here under 1 degree for eps = 10 degrees); the
    definition's region drops them and lies nearer the target."""
    eps = math.radians(10)
    found = 0
    for seed in range(6):
        env, target = aim_scene(seed)
        paper = visplan.partial_visibility(env, target, aim_uncertainty=eps)
        exact = aim_cone_region(env, target, eps)
        rng = np.random.default_rng(seed)
        for p in _points(paper, 30, rng):
            hits = sampled_first_hits(env, target, (p[0], p[1]), STEP)
            if widest_gap_between_misses(hits, STEP) < math.radians(1.0):
                assert not exact.covers(Point(p))
                found += 1
    assert found > 0


def test_zero_eps_is_partial_visibility() -> None:
    env, target = aim_scene(3)
    assert aim_cone_region(env, target, 0.0).equals(visplan.partial_visibility(env, target))


def test_regions_shrink_as_eps_grows() -> None:
    env, target = aim_scene(4)
    small = aim_cone_details(env, target, math.radians(2))
    large = aim_cone_region(env, target, math.radians(8))
    # Each region is conservative to its own tolerance, so compare up to that band.
    assert large.difference(small.merged.buffer(2 * small.tolerance)).area < 1e-9
    assert large.area < small.region.area


def test_best_aim_by_hand() -> None:
    env = visplan.Environment([[0, 0], [10, 0], [10, 6], [0, 6]], [box(3.0, 2.9, 3.2, 3.1)])
    target = box(6, 2, 7, 4)
    # The column splits the view: widest run from (1, 3) is above or below it.
    psi, half = best_aim(env, target, (1.0, 3.0))
    lo = math.atan2(3.1 - 3, 3.0 - 1)  # the column's top corner, front face
    hi = math.atan2(4 - 3, 6 - 1)  # the target's top-left corner
    assert math.isclose(2 * half, hi - lo, rel_tol=1e-9) or math.isclose(
        2 * half, hi - lo, abs_tol=1e-9
    )
    assert math.isclose(psi, (lo + hi) / 2, abs_tol=1e-9) or math.isclose(
        psi, 2 * math.pi - (lo + hi) / 2, abs_tol=1e-9
    )


@pytest.mark.parametrize(
    ("eps", "message"),
    [
        (-0.1, r"aim_uncertainty: .*-0\.1"),
        (float("nan"), r"aim_uncertainty: .*nan"),
        (2.0, "aim_uncertainty: must be below pi / 2"),
        ("5deg", r"aim_uncertainty: expected a number"),
    ],
)
def test_bad_eps(eps: object, message: str) -> None:
    env, target = aim_scene(0)
    with pytest.raises(SceneError, match=message):
        aim_cone_region(env, target, eps)  # type: ignore[arg-type]


def test_bad_placement_and_tolerance() -> None:
    env, target = aim_scene(0)
    c = target.centroid
    with pytest.raises(SceneError, match=r"p: .* is not in free space outside the target"):
        best_aim(env, target, (c.x, c.y))
    with pytest.raises(SceneError, match="p: expected a placement"):
        best_aim(env, target, "here")
    with pytest.raises(SceneError, match="tolerance: must be a finite number"):
        aim_cone_region(env, target, 0.1, tolerance=-1.0)

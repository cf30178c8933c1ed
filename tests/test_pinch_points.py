"""Pinch points: obstacles that touch at a point act as one blocker.

The judges, none of which uses an angular sweep:

* partial visibility: ``oracles_pinch.sees_partially_closed``, which covers each target edge
  by the closed intervals that the wall and obstacle edges block (a line through a contact meets
  closed edges there), with exact rational arithmetic where floats cannot decide;
* complete visibility: ``oracles.sees_completely`` (the hull of the sensor and the target meets
  no obstacle interior);
* ``Environment.pinch_points``: the contacts the scene generator built, and
  ``oracles_pinch.local_pieces`` (free space near the point falls into two or more pieces);
* motion: ``oracles_motion.clearance`` (numpy distances to the raw obstacles' edges);
* hand-made scenes with a known answer.

Points are sampled uniformly, near the contacts, and *behind* them (on lines from the target
through a contact, the placements that a sight line through the point would wrongly reach).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from oracles import sees_completely
from oracles_motion import clearance, sample_path
from oracles_pinch import local_pieces, sees_partially_closed
from scenes_pinch import pinch_scene
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.motion import DiscChecker, plan_motion

FAST_SEEDS = range(12)
SLOW_SEEDS = range(12, 240)  # with the fast ones: 240 random scenes


def _same_point(a, b, tol: float = 1e-9) -> bool:
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= tol


def _samples(rng: np.random.Generator, env, target: Polygon, contacts, n: int = 40) -> np.ndarray:
    """Uniform points, points near the contacts, and points behind them (beyond a contact on
    a line from a point of the target's boundary)."""
    x0, y0, x1, y1 = env.bounds
    pts = [np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])]
    for c in contacts:
        cv = np.asarray(c, dtype=float)
        pts.append(cv + rng.normal(0.0, 0.4, (n // 2, 2)))
    line = target.exterior
    y = shapely.get_coordinates(
        shapely.line_interpolate_point(line, rng.uniform(0, line.length, n))
    )
    c0 = np.asarray(contacts[0], dtype=float)
    d = c0 - y
    d /= np.hypot(d[:, 0], d[:, 1])[:, None]
    pts.append(c0 + d * rng.uniform(0.02, 4.0, n)[:, None])
    return np.concatenate(pts)


def _partial_against_oracle(seed: int) -> tuple[int, int]:
    """(points checked, points behind the first contact that the oracle finds hidden)."""
    env, target, contacts = pinch_scene(seed)
    region = visplan.partial_visibility(env, target)
    rng = np.random.default_rng(20_000 + seed)
    n = 40
    pts = _samples(rng, env, target, contacts, n=n)  # the last n points are behind c0
    P = shapely.points(pts)
    far = shapely.distance(region.boundary, P) > 1e-6 * env.scale
    got = shapely.covers(region, P)
    hidden_behind = 0
    for k in np.flatnonzero(far):
        p = (float(pts[k, 0]), float(pts[k, 1]))
        want = sees_partially_closed(env, target, p)
        assert bool(got[k]) == want, (
            f"seed {seed}: at {list(p)} the region says {bool(got[k])}, the oracle {want}"
        )
        if k >= len(pts) - n and not want and env.free_space.covers(Point(p)):
            hidden_behind += 1
    return int(far.sum()), hidden_behind


@pytest.mark.parametrize("seed", FAST_SEEDS)
def test_partial_visibility_agrees_with_the_closed_oracle(seed):
    checked, _ = _partial_against_oracle(seed)
    assert checked > 50


@pytest.mark.slow
@pytest.mark.parametrize("seed", SLOW_SEEDS)
def test_partial_visibility_agrees_with_the_closed_oracle_many_scenes(seed):
    checked, _ = _partial_against_oracle(seed)
    assert checked > 50


def test_the_samples_behind_the_contacts_are_often_hidden():
    """The scenes discriminate: many sampled placements behind a contact, in free space, see
    the target only through the contact, so a product that let the line through would fail."""
    hidden = sum(_partial_against_oracle(seed)[1] for seed in range(0, 24, 3))
    assert hidden >= 40


def _complete_against_oracle(seed: int) -> int:
    env, target, contacts = pinch_scene(seed)
    region = visplan.complete_visibility(env, target)
    partial = visplan.partial_visibility(env, target)
    # Seeing all of the target is seeing part of it.
    assert region.difference(partial).area <= 1e-9 * env.scale**2, seed
    rng = np.random.default_rng(30_000 + seed)
    pts = _samples(rng, env, target, contacts, n=60)
    P = shapely.points(pts)
    far = shapely.distance(region.boundary, P) > 1e-6 * env.scale
    got = shapely.covers(region, P)
    want = sees_completely(env, target.convex_hull, pts)
    bad = np.flatnonzero(far & (got != want))
    assert not len(bad), f"seed {seed}: disagree at {pts[bad].tolist()[:5]}"
    return int(far.sum())


@pytest.mark.parametrize("seed", FAST_SEEDS)
def test_complete_visibility_agrees_with_the_hull_oracle(seed):
    assert _complete_against_oracle(seed) > 50


@pytest.mark.slow
@pytest.mark.parametrize("seed", SLOW_SEEDS)
def test_complete_visibility_agrees_with_the_hull_oracle_many_scenes(seed):
    assert _complete_against_oracle(seed) > 50


@pytest.mark.parametrize("seed", range(240))
def test_pinch_points_are_the_contacts(seed):
    """Exactly the points where the generator made obstacles (or an obstacle and the wall, or a
    merged obstacle and its own pocket) touch; free space falls apart around each of them."""
    env, _, contacts = pinch_scene(seed)
    got = [tuple(q) for q in env.pinch_points.tolist()]
    for c in contacts:
        assert any(_same_point(c, q) for q in got), f"seed {seed}: contact {c} not reported"
    for q in got:
        assert any(_same_point(c, q) for c in contacts), f"seed {seed}: {q} is no contact"
        assert local_pieces(env, q, 0.01) >= 2, f"seed {seed}: free space not pinched at {q}"


@pytest.mark.parametrize("seed", range(0, 240, 5))
def test_a_disc_cannot_pass_a_pinch_point(seed):
    """Against the clearance oracle: the disc is free where the clearance is at least its
    radius and not where it is below the radius less the allowed touch, and a segment through
    a contact is never free, for a disc of 5 cm and for one smaller than the tolerance."""
    env, _, contacts = pinch_scene(seed)
    rng = np.random.default_rng(40_000 + seed)
    for r in (0.05, 0.25 * env.tolerance):
        checker = DiscChecker(env, r)
        for c in contacts:
            cv = np.asarray(c, dtype=float)
            assert not checker.disc_free(*cv), (seed, c, r)
            near = cv + rng.normal(0.0, 3 * r, (60, 2))
            want = clearance(env, near)
            # Touching is allowed up to min(tolerance, r / 2) (motion.DiscChecker).
            slack = min(env.tolerance, 0.5 * r)
            for q, w in zip(near, want, strict=True):
                if w >= r * (1 + 1e-6):
                    assert checker.disc_free(*q), (seed, q.tolist(), r, w)
                elif w < (r - slack) * (1 - 1e-6):
                    assert not checker.disc_free(*q), (seed, q.tolist(), r, w)
            # Through the contact, from one side to the other.
            u = rng.normal(size=2)
            u *= 4 * r / np.hypot(*u)
            a, b = cv + u, cv - u
            assert clearance(env, sample_path(np.array([a, b]), step=r / 4)).min() < r
            assert not checker.segment_free(a, b), (seed, c, r)


# -- hand-made cases with a known answer --------------------------------------------------------


def _corner_boxes() -> tuple[visplan.Environment, Polygon, Polygon]:
    """Boxes [3, 5]^2 and [5, 7]^2 touching at (5, 5) in a 10 x 8 room, a target up-left of
    the contact, and the cone behind the contact that sight lines through it would reach."""
    env = visplan.Environment(box(0, 0, 10, 8), [box(3, 3, 5, 5), box(5, 5, 7, 7)])
    target = box(3.5, 6.0, 4.0, 6.5)
    # Lines from the target through (5, 5) leave between slopes -3/2 (from (4, 6.5)) and -2/3
    # (from (3.5, 6)); they meet the floor at x = 5 + 5 / 1.5 and the right wall at
    # y = 5 - 5 * 2 / 3.
    cone = Polygon([(5, 5), (5 + 5 / 1.5, 0), (10, 0), (10, 5 - 10 / 3)])
    return env, target, cone


def test_two_boxes_touching_at_a_corner_hide_the_cone_behind_them():
    env, target, cone = _corner_boxes()
    assert env.pinch_points.tolist() == [[5.0, 5.0]]
    # The cone's area by the shoelace formula on the hand-computed corners.
    x = [5, 5 + 5 / 1.5, 10, 10]
    y = [5, 0, 0, 5 - 10 / 3]
    shoelace = 0.5 * abs(sum(x[i] * y[(i + 1) % 4] - x[(i + 1) % 4] * y[i] for i in range(4)))
    assert cone.area == pytest.approx(shoelace)
    assert cone.area > 6.0
    region = visplan.partial_visibility(env, target)
    # Every sight line from the cone to the target runs through (5, 5) or through a box.
    assert region.intersection(cone).area < 1e-9
    for p in [(6.0, 4.0), (7.5, 2.5), (9.5, 1.0), (5.2, 4.8)]:
        assert cone.contains(Point(p))
        assert not sees_partially_closed(env, target, p)
    # The target's own quadrant sees it, and so does the room to the left of box A.
    assert region.covers(box(0.5, 5.5, 4.9, 7.9).difference(target))
    assert region.covers(Point(1.0, 1.0))
    complete = visplan.complete_visibility(env, target)
    assert complete.intersection(cone).area < 1e-9


def test_the_hidden_cone_is_gone_when_the_boxes_part():
    """The same scene with the boxes 1 cm apart: the gap is a real one, and the product sees
    through it (so the test above is decided by the contact, not by the boxes' shape)."""
    env = visplan.Environment(box(0, 0, 10, 8), [box(3, 3, 4.99, 4.99), box(5, 5, 7, 7)])
    target = box(3.5, 6.0, 4.0, 6.5)
    assert env.pinch_points.shape == (0, 2)
    region = visplan.partial_visibility(env, target)
    assert region.covers(Point(6.0, 3.5))
    assert sees_partially_closed(env, target, (6.0, 3.5))


def _pocket_merged() -> tuple[visplan.Environment, Polygon, Polygon]:
    """Four walls around a 2 x 2 m pocket; the right wall starts at the bottom wall's corner,
    so the pocket meets the outside only at (5, 2) (the walls merge into one obstacle whose
    hole touches its outline there)."""
    walls = [box(2, 1, 5, 2), box(2, 1, 3, 5), box(2, 4, 6, 5), box(5, 2, 6, 4)]
    env = visplan.Environment(box(0, 0, 10, 8), walls)
    pocket = box(3, 2, 5, 4)
    return env, box(3.8, 2.8, 4.2, 3.2), pocket


def _pocket_two_ells() -> tuple[visplan.Environment, Polygon, Polygon]:
    """Two L-shaped obstacles around a 2 x 2 m pocket touching at its corners (3, 4) and
    (5, 2) only: two pinch points, no other opening."""
    low = Polygon([(2, 1), (5, 1), (5, 2), (3, 2), (3, 4), (2, 4)])
    high = Polygon([(3, 4), (5, 4), (5, 2), (6, 2), (6, 5), (3, 5)])
    env = visplan.Environment(box(0, 0, 10, 8), [low, high])
    return env, box(3.8, 2.8, 4.2, 3.2), box(3, 2, 5, 4)


@pytest.mark.parametrize("make", [_pocket_merged, _pocket_two_ells])
def test_a_pocket_whose_only_openings_are_pinches(make):
    env, target, pocket = make()
    want_pinches = [[5.0, 2.0]] if make is _pocket_merged else [[3.0, 4.0], [5.0, 2.0]]
    assert env.pinch_points.tolist() == want_pinches
    region = visplan.partial_visibility(env, target)
    # Known answer: exactly the pocket (its closure) without the target.
    assert region.symmetric_difference(pocket.difference(target)).area < 1e-9
    outside = [(5.5, 1.5), (6.5, 1.0), (5.2, 1.8), (8.0, 6.0)]
    if make is _pocket_two_ells:
        outside.append((2.8, 4.2))  # beside the second pinch, (3, 4)
    for p in outside:
        assert env.free_space.covers(Point(p))  # outside the pocket, beside a pinch or far
        assert not region.covers(Point(p))
        assert not sees_partially_closed(env, target, p)
    complete = visplan.complete_visibility(env, target)
    assert complete.difference(pocket).area < 1e-9
    assert complete.area > 0.5 * pocket.area
    # A disc robot inside cannot get out.
    plan = plan_motion(env, (4.0, 2.3), [(8.0, 1.0)], robot_radius=0.05, time_limit=1.0)
    assert not plan.found
    assert not DiscChecker(env, 0.05).segment_free((4.7, 2.3), (5.3, 1.7))

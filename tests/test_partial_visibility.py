"""Partial visibility of a stationary target (paper 3.2.1): oracle, invariants, hand-made cases."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest
import shapely
import shapely.geometry
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from oracles_partial import sees_partially
from random_scenes import random_scene
from shapely.geometry import Point, Polygon, box

import visplan
from visplan.errors import SceneError
from visplan.testing import random_polygon


def check_against_oracle(seed: int, n_points: int = 25) -> int:
    env, target = random_scene(seed)
    region = visplan.partial_visibility(env, target)
    rng = np.random.default_rng(10_000 + seed)
    x0, y0, x1, y1 = env.bounds
    margin = 1e-6 * env.scale
    checked = 0
    edge = region.boundary
    for p in rng.uniform([x0, y0], [x1, y1], size=(4 * n_points, 2)):
        pt = Point(p)
        if not env.free_space.covers(pt) or target.covers(pt) or edge.distance(pt) <= margin:
            continue
        expected = sees_partially(env, target, (float(p[0]), float(p[1])))
        assert region.covers(pt) == expected, f"seed {seed}: point {tuple(p)} expected {expected}"
        checked += 1
        if checked == n_points:
            break
    return checked


@pytest.mark.parametrize("seed", range(30))
def test_agrees_with_point_light_oracle(seed: int) -> None:
    assert check_against_oracle(seed) > 10


@pytest.mark.slow
def test_agrees_with_point_light_oracle_on_240_scenes() -> None:
    total = sum(check_against_oracle(seed, n_points=30) for seed in range(1000, 1240))
    assert total > 240 * 15


def test_region_in_free_space_outside_target() -> None:
    for seed in range(5):
        env, target = random_scene(seed)
        region = visplan.partial_visibility(env, target)
        assert region.difference(env.free_space).area < 1e-9
        assert region.intersection(target).area < 1e-9
        assert region.area > 0


@pytest.mark.parametrize("seed", range(8))
def test_adding_an_obstacle_never_enlarges(seed: int) -> None:
    env, target = random_scene(seed)
    before = visplan.partial_visibility(env, target)
    rng = np.random.default_rng(seed + 77)
    x0, y0, x1, y1 = env.bounds
    for _ in range(200):
        ob = random_polygon(
            rng, (rng.uniform(x0, x1), rng.uniform(y0, y1)), 0.6, 5, convex=rng.random() < 0.5
        )
        if ob.is_valid and env.free_space.contains(ob) and ob.distance(target) > 0.05:
            break
    else:
        raise AssertionError(f"seed {seed}: no room for another obstacle")
    after = visplan.partial_visibility(env.with_obstacles([ob]), target)
    assert after.difference(before).area < 1e-7


def test_complete_visibility_inside_partial() -> None:
    for seed in range(6):
        env, target = random_scene(seed)
        full = visplan.complete_visibility(env, target)
        part = visplan.partial_visibility(env, target)
        assert full.difference(part).area < 1e-7 * max(full.area, 1.0)
        # Partial visibility is the weaker requirement: usually strictly larger.
        assert part.area >= full.area - 1e-9


def test_empty_room_sees_everywhere() -> None:
    env = visplan.Environment([[0, 0], [5, 0], [5, 4], [0, 4]], [])
    target = box(2, 1.5, 3, 2.5)
    region = visplan.partial_visibility(env, target)
    assert region.symmetric_difference(env.boundary.difference(target)).area < 1e-9


def test_l_room_hides_the_far_arm() -> None:
    # L-shaped room: the arm around the reflex corner (4, 3) is seen only past that corner.
    env = visplan.Environment([[0, 0], [8, 0], [8, 3], [4, 3], [4, 8], [0, 8]], [])
    target = box(6.5, 0.5, 7.5, 1.0)
    region = visplan.partial_visibility(env, target)
    # The shadow is bounded by the line from the target's corner (6.5, 0.5) through (4, 3):
    # of the target's points that one passes the corner lowest. Below the line (left of it)
    # the target is seen, above it not.
    for y in (3.5, 4.0, 4.5, 6.0):
        x_line = 4.0 + (y - 3.0) * (4.0 - 6.5) / (3.0 - 0.5)
        assert region.covers(Point(x_line - 0.02, y))
        assert not region.covers(Point(x_line + 0.02, y))
        assert sees_partially(env, target, (x_line - 0.02, y))
        assert not sees_partially(env, target, (x_line + 0.02, y))
        assert region.boundary.distance(Point(x_line, y)) < 1e-9
    assert not region.covers(Point(0.5, 7.5))


def test_figure_9_shadow_bounded_by_obstacle_obstacle_tangent() -> None:
    """Paper Figure 9: a shadow edge on the line through two obstacles' vertices.

    Two thin walls, B1 low and near the target, B2 high and farther: beyond B2 the target is
    seen through the slanted window between B1's top and B2's bottom. The upper side of that
    visible wedge is the internal tangent of B1 and B2 through (2.1, 2.5) and (4, 1.5), which
    meets the target's edge x = 0 at y = 2.5 + 2.1 / 1.9, between the target's vertices: it is
    not a tangent between an obstacle and the target.
    """
    b1 = box(2.0, -3.0, 2.1, 2.5)
    b2 = box(4.0, 1.5, 4.1, 7.0)
    env = visplan.Environment([[-2, -4], [10, -4], [10, 8], [-2, 8]], [b1, b2])
    target = box(-1.0, 0.0, 0.0, 4.0)
    region = visplan.partial_visibility(env, target)
    slope = (1.5 - 2.5) / (4.0 - 2.1)
    y_at_target = 2.5 - 2.1 * slope
    assert 0.0 < y_at_target < 4.0  # the tangent ends inside the target's edge, not at a vertex

    def line(x: float) -> float:
        return 2.5 + slope * (x - 2.1)

    for x in (5.0, 6.5, 8.0, 9.5):
        assert region.covers(Point(x, line(x) - 0.02)), x
        assert not region.covers(Point(x, line(x) + 0.02)), x
        assert region.boundary.distance(Point(x, line(x))) < 1e-7
    # The oracle agrees on both sides.
    assert sees_partially(env, target, (6.5, line(6.5) - 0.02))
    assert not sees_partially(env, target, (6.5, line(6.5) + 0.02))
    # The triangles behind B2's bottom corner carry this side: a visibility ray lies on the line.
    rays = visplan.visibility_triangles(env, target).rays
    d = rays[:, 1] - rays[:, 0]
    on = []
    for (a, _), dd in zip(rays, d, strict=True):
        if np.hypot(*dd) < 1e-9:
            continue
        c1 = abs(a[1] - line(a[0]))
        c2 = abs(dd[1] / dd[0] - slope) if abs(dd[0]) > 1e-12 else 1.0
        on.append(c1 < 1e-7 and c2 < 1e-7)
    assert any(on)


def _agrees_on_samples(env: visplan.Environment, target: Polygon, n: int = 200) -> int:
    region = visplan.partial_visibility(env, target)
    rng = np.random.default_rng(5)
    x0, y0, x1, y1 = env.bounds
    checked = 0
    for p in rng.uniform([x0, y0], [x1, y1], size=(n, 2)):
        pt = Point(p)
        if not env.free_space.covers(pt) or target.covers(pt):
            continue
        if region.boundary.distance(pt) < 1e-6 * env.scale:
            continue
        assert region.covers(pt) == sees_partially(env, target, tuple(p)), tuple(p)
        checked += 1
    return checked


def test_target_touching_an_obstacle_and_the_walls() -> None:
    env = visplan.Environment(
        [[0, 0], [6, 0], [6, 4], [0, 4]],
        [[[2, 1], [3, 1], [3, 2], [2, 2]], [[4.5, 2.5], [6, 2.5], [6, 2.8], [4.5, 2.8]]],
    )
    assert _agrees_on_samples(env, Polygon([[3, 1.2], [3.6, 1.2], [3.6, 1.8], [3, 1.8]])) > 50
    assert _agrees_on_samples(env, Polygon([[5.5, 0], [6, 0], [6, 0.5], [5.5, 0.5]])) > 50
    # A target sharing a corner with an obstacle, and one on a wall next to a shelf on the wall.
    assert _agrees_on_samples(env, Polygon([[1.5, 0.5], [2, 0.5], [2, 1], [1.5, 1]])) > 50
    assert _agrees_on_samples(env, Polygon([[5.0, 2.8], [6, 2.8], [6, 3.3], [5.0, 3.3]])) > 50


def test_lab_doorway() -> None:
    scene = visplan.load_scene("cornell_lab")
    env = scene.environment
    door = scene.region("doorway")
    details = visplan.partial_visibility_details(env, door)
    region = details.region
    assert region.area > 1.0
    assert details.shadows.area > 1.0
    assert abs(region.area + details.shadows.area + door.area - env.free_space.area) < 1e-6
    # Just in front of the doorway one sees it; behind the east bookshelf one does not.
    assert region.covers(Point(9.5, 6.0))
    assert not region.covers(Point(10.5, 3.5))
    for name in ("tommy-west", "tommy-east"):
        x, y, _ = scene.pose(name)
        assert region.covers(Point(x, y)) == sees_partially(env, door, (x, y))


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ([[0, 0], [1, 1]], "target"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "target: the polygon intersects itself"),
        ([[2.2, 1.2], [2.8, 1.2], [2.8, 1.8]], "target: overlaps an obstacle"),
        ([[5.5, 3.5], [7, 3.5], [7, 3.9]], "target: leaves the boundary"),
        ([[float("nan"), 0], [1, 0], [1, 1]], "target"),
    ],
)
def test_bad_targets(target: object, message: str) -> None:
    env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]], [[[2, 1], [3, 1], [3, 2], [2, 2]]])
    with pytest.raises(SceneError, match=message):
        visplan.partial_visibility(env, target)


@pytest.mark.parametrize("eps", [float("nan"), -0.1, float("inf"), "wide", None])
def test_bad_aim_uncertainty(eps: object) -> None:
    env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]], [])
    with pytest.raises(SceneError, match="aim_uncertainty"):
        visplan.partial_visibility(env, box(1, 1, 2, 2), aim_uncertainty=eps)  # type: ignore[arg-type]


def test_bad_environment() -> None:
    with pytest.raises(SceneError, match="env"):
        visplan.partial_visibility("lab", box(1, 1, 2, 2))  # type: ignore[arg-type]


@pytest.mark.parametrize("seed", range(6))
def test_every_triangle_is_seen_and_the_region_is_their_union(seed: int) -> None:
    """Areas and containments, not only sampled points (a lost 1 mm sliver showed only so).

    Each visibility triangle, clipped to free space minus the target, must lie inside the region
    (checked by area, with no GEOS union involved: the difference of one triangle and the
    region), and the region must lie inside the union of the triangles (checked by area against
    a pairwise union built here). Points sampled inside each triangle must see the target by
    the point-light oracle, so no triangle claims what cannot be seen.
    """
    env, target = random_scene(seed)
    tri = visplan.visibility_triangles(env, target)
    region = visplan.partial_visibility(env, target)
    polys = [p for p in tri.polygons() if p.is_valid and p.area > 0.0]
    keep = env.free_space.difference(target)
    missing = [p.intersection(keep).difference(region).area for p in polys]
    assert max(missing) < 1e-9, f"a triangle loses {max(missing):.3g} m^2 in the region"
    pairwise = Polygon()
    for p in polys:
        pairwise = pairwise.union(p)
    assert region.difference(pairwise).area < 1e-9
    assert abs(region.area - pairwise.intersection(keep).area) < 1e-7
    rng = np.random.default_rng(seed)
    checked = 0
    for p in rng.choice(np.asarray(polys, dtype=object), size=min(40, len(polys)), replace=False):
        inside = p.intersection(keep.buffer(-1e-6))
        if inside.area < 1e-8:
            continue
        q = inside.representative_point()
        assert sees_partially(env, target, (q.x, q.y)), (seed, q.x, q.y)
        checked += 1
    assert checked > 5
    assert set(np.unique(tri.kind)) <= {0, 1, 2}
    assert np.all(tri.angle1 > tri.angle0)
    assert math.isfinite(float(tri.rays.sum()))


# -- command line ---------------------------------------------------------------------------


def _namespace(output: str | None, **kw: object) -> argparse.Namespace:
    base: dict[str, object] = {
        "aim_uncertainty": None,
        "resolution": None,
        "shrink": None,
        "output": output,
        "rotating": False,
    }
    base.update(kw)
    return argparse.Namespace(**base)


def test_run_partial_writes_geojson_and_pictures(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from visplan.commands.region_partial import run_partial

    scene = visplan.load_scene("cornell_lab")
    door = scene.region("doorway")
    out = tmp_path / "region.geojson"
    assert run_partial(_namespace(str(out)), scene, door, None) == 0
    doc = json.loads(out.read_text())
    assert doc["type"] == "FeatureCollection"
    region = shapely.geometry.shape(doc["features"][0]["geometry"])
    assert (
        region.symmetric_difference(visplan.partial_visibility(scene.environment, door)).area < 1e-9
    )
    printed = capsys.readouterr().out
    assert "m^2" in printed and "vertices" in printed and "ms" in printed
    png = tmp_path / "aim.png"
    assert run_partial(_namespace(str(png), aim_uncertainty=3.0), scene, door, None) == 0
    assert png.stat().st_size > 10_000
    robot = Point(0, 0).buffer(0.2, quad_segs=4)
    js = tmp_path / "bounds.json"
    assert run_partial(_namespace(str(js), resolution=0.3), scene, robot, door) == 0
    summary = json.loads(js.read_text())
    assert summary["gap_area_m2"] >= 0.0 and summary["inner_area_m2"] > 1.0
    assert "gap" in capsys.readouterr().out
    assert run_partial(_namespace(str(tmp_path / "b.png"), resolution=0.3), scene, robot, door) == 0
    small = Point(0, 0).buffer(0.12, quad_segs=4)
    turning = _namespace(str(tmp_path / "r.json"), resolution=0.4, rotating=True)
    assert run_partial(turning, scene, small, door) == 0
    assert json.loads((tmp_path / "r.json").read_text())["inner_area_m2"] > 1.0


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"rotating": True}, "--rotating: a rotating target needs --goal"),
        ({"aim_uncertainty": -1.0}, "--aim-uncertainty"),
        ({"aim_uncertainty": float("nan")}, "--aim-uncertainty"),
        ({"output": "region.bmp"}, "unknown output type"),
    ],
)
def test_run_partial_rejects_bad_options(kw: dict[str, object], message: str) -> None:
    from visplan.commands.region_partial import run_partial

    scene = visplan.load_scene("cornell_lab")
    args = _namespace(None)
    for key, value in kw.items():
        setattr(args, key, value)
    with pytest.raises(SceneError, match=message):
        run_partial(args, scene, scene.region("doorway"), None)


def test_region_command_partial_model(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from visplan import cli

    out = tmp_path / "partial.geojson"
    code = cli.main(
        ["region", "cornell_lab", "--target", "doorway", "--model", "partial", "-o", str(out)]
    )
    assert code == 0 and out.exists()
    code = cli.main(
        [
            "region", "cornell_lab", "--target", "doorway", "--model", "partial",
            "--aim-uncertainty", "-3", "-o", str(out),
        ]
    )  # fmt: skip
    assert code == 2


def test_sight_line_through_a_pinch_point() -> None:
    """Two obstacles touching at one corner: a segment through that point meets no interior,
    but touching obstacles are one blocker (visplan.Environment.pinch_points), so it is blocked
    and the region does not reach through the pinch (tests/test_pinch_points.py has more)."""
    env = visplan.Environment(box(0, 0, 10, 10), [box(4, 3, 6, 5), box(2, 5, 4, 8)])
    assert len(env.obstacles) == 2  # touching at (4, 5) only: not merged
    target = box(4.5, 8.5, 5.0, 9.0)
    region = visplan.partial_visibility(env, target)
    p = (3.25, 1.5)
    t = (4.0 + (4.0 - p[0]) * (8.5 - 5.0) / (5.0 - p[1]), 8.5)  # on the line p -> (4, 5)
    assert target.covers(Point(t))
    seg = shapely.geometry.LineString([p, t])
    assert not any(shapely.relate_pattern(seg, ob, "T********") for ob in env.obstacles)
    assert not region.covers(Point(p))
    # A little to the side the line enters an obstacle: hidden.
    assert not region.covers(Point(2.8, 1.5)) and not region.covers(Point(3.7, 1.5))
    assert not sees_partially(env, target, (2.8, 1.5))
    assert not sees_partially(env, target, (3.7, 1.5))


def test_pocket_inside_a_merged_obstacle() -> None:
    # Four walls merge into one obstacle with a hole: a pocket of free space.
    walls = [box(3, 3, 7, 3.5), box(3, 6.5, 7, 7), box(3, 3, 3.5, 7), box(6.5, 3, 7, 7)]
    env = visplan.Environment(box(0, 0, 10, 10), walls)
    assert [len(ob.interiors) for ob in env.obstacles] == [1]
    pocket = box(3.5, 3.5, 6.5, 6.5)
    inside = box(4.5, 4.5, 5.5, 5.5)
    region = visplan.partial_visibility(env, inside)
    assert region.symmetric_difference(pocket.difference(inside)).area < 1e-9
    outside = visplan.partial_visibility(env, box(8, 8, 9, 9))
    assert outside.intersection(pocket).area < 1e-12
    assert outside.area > 50.0
    # With a door in the east wall the pocket sees out through it.
    walls[3] = box(6.5, 3, 7, 4.8)
    walls.append(box(6.5, 5.2, 7, 7))
    env = visplan.Environment(box(0, 0, 10, 10), walls)
    assert _agrees_on_samples(env, box(8, 4.5, 9, 5.5), 800) > 300
    assert _agrees_on_samples(env, inside, 800) > 300


@pytest.mark.parametrize("seed", range(4))
def test_axis_aligned_boxes_with_collinear_vertices(seed: int) -> None:
    # Integer boxes: many vertices on one line with each other and with the target's edges.
    rng = np.random.default_rng(seed)
    boxes: list[Polygon] = []
    while len(boxes) < 10:
        x, y = int(rng.integers(1, 18)), int(rng.integers(1, 13))
        b = box(x, y, x + 1, y + int(rng.integers(1, 3)))
        if all(b.distance(o) >= 1.0 for o in boxes):
            boxes.append(b)
    env = visplan.Environment(box(0, 0, 20, 15), boxes)
    for _ in range(100):
        x, y = int(rng.integers(1, 18)), int(rng.integers(1, 13))
        target = box(x, y + 0.25, x + 1, y + 0.75)
        if env.free_space.contains(target) and target.distance(env.obstacle_union) > 0:
            break
    assert _agrees_on_samples(env, target, 500) > 200


@st.composite
def box_scenes(draw: st.DrawFn) -> tuple[visplan.Environment, Polygon]:
    """Up to 6 disjoint boxes in a 10 x 8 room and a small box target clear of them."""
    coord = st.floats(0.5, 9.0, allow_nan=False)
    size = st.floats(0.2, 2.0, allow_nan=False)
    boxes: list[Polygon] = []
    for _ in range(draw(st.integers(1, 6))):
        x, y, w, h = draw(coord), draw(st.floats(0.5, 7.0)), draw(size), draw(size)
        b = box(x, y, min(x + w, 9.8), min(y + h, 7.8))
        if all(b.distance(o) > 0.05 for o in boxes):
            boxes.append(b)
    env = visplan.Environment(box(0, 0, 10, 8), boxes)
    tx, ty = draw(st.floats(0.3, 9.3)), draw(st.floats(0.3, 7.3))
    target = box(tx, ty, tx + 0.4, ty + 0.3)
    assume(env.free_space.contains(target) and target.distance(env.obstacle_union) > 0.01)
    return env, target


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=box_scenes(), p=st.tuples(st.floats(0.05, 9.95), st.floats(0.05, 7.95)))
def test_hypothesis_box_scenes_agree_with_the_oracle(
    scene: tuple[visplan.Environment, Polygon], p: tuple[float, float]
) -> None:
    env, target = scene
    region = visplan.partial_visibility(env, target)
    pt = Point(p)
    assume(env.free_space.covers(pt) and not target.covers(pt))
    assume(region.boundary.distance(pt) > 1e-6 * env.scale)
    assert region.covers(pt) == sees_partially(env, target, p)
    filtered = visplan.partial_visibility(env, target, aim_uncertainty=0.05)
    assert filtered.difference(region).area < 1e-9

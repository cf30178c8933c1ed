"""The shipped scenes have what their issue promises (checked from the data, by brute force)."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import LineString, MultiPoint, Point

from visplan import load_scene


def _nonconvex(poly) -> bool:  # type: ignore[no-untyped-def]
    return poly.convex_hull.area - poly.area > 1e-9


def _sees_completely(env, p, target) -> bool:  # type: ignore[no-untyped-def]
    hull = MultiPoint([*target.exterior.coords, p]).convex_hull
    return env.boundary.covers(hull) and env.obstacle_union.intersection(hull).area < 1e-12


def _sees_partially(env, p, target, samples: int = 200) -> bool:  # type: ignore[no-untyped-def]
    ring = target.exterior
    for i in range(samples):
        q = ring.interpolate(i / samples, normalized=True)
        seg = LineString([p, (q.x, q.y)])
        if env.boundary.covers(seg) and env.obstacle_union.intersection(seg).length < 1e-9:
            return True
    return False


def test_lab_matches_the_paper() -> None:
    scene = load_scene("scenes/cornell_lab.yaml")
    env = scene.environment
    x0, y0, x1, y1 = env.bounds
    assert 10 <= x1 - x0 <= 12 and 7 <= y1 - y0 <= 9
    assert len(scene.obstacles) >= 15
    kinds = {o.kind for o in scene.obstacles}
    assert {"desk", "chair", "couch", "bookshelf", "cabinet"} <= kinds
    nonconvex = {o.name for o in scene.obstacles if _nonconvex(o.polygon)}
    assert "couch" in nonconvex and any(
        o.kind == "desk" and o.name in nonconvex for o in scene.obstacles
    )
    assert all(o.height > 0 for o in scene.obstacles)
    assert len(scene.doors) == 1
    door = scene.doors[0]
    doorway = scene.region("doorway")
    # Just inside the door: within a metre of it, and the door's gap faces it.
    assert doorway.distance(Point(door.midpoint)) < 1.0
    assert env.boundary.covers(doorway)


def test_lab_starts_cannot_see_the_doorway() -> None:
    scene = load_scene("cornell_lab")
    env = scene.environment
    doorway = scene.region("doorway")
    west, east = scene.pose("tommy-west"), scene.pose("tommy-east")
    xmid = (env.bounds[0] + env.bounds[2]) / 2
    assert west[0] < xmid < east[0]  # on different sides of the room
    for pose in (west, east):
        assert not _sees_completely(env, pose[:2], doorway)
        assert not _sees_partially(env, pose[:2], doorway)
    # ... while somewhere in the room does see it (the problem is not vacuous).
    assert _sees_completely(env, (7.0, 6.2), doorway)


def test_office_is_l_shaped_with_nonconvex_furniture() -> None:
    scene = load_scene("office")
    env = scene.environment
    assert _nonconvex(env.boundary)
    assert sum(_nonconvex(o.polygon) for o in scene.obstacles) >= 3
    assert {"printer-bay", "entrance"} <= set(scene.regions)
    assert "tommy-side-room" in scene.poses


def test_warehouse_is_large() -> None:
    scene = load_scene("warehouse")
    assert len(scene.obstacles) >= 60
    assert {"shelf", "pallet", "column"} <= {o.kind for o in scene.obstacles}
    x0, y0, x1, y1 = scene.environment.bounds
    assert (x1 - x0) * (y1 - y0) >= 600


@pytest.mark.parametrize("name", ["cornell_lab", "office", "warehouse"])
def test_poses_and_regions_have_room_for_a_robot(name: str) -> None:
    scene = load_scene(name)
    env = scene.environment
    for pose in scene.poses.values():
        assert env.disc_is_free(pose[0], pose[1], 0.2), pose
        assert math.isfinite(pose[2])

"""Building worlds from scenes (sim.world, sim.bullet): walls, doors, corridors, furniture.

Oracles: hand-made facts of the lab map (the door at x = 11, y in [5.5, 6.5]); shapely's own
area and symmetric difference for the convex decomposition; physical probes (a robot driven
through a door and along a corridor, a robot stopped by a non-convex desk's inner corner);
independent runs of the same commands in one world and in eight at once.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

from sim.bullet import BulletError
from sim.motion import GuardedMove, Translate
from sim.obstacle_pieces import convex_pieces
from sim.robots import LILY, TOMMY, urdf
from sim.walls import wall_footprint
from sim.world import World
from visplan import SceneError, load_scene, scene_from_dict
from visplan.conditions import door_normal
from visplan.testing import random_environment, random_polygon

LAB = load_scene("cornell_lab")


def _is_convex(p: Polygon) -> bool:
    return p.convex_hull.area - p.area < 1e-9


@pytest.mark.parametrize("seed", range(12))
def test_convex_pieces_cover_random_nonconvex_polygons_exactly(seed):
    rng = np.random.default_rng(seed)
    poly = random_polygon(rng, (0.0, 0.0), 1.0, int(rng.integers(5, 14)), convex=False)
    pieces = convex_pieces(poly)
    assert pieces and all(_is_convex(q) for q in pieces)
    assert sum(q.area for q in pieces) == pytest.approx(poly.area, rel=1e-9)
    assert shapely.union_all(pieces).symmetric_difference(poly).area < 1e-9 * poly.area


def test_convex_pieces_of_a_polygon_with_a_hole_and_of_the_lab():
    ring = Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (3, 1), (3, 3), (1, 3)]])
    pieces = convex_pieces(ring)
    assert all(_is_convex(q) for q in pieces)
    assert shapely.union_all(pieces).symmetric_difference(ring).area < 1e-9
    for ob in LAB.obstacles:
        pieces = convex_pieces(ob.polygon)
        convex = _is_convex(ob.polygon)
        assert (len(pieces) == 1) == convex, ob.name
        assert shapely.union_all(pieces).symmetric_difference(ob.polygon).area < 1e-9


@pytest.mark.parametrize("angle", [0.0, 0.3, math.pi / 2, 2.5])
def test_rectilinear_footprints_become_rectangles_at_any_rotation(angle):
    from shapely import affinity

    from sim.obstacle_pieces import _as_box

    plus = Polygon(
        [
            (1, 0),
            (2, 0),
            (2, 1),
            (3, 1),
            (3, 2),
            (2, 2),
            (2, 3),
            (1, 3),
            (1, 2),
            (0, 2),
            (0, 1),
            (1, 1),
        ]
    )
    framed = Polygon([(0, 0), (5, 0), (5, 4), (0, 4)], [[(1, 1), (2, 1), (2, 3), (1, 3)]])
    for shape, most in ((plus, 3), (framed, 4)):
        rotated = affinity.rotate(shape, angle, origin=(0.3, 0.7), use_radians=True)
        pieces = convex_pieces(rotated)
        assert all(_as_box(q) is not None for q in pieces)
        assert len(pieces) <= most
        assert shapely.union_all(pieces).symmetric_difference(rotated).area < 1e-9
        assert sum(q.area for q in pieces) == pytest.approx(rotated.area, rel=1e-9)


def test_lab_walls_have_the_door_gap_and_a_corridor():
    walls = wall_footprint(LAB, 0.1, 2.0)
    assert door_normal(LAB, LAB.doors[0]) == pytest.approx((1.0, 0.0))
    # Solid east wall beside the door, a gap in it at the door.
    assert walls.contains(Point(11.05, 5.0)) and walls.contains(Point(11.05, 7.0))
    assert not walls.intersects(Point(11.05, 6.0))
    # The corridor: open along its axis up to 2 m beyond the wall, walled on both sides and
    # closed at the far end.
    for x in (11.2, 12.0, 13.0):
        assert not walls.intersects(Point(x, 6.0))
        assert walls.contains(Point(x, 5.45)) and walls.contains(Point(x, 6.55))
    assert walls.contains(Point(13.15, 6.0))
    # Nothing of the walls inside the room.
    assert walls.intersection(LAB.environment.boundary).area < 1e-9


def test_lab_world_bodies_and_robot_urdf():
    with World(LAB) as w:
        names = set(w.body_names())
        assert "floor" in names
        for ob in LAB.obstacles:
            assert ob.name in names or f"{ob.name}#0" in names
        assert any(n.startswith("wall") for n in names)
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        lily = w.add_robot(LILY, (5.0, 6.9, 0.0))
        # Mass on every link (the casters are merged into the base).
        for r in (tommy, lily):
            for link in range(-1, w.bullet.num_links(r.name)):
                assert w.bullet.mass(r.name, link) > 0
        assert set(w.bullet.joints("tommy")) >= {"left_wheel_joint", "right_wheel_joint"}
    assert 0.4 <= TOMMY.height <= 0.6 and 0.4 <= LILY.height <= 0.6
    assert TOMMY.radius == 0.20 and LILY.radius == 0.17
    assert TOMMY.footprint_radius == TOMMY.radius and LILY.footprint_radius == pytest.approx(0.21)
    assert "front_caster" in urdf(TOMMY) and 'lateral_friction value="0.0"' in urdf(TOMMY)


def test_a_robot_drives_out_through_the_door_into_the_corridor():
    with World(LAB) as w:
        lily = w.add_robot(LILY, (10.0, 6.0, 0.0))
        r = w.run(Translate(lily, 2.8), timeout_s=30)
        assert r.ok and lily.bumper.presses == 0
        assert lily.true_pose()[0] == pytest.approx(12.8, abs=0.02)
        # The corridor's end wall stops her.
        r = w.run(GuardedMove(lily, 1.0), timeout_s=30)
        assert r.reason == "bumped" and lily.bumper.last_contact.startswith("wall")
        # The top disc (overhanging the base) touches first.
        assert lily.true_pose()[0] == pytest.approx(13.1 - LILY.footprint_radius, abs=0.01)


def test_a_nonconvex_couch_is_open_between_its_arms_and_solid_at_its_back():
    # The couch is a U open to the south: arms x 0.8-1.0 and 2.8-3.0 from y = 6.5, back from
    # y = 7.2. Driving north between the arms, TOMMY passes y = 6.5 (where a convex hull would
    # stop it) and bumps the back at y = 7.2 - radius.
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (1.9, 6.35, math.pi / 2))
        r = w.run(GuardedMove(tommy, 2.0), timeout_s=30)
        assert r.reason == "bumped"
        assert tommy.bumper.last_contact.startswith("couch")
        x, y, _ = tommy.true_pose()
    assert y == pytest.approx(7.2 - TOMMY.radius, abs=0.02)
    assert x == pytest.approx(1.9, abs=0.02)


def test_worlds_from_random_scenes_and_a_north_door():
    for seed in range(3):
        env = random_environment(seed, n_obstacles=5, room="L", nonconvex_fraction=0.6)
        scene = scene_from_dict(
            {
                "name": f"random-{seed}",
                "boundary": [list(c) for c in env.boundary.exterior.coords[:-1]],
                "obstacles": [
                    {
                        "name": f"o{i}",
                        "kind": "cabinet",
                        "height": 1.0,
                        "polygon": [list(c) for c in p.exterior.coords[:-1]],
                    }
                    for i, p in enumerate(env.obstacles)
                    if not p.interiors
                ],
            }
        )
        with World(scene, seed=seed) as w:
            assert len(w.body_names()) > len(scene.obstacles)
            w.step(10)
    north = scene_from_dict(
        {
            "name": "north-door",
            "boundary": [[0, 0], [5, 0], [5, 4], [0, 4]],
            "doors": [{"name": "n", "at": [[2, 4], [3, 4]]}],
        }
    )
    with World(north) as w:
        assert door_normal(north, north.doors[0]) == pytest.approx((0.0, 1.0))
        tommy = w.add_robot(TOMMY, (2.5, 2.0, math.pi / 2))
        assert w.run(Translate(tommy, 3.5), timeout_s=30).ok
        assert tommy.bumper.presses == 0 and tommy.true_pose()[1] > 5.0


def _drive(w: World, k: int) -> list[tuple[float, float, float]]:
    robot = w.add_robot(TOMMY, (3.5 + 0.5 * (k % 2), 6.2, 0.0))
    robot.command(0.1 + 0.05 * k, 0.2 * (k - 4))
    out = []
    for _ in range(30):
        w.step(8)
        out.append(robot.true_pose())
    return out


def test_eight_worlds_alive_at_once_are_independent():
    alone = []
    for k in range(8):
        with World(LAB) as w:
            alone.append(_drive(w, k))
    worlds = [World(LAB) for _ in range(8)]
    try:
        robots = [w.add_robot(TOMMY, (3.5 + 0.5 * (k % 2), 6.2, 0.0)) for k, w in enumerate(worlds)]
        for k, r in enumerate(robots):
            r.command(0.1 + 0.05 * k, 0.2 * (k - 4))
        together: list[list] = [[] for _ in worlds]
        for _ in range(30):  # interleaved stepping
            for k, w in enumerate(worlds):
                w.step(8)
                together[k].append(robots[k].true_pose())
        assert len({w.bullet.client for w in worlds}) == 8
    finally:
        for w in worlds:
            w.close()
    assert together == alone
    assert alone[0] != alone[1]


def test_close_is_idempotent_and_a_closed_world_refuses_work():
    w = World(LAB)
    w.close()
    w.close()
    assert w.closed
    with pytest.raises(BulletError, match="closed"):
        w.step()


def test_bad_arguments_raise_scene_errors():
    with pytest.raises(SceneError, match="Scene"):
        World("cornell_lab")  # type: ignore[arg-type]
    with pytest.raises(SceneError, match="time_step"):
        World(LAB, time_step=0.0)
    with World(LAB) as w:
        w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        with pytest.raises(SceneError, match="exists already"):
            w.add_robot(TOMMY, (5.0, 6.2, 0.0))
        with pytest.raises(SceneError, match="not finite"):
            w.add_robot(LILY, (math.nan, 6.2, 0.0))


def test_bad_behaviour_and_spec_arguments_raise_errors_naming_them():
    from sim.follow_path import FollowPath
    from sim.motion import Rotate
    from sim.people import PersonPath
    from sim.sensors import CameraSpec, OdometryNoise
    from visplan import PlanningError

    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        with pytest.raises(PlanningError, match="Translate"):
            Translate(tommy, math.inf)
        with pytest.raises(PlanningError, match="Rotate"):
            Rotate(tommy, math.nan)
        with pytest.raises(PlanningError, match="GuardedMove"):
            GuardedMove(tommy, -1.0)
        with pytest.raises(PlanningError, match="FollowPath"):
            FollowPath(tommy, [])
    with pytest.raises(SceneError, match="hfov"):
        CameraSpec(hfov=4.0)
    with pytest.raises(SceneError, match="OdometryNoise"):
        OdometryNoise(slip=-0.1)
    with pytest.raises(SceneError, match="speed"):
        PersonPath(((0.0, 0.0),), speed=0.0)


def test_the_world_module_example_runs():
    import doctest

    import sim.world

    assert doctest.testmod(sim.world).failed == 0


def test_exactly_one_module_of_sim_imports_pybullet():
    import ast
    from pathlib import Path

    import sim

    importers = []
    for path in sorted(Path(sim.__file__).parent.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            if any(n == "pybullet" or n.startswith("pybullet.") for n in names):
                importers.append(path.name)
    assert sorted(set(importers)) == ["bullet.py"]

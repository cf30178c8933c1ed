"""The bump sensor and TOMMY's camera (sim.sensors).

Oracles: Bullet's closest-point query (``getClosestPoints``, a different computation from the
contact manifold the bumper reads) for the moment of contact; for the camera, the centroid of
the pixels of a small red marker in the rendered image against the pinhole projection of its
centre (the renderer rasterises from the OpenGL matrices; ``project`` is plain arithmetic).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.bodies import Shape
from sim.robots import LILY, TOMMY
from sim.sensors import CameraSpec
from sim.world import World
from visplan import load_scene

LAB = load_scene("cornell_lab")


def _distance_to(world: World, robot: str, prefix: str) -> float:
    """Smallest true distance between the robot's base link and bodies named ``prefix*``."""
    names = [n for n in world.body_names() if n.startswith(prefix)]
    return min(world.bullet.closest_distance(robot, n, 0.5) for n in names)


@pytest.mark.parametrize("speed", [0.1, 0.3, 0.6])
def test_bump_fires_within_one_step_of_contact(speed):
    with World(LAB) as w:
        # Facing east along y = 6.0, the east wall beside the door... x = 11 at y = 6.0 is the
        # door: aim at y = 5.0 instead, where the east wall is solid (bookshelf-east ends 4.8).
        tommy = w.add_robot(TOMMY, (10.0, 5.1, 0.0))
        contact_step = None
        bump_step = None
        tommy.command(speed, 0.0)
        for k in range(2000):
            w.step()
            if contact_step is None and _distance_to(w, "tommy", "wall") <= 1e-3:
                contact_step = k
            if bump_step is None and tommy.bumper.presses:
                bump_step = k
            if contact_step is not None and bump_step is not None:
                break
        assert contact_step is not None, "never reached the wall"
        assert bump_step is not None, "bumper never fired"
        assert contact_step <= bump_step <= contact_step + 1
        assert tommy.bumper.last_contact.startswith("wall")
        assert tommy.bumper.first_time == pytest.approx((bump_step + 1) * w.time_step)


def test_bump_not_from_the_floor():
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (6.0, 6.2, 0.0))
        lily = w.add_robot(LILY, (5.0, 6.9, 0.0))
        tommy.command(0.3, 0.6)  # circles of radius 0.5 m in open floor
        lily.command(0.0, 1.0)
        floor_contacts = 0
        for _ in range(1200):
            w.step()
            floor_contacts += sum(c.other == "floor" for c in w.bullet.contacts("tommy", -1))
        assert floor_contacts > 0  # the casters slide on the floor all along
        assert tommy.bumper.presses == 0 and lily.bumper.presses == 0
        assert not any(e.kind == "bumper" for e in w.events)


def test_bump_from_a_pushed_body_and_release():
    with World(LAB) as w:
        lily = w.add_robot(LILY, (6.0, 6.2, 0.0))
        w.step(30)
        w.bullet.add_compound(
            "crate",
            [Shape("box", (0.1, 0.1, 0.1), rgba=(0.2, 0.8, 0.2, 1))],
            position=(6.6, 6.2, 0.101),
            mass=2.0,
            lateral_friction=0.0,
        )
        w.bullet.set_velocity("crate", (-1.0, 0.0, 0.0))
        w.run_until(lambda: lily.bumper.presses > 0, timeout_s=3)
        assert lily.bumper.last_contact == "crate"
        assert [e.kind for e in w.events] == ["bumper"]
        w.bullet.remove("crate")
        w.step(2)
        assert not lily.bumper.pressed


# -- camera ------------------------------------------------------------------------------------


def _marker_centroid(image: np.ndarray) -> tuple[float, float, int]:
    img = image.astype(int)
    mask = (img[:, :, 0] - img[:, :, 1] > 100) & (img[:, :, 0] - img[:, :, 2] > 100)
    vs, us = np.nonzero(mask)
    if len(us) == 0:
        return math.nan, math.nan, 0
    # Pixel (i, j) covers [i, i+1) x [j, j+1): its centre is at i + 0.5.
    return float(us.mean()) + 0.5, float(vs.mean()) + 0.5, len(us)


@pytest.mark.parametrize("pitch", [0.0, math.radians(12.0)])
@pytest.mark.parametrize(
    ("ahead", "left", "z"),
    [(2.0, 0.0, 0.48), (2.5, 0.6, 0.3), (3.0, -0.8, 0.9), (1.5, 0.5, 0.7), (4.0, -0.9, 0.2)],
)
def test_marker_appears_where_the_pinhole_model_says(ahead, left, z, pitch):
    spec = TOMMY.with_camera(CameraSpec(pitch=pitch))
    with World(LAB) as w:
        tommy = w.add_robot(spec, (3.5, 6.2, 0.1))
        w.step(30)
        x0, y0, th = tommy.true_pose()
        c, s = math.cos(th), math.sin(th)
        point = (x0 + ahead * c - left * s, y0 + ahead * s + left * c, z)
        w.bullet.add_compound(
            "marker", [Shape("box", (0.04, 0.04, 0.04), rgba=(1, 0, 0, 1))], position=point, yaw=th
        )
        image = tommy.camera.capture()
        u, v = tommy.camera.project(point)
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    su, sv, n = _marker_centroid(image)
    assert n > 10, "marker not visible"
    assert abs(su - u) < 2.0 and abs(sv - v) < 2.0


def test_projection_from_an_odometry_pose_matches_the_true_one_when_level():
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.1))
        w.step(30)
        p = (6.0, 6.5, 0.5)
        u0, v0 = tommy.camera.project(p)
        u1, v1 = tommy.camera.project(p, robot_pose=tommy.odometry.pose)
    assert abs(u0 - u1) < 0.5 and abs(v0 - v1) < 0.5


def test_projection_arithmetic_and_points_behind():
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        cam = tommy.camera
        f = cam.spec.focal
        assert f == pytest.approx(160.0 / math.tan(math.radians(30.0)))
        pose = (3.5, 6.2, 0.0)
        eye_x = 3.5 + cam.spec.forward
        # 2 m ahead, 0.5 m to the left, 0.2 m above the lens: u = 160 - f/4, v = 120 - f/10.
        u, v = cam.project((eye_x + 2.0, 6.7, cam.spec.mount_height + 0.2), robot_pose=pose)
        assert u == pytest.approx(160.0 - f * 0.25) and v == pytest.approx(120.0 - f * 0.1)
        assert all(math.isnan(q) for q in cam.project((2.0, 6.2, 0.48), robot_pose=pose))


def test_camera_sizes_and_lily_has_no_camera():
    with World(LAB) as w:
        small = w.add_robot(TOMMY.with_camera(CameraSpec(160, 120)), (3.5, 6.2, 0.0))
        lily = w.add_robot(LILY, (5.0, 6.9, 0.0))
        assert small.camera.capture().shape == (120, 160, 3)
        assert lily.camera is None


def test_colours_by_kind_reach_the_image():
    """Facing the west bookshelf from 1 m: the centre pixel has the bookshelf's hue."""
    from visplan.drawing.scene import KIND_COLOURS

    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (4.0, 4.2, math.pi))
        img = tommy.camera.capture().astype(float)
    pix = img[118:122, 158:162].reshape(-1, 3).mean(axis=0)
    ref = np.array(KIND_COLOURS["bookshelf"])
    # Lighting scales a flat face's colour: compare chromaticity.
    assert pix / pix.sum() == pytest.approx(ref / ref.sum(), abs=0.02)


@pytest.mark.parametrize(
    ("pose", "pitch"),
    [((3.5, 6.2, 0.0), 0.0), ((9.0, 3.0, 1.9), 0.3), ((10.2, 2.6, math.pi / 2), 0.1)],
)
def test_painted_floor_is_the_drawn_floor_pixel_for_pixel(pose, pitch):
    """Oracle: the same view with the tiny renderer drawing the floor itself."""
    images = []
    for paint in (True, False):
        with World(LAB, paint_floor=paint) as w:
            tommy = w.add_robot(TOMMY.with_camera(CameraSpec(pitch=pitch)), pose)
            w.add_robot(LILY, (6.0, 6.9, math.pi))
            w.step(5)
            images.append(tommy.camera.capture())
            assert (w.floor_paint is not None) == paint
    floor_px = np.all(images[1] == images[1][-1, 0], axis=2).sum()
    assert floor_px > 1000  # the view does show floor
    assert np.array_equal(images[0], images[1])


def test_lily_shows_her_t_silhouette_at_four_metres():
    """Red disc wide, red mast narrow, yellow body between, at the widths the pinhole model
    predicts from her dimensions (disc 0.42 m, mast 0.04 m, body 0.34 m across)."""
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (6.5, 6.0, 0.0))
        w.add_robot(LILY, (10.5, 6.0, math.pi))
        w.step(10)
        img = tommy.camera.capture().astype(int)
        distance = 10.5 - 6.5 - TOMMY.camera.forward
    f = TOMMY.camera.focal
    red = (img[:, :, 0] > 120) & (img[:, :, 1] < 60) & (img[:, :, 2] < 60)
    yellow = (img[:, :, 0] > 150) & (img[:, :, 1] > 120) & (img[:, :, 2] < 60)
    red_widths = [int(r.sum()) for r in red if r.any()]
    yellow_widths = [int(r.sum()) for r in yellow if r.any()]
    assert max(red_widths) == pytest.approx(f * 0.42 / distance, abs=3)
    assert min(red_widths) <= f * 0.04 / distance + 2
    assert max(yellow_widths) == pytest.approx(f * 0.34 / distance, abs=3)
    # The disc is above the mast, which is above the body.
    rows_red = np.nonzero(red.any(axis=1))[0]
    rows_yellow = np.nonzero(yellow.any(axis=1))[0]
    assert rows_red.max() < rows_yellow.max() and rows_red.min() < rows_yellow.min()
    widest = rows_red[int(np.argmax(red_widths))]
    assert widest < rows_red[len(rows_red) // 2 + 1]

"""LILY's calibrated model (paper 6.4): one picture of her at a known distance, in a world of
its own.

    "We first built a calibrated visual model of LILY. We used the Panasonic CCD camera mounted
    on TOMMY to take a picture of LILY from a known fixed distance (4 m)."

:func:`calibrate_model` takes that picture in an empty 24 x 12 m room (deterministic, cached per
camera and distance): a frame without LILY, then one with LILY ``distance`` ahead of the optical
centre facing the camera; the Canny edges of the second where it differs from the first are
the model, anchored at the camera's projection of her reference point.
:func:`target_model` adds what the footprint search and the planner need to know about her in
3-D (:class:`visplan.recognition.TargetModel`).
"""

from __future__ import annotations

import math
from functools import lru_cache

from sim.robots import LILY, TOMMY, RobotSpec
from sim.sensors import CameraSpec
from sim.world import World
from visplan.recognition import TargetModel
from visplan.scenario import Scenario
from visplan.scene import scene_from_dict
from visplan.vision import EdgeModel, build_model, foreground_mask

__all__ = ["calibrate_model", "camera_spec", "lily_reference_height", "target_model"]


def lily_reference_height(spec: RobotSpec = LILY) -> float:
    """Height [m] of LILY's reference point: on her axis, half her height up."""
    return 0.5 * spec.height


def camera_spec(scenario: Scenario) -> CameraSpec:
    """TOMMY's camera with the scenario's image size and field of view."""
    base = TOMMY.camera
    assert base is not None
    c = scenario.vision.camera
    return CameraSpec(c.width, c.height, c.hfov, base.forward, base.mount_height, base.pitch)


@lru_cache(maxsize=8)
def calibrate_model(camera: CameraSpec, distance: float = 4.0) -> EdgeModel:
    """LILY's edge model, taken ``distance`` [m] in front of TOMMY's camera (paper 6.4).

    In an empty 24 x 12 m room (a world of its own, deterministic): a frame without LILY, then
    LILY ``distance`` ahead of the optical centre facing the camera; the Canny edges of the
    second frame where it differs from the first (:func:`visplan.foreground_mask`) are the
    model, anchored at the camera's projection of her reference point.
    """
    room = scene_from_dict(
        {"name": "calibration-floor", "boundary": [[0, 0], [24, 0], [24, 12], [0, 12]]},
        "<calibration>",
    )
    tommy_pose = (2.0, 6.0, 0.0)
    with World(room, seed=0) as w:
        tommy = w.add_robot(TOMMY.with_camera(camera), tommy_pose)
        w.step(5)
        assert tommy.camera is not None
        background = tommy.camera.capture()
        at = (tommy_pose[0] + camera.forward + distance, tommy_pose[1], math.pi)
        w.add_robot(LILY, at)
        w.step(5)
        image = tommy.camera.capture()
        anchor = tommy.camera.project((at[0], at[1], lily_reference_height()))
    return build_model(
        image, distance, mask=foreground_mask(image, background), anchor=anchor, min_points=20
    )


@lru_cache(maxsize=8)
def target_model(camera: CameraSpec, distance: float = 4.0) -> TargetModel:
    """LILY's model with its 3-D meaning: her footprint on the floor is her base's disc."""
    return TargetModel(
        calibrate_model(camera, distance),
        reference_height=lily_reference_height(),
        focal=camera.focal,
        camera_height=camera.mount_height,
        footprint_radius=LILY.radius,
        height=LILY.height,
    )

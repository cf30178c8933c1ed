"""visplan.sensing and the sensing-aware planner: the field-of-view and recognition-range
constraints are exact regions, conservative, and the plan says what each removed.

Oracles: the angle under which the camera sees each point of the grown goal, computed here
point by point from sampled robot positions (with the camera ``forward`` ahead on the line to
the goal's centroid); distances to the goal's core; the synthetic cylinder model's matching
extent.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, box

from visplan import Environment, PlanningError, plan_viewpoint
from visplan.camera import CameraSpec
from visplan.recognition import TargetModel
from visplan.sensing import SensingModel, recognition_range, sensing_region

CAM = CameraSpec(320, 240, math.radians(60.0), forward=0.11, mount_height=0.48)
TARGET = TargetModel.cylinder(0.17, 0.56, CAM)
ENV = Environment([[0, 0], [10, 0], [10, 8], [0, 8]], [[[3, 2], [3.4, 2], [3.4, 6], [3, 6]]])
GOAL = box(8.0, 3.7, 8.5, 4.3)
SENSING = SensingModel(CAM, TARGET)


def _samples(n: int = 4000, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform((0.2, 0.2), (9.8, 7.8), (n, 2))


def _worst_angle(p: np.ndarray, goal, radius: float) -> float:
    """Largest angle [rad] between the aim at the centroid and a point of the grown goal, from
    the camera of a robot at ``p``."""
    c = np.array(goal.centroid.coords[0])
    d = c - p
    dist = float(np.hypot(*d))
    cam = p + CAM.forward * d / dist
    aim = math.atan2(c[1] - cam[1], c[0] - cam[0])
    pts = np.asarray(goal.buffer(radius, quad_segs=32).exterior.coords)
    ang = np.arctan2(pts[:, 1] - cam[1], pts[:, 0] - cam[0]) - aim
    return float(np.abs(np.remainder(ang + math.pi, 2 * math.pi) - math.pi).max())


def test_field_of_view_region_is_exact_up_to_the_camera_offset():
    sr = sensing_region(ENV, GOAL, SENSING)
    alpha = sr.details["alpha_rad"]
    widest = sr.details["widest_radius_m"]
    pts = _samples()
    inside = shapely.covers(sr.field_of_view, shapely.points(pts))
    far_from_goal = shapely.distance(GOAL, shapely.points(pts)) > 0.6
    angles = np.array([_worst_angle(p, GOAL, widest) for p in pts])
    # Conservative: every position kept sees the whole grown goal within the half-angle.
    assert inside.sum() > 100
    assert (angles[inside] <= alpha + 1e-6).all()
    # And not much more than the camera offset is lost: a position whose camera sees it with
    # room to spare is kept.
    spare = (angles < alpha - 0.04) & far_from_goal
    assert inside[spare].mean() > 0.97


def test_range_region_keeps_the_core_within_the_far_distance():
    sr = sensing_region(ENV, GOAL, SENSING)
    near, far = sr.recognition_range
    assert 0 < near < far
    core = np.asarray(GOAL.buffer(-0.17).exterior.coords)
    pts = _samples(seed=1)
    inside = shapely.covers(sr.far, shapely.points(pts))
    assert inside.sum() > 20
    for p in pts[inside]:
        assert np.hypot(*(core - p).T).max() <= far + 1e-6
    near_in = shapely.covers(sr.near, shapely.points(pts))
    assert (shapely.distance(GOAL, shapely.points(pts[near_in])) >= near - 1e-6).all()


def test_far_distance_is_where_the_extent_fills_the_room_of_a_target_in_the_goal():
    _near, far, details = recognition_range(SENSING, GOAL)
    room = 2 * TARGET.footprint_radius
    _, ext = TARGET.matching_extent(far, CAM, threshold=2.0, fraction=0.8)
    used = ext + SENSING.pose_error(far)
    assert used < room  # the extent plus the pose error fits ...
    _, ext2 = TARGET.matching_extent(far * 1.1, CAM, threshold=2.0, fraction=0.8)
    assert ext2 + SENSING.pose_error(far * 1.1) + 0.0 > room - 0.06  # ... and not much farther
    # A sharper camera can recognize from farther away.
    cam2 = CAM.with_size(640, 480)
    far2 = recognition_range(SensingModel(cam2, TargetModel.cylinder(0.17, 0.56, cam2)), GOAL)[1]
    assert far2 > far
    assert details["accept_room_m"] == pytest.approx(room)


def test_plan_with_sensing_chooses_a_viewpoint_that_satisfies_every_constraint():
    plan = plan_viewpoint(
        ENV, GOAL, (1.0, 4.0, 0.0), robot_radius=0.23, position_uncertainty=0.1, sensing=SENSING
    )
    assert plan.reachable and plan.sensing_satisfied
    vx, vy, _ = plan.viewpoint
    near, far = plan.recognition_range
    core = np.asarray(GOAL.buffer(-0.17).exterior.coords)
    assert np.hypot(*(core - (vx, vy)).T).max() <= far
    assert GOAL.distance(Point(vx, vy)) >= near - 0.2
    alpha = recognition_range(SENSING, GOAL)[2]["alpha_rad"]
    widest = float(np.abs(TARGET.plane_points()[:, 0]).max())
    assert _worst_angle(np.array([vx, vy]), GOAL, max(widest, 0.17)) <= alpha
    names = [c["name"] for c in plan.constraints]
    assert names == [
        "complete visibility",
        "field of view",
        "near enough to recognize",
        "far enough to frame",
        "shrunk by the position uncertainty",
        "the robot fits, clear by the uncertainty",
        "reachable from the start",
    ]
    areas = [c["area_m2"] for c in plan.constraints]
    assert all(a >= b - 1e-9 for a, b in itertools.pairwise(areas))
    # Without sensing, the paper's rule picks a viewpoint farther away.
    paper = plan_viewpoint(ENV, GOAL, (1.0, 4.0, 0.0), robot_radius=0.23, position_uncertainty=0.1)
    assert paper.distance_to_goal > plan.distance_to_goal
    assert paper.sensing_satisfied is None


def test_no_viewpoint_recognizes_then_required_fails_with_a_reason_and_fallback_plans():
    tiny = CAM.with_size(40, 30)  # far too coarse: no distance is both near and far enough
    sm = SensingModel(tiny, TargetModel.cylinder(0.17, 0.56, tiny))
    plan = plan_viewpoint(
        ENV, GOAL, (1.0, 4.0, 0.0), robot_radius=0.23, position_uncertainty=0.1, sensing=sm
    )
    assert not plan.reachable and plan.failure == "region-empty"
    assert "sensing constraints" in plan.reason
    fb = plan_viewpoint(
        ENV,
        GOAL,
        (1.0, 4.0, 0.0),
        robot_radius=0.23,
        position_uncertainty=0.1,
        sensing=sm,
        sensing_rule="fallback",
    )
    assert fb.reachable and fb.sensing_satisfied is False
    with pytest.raises(PlanningError, match="sensing_rule"):
        plan_viewpoint(
            ENV,
            GOAL,
            (1.0, 4.0, 0.0),
            robot_radius=0.23,
            position_uncertainty=0.1,
            sensing=sm,
            sensing_rule="maybe",
        )


def test_viewpoint_keeps_the_wheels_clear_by_the_uncertainty():
    plan = plan_viewpoint(
        ENV, GOAL, (1.0, 4.0, 0.0), robot_radius=0.23, position_uncertainty=0.1, sensing=SENSING
    )
    vx, vy, _ = plan.viewpoint
    walls = ENV.boundary.exterior
    d = min(walls.distance(Point(vx, vy)), *(o.distance(Point(vx, vy)) for o in ENV.obstacles))
    assert d >= 0.23 + 0.1 - 1e-6

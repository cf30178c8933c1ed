"""The scenario runner: the whole surveillance experiment of the paper's section 6, headless.

:func:`run_scenario` takes a :class:`visplan.scenario.Scenario` and

1. calibrates LILY's edge model (paper 6.4): in a separate, empty world, LILY stands
   ``model_distance`` (4 m) in front of TOMMY's camera on open floor; the Canny edges of that
   frame, masked by the difference from the same view without her, are the model
   (:func:`calibrate_model`, deterministic and cached);
2. plans TOMMY's viewing pose from its start (:func:`visplan.plan_viewpoint`: complete
   visibility of the goal, shrunk, nearest one-step candidate or an OMPL path; paper 6.1-6.3);
3. builds the world, drives TOMMY there and aims it at the goal
   (:func:`sim.tommy.execute_plan`); LILY appears in her corridor at her start time and runs
   her script (:mod:`sim.lily`); people walk their paths (:mod:`sim.people`);
4. watches (paper 6.4): every frame period a frame is grabbed, cropped to where LILY is
   expected (the goal region at floor and at LILY's height, projected with the camera model
   from TOMMY's *odometry* pose, grown by half the scaled model and a margin), its Canny edges
   are matched against the model scaled to the planned distance, until a match;
5. turns to centre LILY (:func:`visplan.bearing_of`) and makes a guarded move to her; LILY,
   bumped, backs off, turns 180 degrees and leaves.

The behaviours use only sensors (camera, odometry, bumper) and the map. The ground truth is
read only by the recorders here, for the report: where LILY really was at each frame, whether
a match was *false* (LILY, by ground truth, not in the doorway: her base does not reach the
goal region), where the camera really projects her, the robots' true tracks.

Every run writes ``report.json`` (:class:`RunReport`), ``map.png`` and frames around the
detection to its output folder, also when it fails (``unreachable``, ``error`` with the reason);
simulated-time and wall-time limits stop a run that would not end.
"""

from __future__ import annotations

import json
import math
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Point

from sim.lily import LilyScript, lily_script
from sim.motion import Behaviour, FollowPath, GuardedMove, Rotate, RotateTo, Sequence, Status
from sim.people import PersonPath, stop_in_door, through_door, walk
from sim.robots import LILY, TOMMY, Robot, RobotSpec
from sim.sensors import CameraSpec, OdometryNoise
from sim.tommy import TrackRecorder, collision_radius, execute_plan
from sim.world import World, door_normal
from visplan.errors import PlanningError, SceneError
from visplan.geometry import wrap_angle
from visplan.motion import DiscChecker, path_length, plan_motion
from visplan.placement import ViewingPlan, plan_viewpoint
from visplan.scenario import Scenario
from visplan.scene import Scene, scene_from_dict
from visplan.vision import (
    Detection,
    EdgeModel,
    bearing_of,
    build_model,
    expected_box,
    foreground_mask,
    locate,
    scale_model,
)

__all__ = [
    "RunReport",
    "StopOnBump",
    "WatchDoorway",
    "calibrate_model",
    "camera_spec",
    "lily_reference_height",
    "run_scenario",
]

Pose = tuple[float, float, float]

#: The distance [m] LILY starts beyond the door when the scenario does not say.
DEFAULT_LILY_DEPTH = 1.0

#: How far short of LILY [m] TOMMY's approach path ends before the last guarded move.
STAND_OFF = 0.8

#: Extra clearance [m] tried, in order, when planning TOMMY's approach to LILY: the path is
#: followed on odometry and strays by a few centimetres, so some room is left when there is some.
APPROACH_PADDING = (0.05, 0.0)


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


# -- behaviours (sensors and map only) ---------------------------------------------------------


class WatchDoorway(Behaviour):
    """TOMMY's vision loop (paper 6.4): grab, crop, Canny, match, until a match.

    Parameters
    ----------
    robot : Robot
        TOMMY (with a camera).
    model : EdgeModel
        LILY's model already scaled to the planned distance.
    corners : sequence of (x, y, z)
        The goal region's corners at the floor and at LILY's height [m] (from the map).
    period : float
        Simulated time between frames [s].
    fraction, threshold : float
        Matcher settings (:func:`visplan.find_matches`).
    margin : float
        Extra pixels around the crop [px].
    on_frame : callable, optional
        ``on_frame(now, frame, box, detections)`` after each frame (the runner's recorder).

    Attributes
    ----------
    detection : Detection or None
        The first detection (frame coordinates).
    frames : int
    """

    name = "watch"

    def __init__(
        self,
        robot: Robot,
        model: EdgeModel,
        corners: list[tuple[float, float, float]],
        *,
        period: float,
        fraction: float,
        threshold: float,
        margin: float,
        on_frame: Callable[[float, np.ndarray, tuple[float, ...], list[Detection]], None]
        | None = None,
    ) -> None:
        super().__init__(robot)
        self.model = model
        self.corners = corners
        self.period = float(period)
        self.fraction = float(fraction)
        self.threshold = float(threshold)
        self.margin = float(margin)
        self.on_frame = on_frame
        self.detection: Detection | None = None
        self.frames = 0
        self._next = 0.0

    def on_start(self, now: float) -> None:
        assert self.robot is not None
        self.robot.stop()
        self.robot.log("watching", period=self.period, model_points=self.model.n_points)
        self._next = now

    def on_tick(self, now: float) -> Status:
        if now < self._next - 1e-9:
            return Status.RUNNING
        self._next += self.period
        robot = self.robot
        assert robot is not None and robot.camera is not None
        camera = robot.camera
        frame = camera.capture()
        self.frames += 1
        believed = robot.odometry.pose
        pixels = [camera.project(c, believed) for c in self.corners]
        box = expected_box(pixels, margin=0.5 * max(self.model.size) + self.margin)
        h, w = frame.shape[:2]
        visible = box[0] < w and box[2] > 0 and box[1] < h and box[3] > 0
        dets = (
            locate(
                frame, self.model, expected=box, fraction=self.fraction, threshold=self.threshold
            )
            if visible
            else []
        )
        if self.on_frame is not None:
            self.on_frame(now, frame, box, dets)
        if dets:
            self.detection = dets[0]
            u, v = dets[0].centre
            robot.log("match", u=round(u, 2), v=round(v, 2), frames=self.frames)
            return Status.SUCCEEDED
        return Status.RUNNING


class StopOnBump(Behaviour):
    """Run ``inner`` and fail as soon as the robot's bumper is pressed (TOMMY's drives)."""

    name = "stop-on-bump"

    def __init__(self, robot: Robot, inner: Behaviour) -> None:
        super().__init__(robot)
        self.inner = inner
        self._presses = 0

    def on_start(self, now: float) -> None:
        assert self.robot is not None
        self._presses = self.robot.bumper.presses

    def on_tick(self, now: float) -> Status:
        assert self.robot is not None
        bumper = self.robot.bumper
        if bumper.presses > self._presses:
            self.inner.halt()
            self.reason = f"bumped {bumper.last_contact}"
            return Status.FAILED
        status = self.inner.tick(now)
        if status is not Status.RUNNING:
            self.reason = self.inner.reason
        return status

    def halt(self) -> None:
        self.inner.halt()
        super().halt()


class _Director(Behaviour):
    """The scenario's stage hand (not a robot's behaviour): LILY appears at her start time."""

    name = "director"

    def __init__(self, at: float, start: Callable[[], None]) -> None:
        super().__init__(None)
        self.at = at
        self._start = start

    def on_tick(self, now: float) -> Status:
        if now >= self.at - 1e-9:
            self._start()
            return Status.SUCCEEDED
        return Status.RUNNING


class _WallTimeError(Exception):
    pass


class _WallGuard(Behaviour):
    """Stops the run when the wall clock passes its limit (raises out of the world's step)."""

    name = "wall-guard"

    def __init__(self, deadline: float, limit: float) -> None:
        super().__init__(None)
        self.deadline = deadline
        self.limit = limit

    def on_tick(self, now: float) -> Status:
        if time.perf_counter() > self.deadline:
            raise _WallTimeError(f"wall-time limit of {self.limit:g} s exceeded")
        return Status.RUNNING


# -- the report --------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunReport:
    """What a run did (DESIGN.md, the run report); :meth:`to_dict` is ``report.json``.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    seed : int
    outcome : str
        ``detected``, ``not_detected``, ``unreachable`` or ``error``.
    reason : str
        Why a run failed (empty when it detected LILY).
    expectation : dict
        ``met`` (bool) and ``failures`` (list of str): the scenario's ``expect:`` checked.
    placement : dict or None
        ``x``, ``y``, ``theta``, ``distance_to_goal`` [m, m, rad, m].
    motion : dict
        ``planner``, ``path`` (``[x, y, theta]`` lists), ``length`` [m], ``execution``.
    detection : dict
        ``time``, ``latency`` (detection time minus LILY's arrival in the doorway),
        ``recognition_s`` (detection time minus the later of arrival and the start of
        watching), ``false_matches``, ``frames``, ``pixel``, ``box``, ``bearing``.
    events : list of dict
        The timeline ``{t, robot, kind, ...}``.
    timing : dict
        ``wall_s``, ``sim_s``, ``real_time_factor`` and stage times [s].
    truth : dict
        Ground truth for checks: LILY's and TOMMY's true poses at the detection and the end,
        where the camera projects LILY at the detection, her arrival time, the tracks.
    files : dict
        Names of the files written beside the report.
    """

    scenario: str
    seed: int
    outcome: str
    reason: str
    expectation: dict[str, Any]
    placement: dict[str, Any] | None
    motion: dict[str, Any]
    detection: dict[str, Any]
    events: list[dict[str, Any]]
    timing: dict[str, Any]
    truth: dict[str, Any] = field(default_factory=dict)
    files: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready values."""
        return _plain(asdict(self))


def _plain(value: Any) -> Any:
    """Numpy scalars and tuples to plain Python; non-finite floats to None (valid JSON)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def _r(x: float, nd: int = 4) -> float:
    return round(float(x), nd)


# -- the run -----------------------------------------------------------------------------------


def _lily_start(scenario: Scenario) -> Pose:
    assert scenario.lily is not None
    if scenario.lily.start is not None:
        return scenario.lily.start
    scene = scenario.scene
    door = _nearest_door(scenario)
    n = door_normal(scene, door)
    mx, my = door.midpoint
    return (
        mx + DEFAULT_LILY_DEPTH * n[0],
        my + DEFAULT_LILY_DEPTH * n[1],
        math.atan2(-n[1], -n[0]),
    )


def _nearest_door(scenario: Scenario) -> Any:
    scene = scenario.scene
    goal = scene.region(scenario.goal).centroid
    return min(scene.doors, key=lambda d: math.dist(d.midpoint, (goal.x, goal.y)))


def _inward_heading(scenario: Scenario) -> float:
    """The heading [rad] of a robot coming in through the door nearest the goal (the map's)."""
    scene = scenario.scene
    if not scene.doors:
        lily = scenario.lily
        return lily.start[2] if lily is not None and lily.start is not None else 0.0
    n = door_normal(scene, _nearest_door(scenario))
    return math.atan2(-n[1], -n[0])


def _person_path(scene: Scene, p: Any) -> PersonPath:
    if p.kind == "through-door":
        return through_door(
            scene,
            p.door,
            inside=p.inside,
            outside=p.outside,
            pause=p.pause,
            speed=p.speed,
            start_delay=p.start_time,
        )
    if p.kind == "stop-in-door":
        return stop_in_door(
            scene,
            p.door,
            wait=p.wait,
            depth=p.depth,
            outside=p.outside,
            speed=p.speed,
            start_delay=p.start_time,
        )
    return walk(p.path, speed=p.speed, start_delay=p.start_time)


class _Run:
    """The mutable state of one run (the report is built from it)."""

    def __init__(self, scenario: Scenario, out_dir: Path, seed: int) -> None:
        self.scenario = scenario
        self.out = out_dir
        self.seed = seed
        self.wall0 = time.perf_counter()
        self.outcome = "error"
        self.reason = ""
        self.detail = ""
        self.plan: ViewingPlan | None = None
        self.world: World | None = None
        self.tommy: Robot | None = None
        self.lily: Robot | None = None
        self.script: LilyScript | None = None
        self.tracks: dict[str, TrackRecorder] = {}
        self.execution: dict[str, Any] = {}
        self.detection: dict[str, Any] = {
            "time": None,
            "latency": None,
            "recognition_s": None,
            "lily_arrival": None,
            "false_matches": 0,
        }
        self.truth: dict[str, Any] = {}
        self.timing: dict[str, Any] = {}
        self.recent: deque[tuple[float, np.ndarray, tuple[float, ...], list[Detection]]] = deque(
            maxlen=3
        )
        self.saved_frames: list[str] = []
        self.frames_seen = 0
        self.vision_s = 0.0
        self.watch_start: float | None = None
        self.region = scenario.scene.region(scenario.goal)

    # -- ground truth, for the report only --

    def lily_in_goal(self) -> bool:
        """LILY's base reaches the goal region (ground truth)."""
        if self.lily is None:
            return False
        x, y, _ = self.lily.true_pose()
        return bool(self.region.distance(Point(x, y)) <= self.lily.spec.radius)

    def lily_arrival(self) -> float | None:
        """First recorded time LILY's centre was inside the goal region (ground truth)."""
        rec = self.tracks.get("lily")
        if rec is None:
            return None
        for t, x, y, _ in rec.poses:
            if self.region.contains(Point(x, y)):
                return float(t)
        return None

    def on_frame(
        self, now: float, frame: np.ndarray, box: tuple[float, ...], dets: list[Detection]
    ) -> None:
        self.frames_seen += 1
        self.recent.append((now, frame, box, dets))
        if dets:
            assert self.tommy is not None and self.tommy.camera is not None
            in_goal = self.lily_in_goal()
            if not in_goal:
                self.detection["false_matches"] += 1
            truth: dict[str, Any] = {"lily_in_goal": in_goal, "lily_pose": None}
            if self.lily is not None:
                lp = self.lily.true_pose()
                truth["lily_pose"] = [_r(v) for v in lp]
                u, v = self.tommy.camera.project((lp[0], lp[1], lily_reference_height()))
                truth["lily_pixel"] = [_r(u, 2), _r(v, 2)]
            truth["tommy_pose"] = [_r(v) for v in self.tommy.true_pose()]
            truth["tommy_odometry"] = [_r(v) for v in self.tommy.odometry.pose]
            self.truth["at_detection"] = truth

    # -- stages --

    def remaining_sim(self) -> float:
        assert self.world is not None
        return max(0.0, self.scenario.limits.sim_s - self.world.time)

    def run_step(self, behaviour: Behaviour, timeout: float) -> Status:
        assert self.world is not None
        t = min(timeout, self.remaining_sim())
        if t <= 0:
            raise _SimTimeError(behaviour.name)
        r = self.world.run(behaviour, timeout_s=t)
        if r.status is Status.TIMEOUT and self.remaining_sim() <= 1e-9:
            raise _SimTimeError(behaviour.name)
        return r.status

    def execute(self) -> None:
        sc = self.scenario
        t0 = time.perf_counter()
        cam = camera_spec(sc)
        model = calibrate_model(cam, sc.vision.model_distance)
        self.timing["calibration_s"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        spec = TOMMY.with_camera(cam)
        radius = max(sc.planner.robot_radius, collision_radius(spec))
        self.plan = plan = plan_viewpoint(
            sc.scene.environment,
            self.region,
            sc.tommy_start,
            robot_radius=radius,
            position_uncertainty=sc.noise.position_uncertainty,
            spacing=sc.planner.spacing,
            seed=self.seed,
            time_limit=sc.planner.time_limit,
            use_ompl=sc.planner.use_ompl,
        )
        self.timing["plan_s"] = time.perf_counter() - t1
        if not plan.reachable:
            self.outcome, self.reason = "unreachable", f"{plan.failure}: {plan.reason}"
            return
        world = self.world = World(sc.scene, seed=self.seed)
        world.spawn(_WallGuard(self.wall0 + sc.limits.wall_s, sc.limits.wall_s))
        noise = OdometryNoise(
            slip=sc.noise.odometry_slip, wheel_radius_error=sc.noise.wheel_radius_error
        )
        tommy = self.tommy = world.add_robot(spec, sc.tommy_start, noise=noise)
        self.tracks["tommy"] = world.spawn(TrackRecorder(tommy, 0.1))  # type: ignore[assignment]
        for person in sc.people:
            world.add_person(_person_path(sc.scene, person), name=person.name)
        if sc.lily is not None:
            world.spawn(_Director(sc.lily.start_time, self._lily_arrives))
        tommy.log("planned", planner=plan.planner, length=_r(plan.path_length))
        ex = execute_plan(
            world,
            tommy,
            plan,
            timeout_s=min(
                self.remaining_sim(), 30.0 + 10.0 * len(plan.path) + 6.0 * plan.path_length
            ),
        )
        self.execution = {
            "status": ex.status,
            "reason": ex.reason,
            "final_pose": [_r(v) for v in ex.final_pose],
            "odometry_pose": [_r(v) for v in ex.odometry_pose],
            "position_error": None if ex.position_error is None else _r(ex.position_error),
            "heading_error": None if ex.heading_error is None else _r(ex.heading_error),
            "bumps": ex.bumps,
            "sim_s": _r(ex.sim_time_s),
        }
        if not ex.arrived and ex.status == "timeout" and self.remaining_sim() <= 1e-9:
            raise _SimTimeError("the drive to the viewpoint")
        if not ex.arrived:
            self.outcome, self.reason = "error", f"TOMMY did not reach the viewpoint: {ex.reason}"
            return
        tommy.log("arrived", position_error=_r(ex.position_error or 0.0))
        # Watch (paper 6.4).
        assert plan.distance_to_goal is not None
        cam_distance = max(0.3, plan.distance_to_goal - cam.forward)
        scaled = scale_model(model, cam_distance)
        # The goal region at the floor and at LILY's height (her size is part of her model).
        corners = [
            (x, y, h) for x, y in list(self.region.exterior.coords)[:-1] for h in (0.0, LILY.height)
        ]
        watch = WatchDoorway(
            tommy,
            scaled,
            corners,
            period=sc.vision.frame_period,
            fraction=sc.vision.fraction,
            threshold=sc.vision.threshold,
            margin=sc.vision.crop_margin,
            on_frame=self.on_frame,
        )
        self.watch_start = world.time
        self.detection["watch_start"] = _r(world.time)
        t2 = time.perf_counter()
        status = self.run_step(watch, sc.limits.watch_s)
        self.vision_s = time.perf_counter() - t2
        self.detection["frames"] = watch.frames
        self.detection["model"] = {
            "points": scaled.n_points,
            "size": list(scaled.size),
            "distance": _r(cam_distance),
        }
        if status is not Status.SUCCEEDED or watch.detection is None:
            self.outcome = "not_detected"
            self.reason = f"no match in {sc.limits.watch_s:g} s of watching ({watch.frames} frames)"
            tommy.log("not-detected", frames=watch.frames)
            self._save_frames(None, last=True)
            return
        det = watch.detection
        t_det = float(watch.finished_at if watch.finished_at is not None else world.time)
        self.detection.update(
            {
                "time": _r(t_det),
                "pixel": [_r(det.centre[0], 2), _r(det.centre[1], 2)],
                "box": list(det.box),
                "fraction": _r(det.best.fraction),
                "hausdorff_px": _r(det.best.distance),
            }
        )
        self.outcome = "detected"
        self._save_frames(det)
        # Centre LILY, then the guarded move (paper 6.4).
        turn = bearing_of(
            det.centre[0], cam.width, cam.hfov, offset=cam.forward, distance=cam_distance
        )
        self.detection["bearing"] = _r(turn)
        tommy.log("centring", bearing=_r(turn))
        self.run_step(Rotate(tommy, turn), 20.0)
        assert tommy.camera is not None
        centred = tommy.camera.capture()
        self._save_image("frame-centred.png", centred, None, None)
        self._approach(tommy, cam.forward + cam_distance, radius)
        if self.script is not None and self.script.status is Status.RUNNING:
            script = self.script
            world.run_until(
                lambda: script.status is not Status.RUNNING, min(60.0, self.remaining_sim())
            )

    def _approach(self, tommy: Robot, distance: float, radius: float) -> None:
        """Go to LILY where the camera saw her and bump her (paper 6.4: a guarded move).

        Where she is, is estimated from TOMMY's odometry pose, now turned to face her, and the
        planned distance; which way she faces, from the map (she came in through the door
        nearest the goal). Her bumper is on her body, and her wheels stand out of it at her
        sides, so TOMMY must meet her from the front: when the straight line to her arrives
        within 45 degrees of her front and is free for TOMMY's disc on the map, the guarded move
        goes straight (the paper's case); otherwise TOMMY first drives (one straight move, or
        an OMPL path) to a free point in front of her, turns to face her, and then makes the
        guarded move.
        """
        sc = self.scenario
        env = sc.scene.environment
        x, y, th = tommy.odometry.pose
        ex, ey = x + distance * math.cos(th), y + distance * math.sin(th)
        front = _inward_heading(sc)
        contact = radius + LILY.footprint_radius
        off_front = abs(wrap_angle(math.atan2(y - ey, x - ex) - front))
        stop = (ex - STAND_OFF * math.cos(th), ey - STAND_OFF * math.sin(th))
        reach = distance - contact
        if off_front > math.radians(45.0) or not DiscChecker(env, radius).segment_free(
            (x, y), stop
        ):
            pts = self._approach_path(tommy, (x, y), (ex, ey), front, radius)
            if pts is not None:
                tommy.log("approach-path", length=_r(path_length(pts)), waypoints=len(pts))
                first = math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0])
                end = pts[-1]
                face = math.atan2(ey - end[1], ex - end[0])
                drive = StopOnBump(
                    tommy,
                    Sequence(
                        RotateTo(tommy, first),
                        FollowPath(tommy, pts[1:], speed=0.3, tolerance=0.01),
                        RotateTo(tommy, face),
                        robot=tommy,
                    ),
                )
                status = self.run_step(drive, 30.0 + 6.0 * path_length(pts))
                if status is not Status.SUCCEEDED:
                    tommy.log("approach-failed", reason=drive.reason)
                    return
                reach = math.dist(end, (ex, ey)) - contact
        tommy.log("guarded-move", max_distance=_r(reach + 0.6))
        move = GuardedMove(tommy, max(reach, 0.0) + 0.6, speed=0.3)
        self.run_step(move, 60.0)
        tommy.log("guarded-move-ended", reason=move.reason, by=tommy.bumper.last_contact)

    def _approach_path(
        self,
        tommy: Robot,
        start: tuple[float, float],
        lily: tuple[float, float],
        front: float,
        radius: float,
    ) -> list[tuple[float, float]] | None:
        """A collision-free polyline from ``start`` to a point in front of LILY, or None.

        Planned for a disc :data:`APPROACH_PADDING` larger than TOMMY first (path tracking on
        odometry strays a little), then for TOMMY's own radius. One straight move when there
        is one, otherwise OMPL (:func:`visplan.motion.plan_motion`).
        """
        env = self.scenario.scene.environment
        ex, ey = lily
        reason = "no free point in front of LILY"
        tight = DiscChecker(env, radius)
        for pad in APPROACH_PADDING:
            r = radius + pad
            check = DiscChecker(env, r)
            origin = start
            if not check.disc_free(*start):
                # TOMMY stands closer than r to something: step clear first, on its own disc.
                near = [
                    (start[0] + d * math.cos(a), start[1] + d * math.sin(a))
                    for d in (0.05, 0.1, 0.15, 0.2, 0.3)
                    for a in np.linspace(-math.pi, math.pi, 16, endpoint=False)
                ]
                clear = [q for q in near if check.disc_free(*q) and tight.segment_free(start, q)]
                if not clear:
                    continue
                origin = clear[0]
            head = [start] if origin != start else []
            goals = [
                (ex + d * math.cos(front + a), ey + d * math.sin(front + a))
                for d in (STAND_OFF, 0.7, 0.6, r + LILY.footprint_radius + 0.08)
                for a in np.radians([0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0])
            ]
            goals = [g for g in goals if check.disc_free(*g)]
            if not goals:
                continue
            direct = next((g for g in goals if check.segment_free(origin, g)), None)
            if direct is not None:
                return [*head, origin, direct]
            motion = plan_motion(
                env,
                origin,
                goals,
                robot_radius=r,
                seed=self.seed,
                # A padded disc may find no way through a narrow gap: do not wait long for it.
                time_limit=self.scenario.planner.time_limit if pad == 0 else 1.0,
                checker=check,
            )
            if motion.found:
                return [*head, *((float(a), float(b)) for a, b in motion.points)]
            reason = motion.reason
        tommy.log("approach-path", found=False, reason=reason)
        return None

    def _lily_arrives(self) -> None:
        sc = self.scenario
        assert self.world is not None and sc.lily is not None
        lily = self.lily = self.world.add_robot(LILY, _lily_start(sc))
        self.tracks["lily"] = self.world.spawn(TrackRecorder(lily, 0.05))  # type: ignore[assignment]
        settings = sc.lily
        if settings.enter is None:
            script = lily_script(
                sc.scene,
                lily,
                region=sc.goal,
                back_distance=settings.back,
                leave_distance=settings.leave,
                speed=settings.speed,
            )
        else:
            script = LilyScript(
                lily,
                settings.enter,
                back_distance=settings.back,
                leave_distance=settings.leave,
                speed=settings.speed,
            )
        self.script = script
        self.world.spawn(script)

    # -- files --

    def _save_image(
        self,
        name: str,
        frame: np.ndarray,
        box: tuple[float, ...] | None,
        det: Detection | None,
    ) -> None:
        import cv2

        img = cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)
        if box is not None:
            x0, y0, x1, y1 = (round(c) for c in box)
            cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), (0, 200, 255), 1)
        if det is not None:
            x0, y0, x1, y1 = det.box
            cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), (0, 220, 0), 1)
            u, v = det.centre
            cv2.drawMarker(img, (int(u), int(v)), (0, 0, 255), cv2.MARKER_CROSS, 6, 1)
        cv2.imwrite(str(self.out / name), img)
        self.saved_frames.append(name)

    def _save_frames(self, det: Detection | None, *, last: bool = False) -> None:
        frames = list(self.recent)
        if not frames:
            return
        if last:
            _t, frame, box, _ = frames[-1]
            self._save_image("frame-last.png", frame, box, None)
            return
        for i, (_t, frame, box, _) in enumerate(frames[:-1]):
            self._save_image(f"frame-before-{len(frames) - 1 - i}.png", frame, box, None)
        _t, frame, box, _ = frames[-1]
        self._save_image("frame-detection.png", frame, box, det)
        self._save_image("frame-detection-raw.png", frame, None, None)
        self.detection["crop"] = [_r(c, 2) for c in box]


class _SimTimeError(Exception):
    def __init__(self, stage: str) -> None:
        super().__init__(f"simulated-time limit reached during {stage}")


def _check_expectation(scenario: Scenario, report: dict[str, Any]) -> list[str]:
    e = scenario.expect
    out = []
    if report["outcome"] != e.outcome:
        out.append(f"outcome {report['outcome']!r}, expected {e.outcome!r}")
    planner = report["motion"]["planner"]
    if e.planner is not None and planner != e.planner:
        out.append(f"planner {planner!r}, expected {e.planner!r}")
    fm = report["detection"].get("false_matches", 0)
    if e.false_matches is not None and fm > e.false_matches:
        out.append(f"{fm} false match(es), at most {e.false_matches} expected")
    rec = report["detection"].get("recognition_s")
    if e.within_s is not None and e.outcome == "detected" and report["outcome"] == "detected":
        if rec is None:
            out.append("LILY was never in the doorway before the detection")
        elif rec > e.within_s:
            out.append(
                f"detected {rec:.2f} s after LILY was in view, expected within {e.within_s:g} s"
            )
    if e.lily_leaves and not report["truth"].get("lily_left_room", False):
        out.append("LILY did not leave the room")
    return out


def run_scenario(scenario: Scenario, out_dir: str | Path, *, seed: int | None = None) -> RunReport:
    """Run a scenario in the simulator and write its report (paper section 6).

    Parameters
    ----------
    scenario : Scenario
        From :func:`visplan.scenario.load_scenario`.
    out_dir : str or Path
        Folder for ``report.json``, ``map.png`` and the frames (created if needed).
    seed : int, optional
        Overrides the scenario's seed (odometry noise, OMPL).

    Returns
    -------
    RunReport
        Also when the run fails: ``outcome`` is then ``unreachable`` or ``error`` (or
        ``not_detected``) and ``reason`` says why. No exception escapes for a failure inside
        the run; a bad argument raises SceneError.
    """
    if not isinstance(scenario, Scenario):
        raise SceneError(f"run_scenario: expected a Scenario, got {type(scenario).__name__}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise SceneError(f"run_scenario: seed must be an integer >= 0, got {seed!r}")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SceneError(f"run_scenario: cannot create {out}: {exc}") from None
    run = _Run(scenario, out, scenario.seed if seed is None else int(seed))
    try:
        run.execute()
    except (_WallTimeError, _SimTimeError) as exc:
        run.outcome, run.reason = "error", str(exc)
    except (PlanningError, SceneError) as exc:
        run.outcome, run.reason = "error", str(exc)
    except Exception as exc:  # a fault in a behaviour or the simulator: report it, no traceback
        run.outcome, run.reason = "error", f"{type(exc).__name__}: {exc}"
        run.detail = traceback.format_exc(limit=8)
    return _finish(run)


def _person_visits(run: _Run, person: Any, until: float) -> dict[str, Any]:
    """When a person stood in the goal region: ``[t0, t1]`` intervals [s] (ground truth)."""
    path = _person_path(run.scenario.scene, person)
    inside, start, spans = False, 0.0, []
    for t in np.arange(0.0, until + 0.05, 0.05):
        now = bool(run.region.contains(Point(*path.pose_at(float(t))[:2])))
        if now and not inside:
            start = float(t)
        elif inside and not now:
            spans.append([_r(start, 2), _r(float(t), 2)])
        inside = now
    if inside:
        spans.append([_r(start, 2), _r(until, 2)])
    return {"name": person.name, "kind": person.kind, "in_goal": spans}


def _finish(run: _Run) -> RunReport:
    sc = run.scenario
    world = run.world
    sim_s = world.time if world is not None else 0.0
    events: list[dict[str, Any]] = []
    truth = run.truth
    if world is not None:
        for e in world.events:
            if e.kind == "bumper":
                continue  # raw sensor edges; the behaviours' own events say what they meant
            events.append({"t": _r(e.t, 3), "robot": e.robot, "kind": e.kind, **_plain(e.data)})
        if run.tommy is not None:
            truth["tommy_final"] = [_r(v) for v in run.tommy.true_pose()]
        if run.lily is not None:
            lp = run.lily.true_pose()
            truth["lily_final"] = [_r(v) for v in lp]
            truth["lily_left_room"] = not sc.scene.environment.boundary.covers(Point(lp[0], lp[1]))
            truth["lily_script"] = run.script.status.value if run.script is not None else None
        arrival = run.lily_arrival()
        truth["lily_arrival"] = arrival
        t_det = run.detection.get("time")
        if t_det is not None and arrival is not None and run.watch_start is not None:
            run.detection["lily_arrival"] = _r(arrival)
            run.detection["latency"] = _r(t_det - arrival)
            run.detection["recognition_s"] = _r(t_det - max(arrival, run.watch_start))
        truth["people"] = [_person_visits(run, p, sim_s) for p in sc.people]
        truth["tracks"] = {
            name: [[_r(v, 3) for v in p] for p in rec.poses] for name, rec in run.tracks.items()
        }
        world.close()
    plan = run.plan
    placement = None
    motion: dict[str, Any] = {"planner": None, "path": [], "length": 0.0}
    if plan is not None:
        d = plan.to_dict()
        placement = d["placement"]
        motion = {**d["motion"], "failure": plan.failure}
    motion["execution"] = run.execution
    wall = time.perf_counter() - run.wall0
    run.timing.update(
        {
            "wall_s": wall,
            "sim_s": sim_s,
            "real_time_factor": sim_s / wall if wall > 0 else None,
            "vision_s": run.vision_s,
            "frames": run.frames_seen,
        }
    )
    partial: dict[str, Any] = {
        "outcome": run.outcome,
        "motion": motion,
        "detection": run.detection,
        "truth": truth,
    }
    failures = _check_expectation(sc, _plain(partial))
    files: dict[str, Any] = {"report": "report.json", "map": None, "frames": run.saved_frames}
    try:
        from visplan.drawing.run import run_figure

        tracks = truth.get("tracks", {})
        run_figure(
            sc.scene,
            plan,
            tommy_track=[(p[1], p[2]) for p in tracks.get("tommy", [])],
            lily_track=[(p[1], p[2]) for p in tracks.get("lily", [])],
            detection_pose=(truth.get("at_detection") or {}).get("tommy_pose"),
            title=f"{sc.name}: {run.outcome}" + (f" ({run.reason})" if run.reason else ""),
            path=str(run.out / "map.png"),
        )
        files["map"] = "map.png"
    except Exception as exc:  # a drawing failure must not lose the report
        files["map_error"] = f"{type(exc).__name__}: {exc}"
    report = RunReport(
        scenario=sc.name,
        seed=run.seed,
        outcome=run.outcome,
        reason=run.reason,
        expectation={"met": not failures, "failures": failures},
        placement=placement,
        motion=motion,
        detection=run.detection,
        events=events,
        timing=run.timing,
        truth=truth,
        files=files,
    )
    doc = report.to_dict()
    if run.detail:
        doc["error_detail"] = run.detail
    (run.out / "report.json").write_text(json.dumps(doc, indent=1))
    return report

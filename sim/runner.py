"""The scenario runner: the whole surveillance experiment of the paper's section 6, headless.

:func:`run_scenario` runs one scenario with one seed, in the paper's order:

1. **the conditions** (:func:`visplan.conditions.draw_conditions`): what the seed draws within the
   scenario's ranges (TOMMY's start, LILY's start time, speed and stop point, people's timing and
   outfits, the camera's noise, the light);
2. **LILY's model** (paper 6.4, :mod:`sim.calibration`): one picture of her 4 m away, in a world
   of its own;
3. **the viewpoint** (paper 6.1-6.3, :func:`visplan.plan_viewpoint`): complete visibility of the
   goal, the field-of-view and recognition-range constraints of the camera and of LILY's model
   (:mod:`visplan.sensing`), the shrink for the position uncertainty, the nearest one-step
   candidate or an OMPL path;
4. **the lab** (:class:`sim.world.World`, :mod:`sim.stage`): walls, doors, furniture, people,
   decoys, and LILY arriving at her start time;
5. **the drive** (:class:`sim.drive.DriveTo`): TOMMY follows the plan on odometry; a bump stops,
   backs off and replans;
6. **the watch** (paper 6.4, :mod:`sim.watch`): frames every period until LILY is recognized in
   the goal;
7. **the bump** (paper 6.4, :mod:`sim.approach`): TOMMY turns to her and makes a guarded move;
   LILY, bumped, backs off, turns and leaves.

The behaviours perceive only through odometry, bumper, camera and the map: every robot's
ground truth is locked (:meth:`sim.robots.Robot.lock_ground_truth`), and only the recorders
of :mod:`sim.run_record` and :mod:`sim.report` open it, for the report. Every run writes
``report.json`` (:class:`sim.report.RunReport`), ``map.png`` and frames around the detection,
also when it fails (``unreachable``, ``error`` with the reason, ``interrupted`` by a signal);
simulated-time limits end a run that would not, and a wall-clock safety cap stops a broken one.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sim.approach import ApproachLily, ApproachSettings
from sim.behaviour import Behaviour, Status
from sim.calibration import calibrate_model, camera_spec, lily_reference_height, target_model
from sim.drive import DriveSettings, DriveTo, drive_timeout
from sim.film import FilmRecorder
from sim.guards import SimTimeError, StopOnBump, WallGuard, WallTimeError
from sim.motion import Rotate
from sim.report import FrameKeeper, RunReport, plain, rounded
from sim.robots import LILY, TOMMY, Robot
from sim.run_record import RunRecord
from sim.sensors import OdometryNoise
from sim.stage import LilyArrives, PeopleTracks, stage
from sim.tommy import TrackRecorder, collision_radius
from sim.watch import Sighted, WatchDoorway, WatchGoal
from sim.world import World
from visplan.conditions import RunConditions, door_normal, draw_conditions, nearest_door
from visplan.errors import PlanningError, SceneError, VisionError
from visplan.geometry import wrap_angle
from visplan.placement import ViewingPlan, plan_viewpoint
from visplan.scenario import Scenario
from visplan.sensing import SensingModel
from visplan.vision import bearing_of, scale_model

__all__ = [
    "RunReport",
    "StopOnBump",
    "WatchDoorway",
    "WatchGoal",
    "calibrate_model",
    "camera_spec",
    "lily_reference_height",
    "run_scenario",
]

#: Called with the name of each stage as it starts (``visplan run``'s progress line).
Progress = Callable[[str], None]


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path,
    *,
    seed: int | None = None,
    progress: Progress | None = None,
    until: str = "end",
    video: bool = False,
) -> RunReport:
    """Run a scenario in the simulator and write its report (paper section 6).

    Parameters
    ----------
    scenario : Scenario
        From :func:`visplan.scenario.load_scenario`.
    out_dir : str or Path
        Folder for ``report.json``, ``map.png`` and the frames (created if needed).
    seed : int, optional
        Overrides the scenario's seed (the drawn conditions, odometry noise, OMPL).
    progress : callable, optional
        Called with each stage's name as it starts.
    until : str
        ``"end"``: the whole experiment; ``"detection"``: stop once the watch ends (for
        recognition trials: the approach and LILY's exit are not run).
    video : bool
        Also film the run (TOMMY's camera beside the map, every 0.5 s of simulated time) into
        ``run.gif`` (:mod:`sim.film`).

    Returns
    -------
    RunReport
        Also when the run fails: ``outcome`` is then ``unreachable``, ``error`` or
        ``not_detected`` and ``reason`` says why. No exception escapes for a failure inside
        the run; a bad argument raises SceneError. A ``KeyboardInterrupt`` (SIGINT, or SIGTERM
        turned into one by the caller) writes the report with outcome ``interrupted`` and is
        raised again.
    """
    if not isinstance(scenario, Scenario):
        raise SceneError(f"run_scenario: expected a Scenario, got {type(scenario).__name__}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise SceneError(f"run_scenario: seed must be an integer >= 0, got {seed!r}")
    if until not in ("end", "detection"):
        raise SceneError(f"run_scenario: until must be 'end' or 'detection', got {until!r}")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SceneError(f"run_scenario: cannot create {out}: {exc}") from None
    run = _Run(scenario, out, scenario.seed if seed is None else int(seed), progress)
    run.until = until
    run.video = bool(video)
    interrupted: BaseException | None = None
    try:
        run.execute()
    except (WallTimeError, SimTimeError, PlanningError, SceneError, VisionError) as exc:
        run.outcome, run.reason = "error", str(exc)
    except KeyboardInterrupt as exc:
        run.outcome = "interrupted"
        run.reason = f"interrupted ({type(exc).__name__}{': ' + str(exc) if str(exc) else ''})"
        interrupted = exc
    except Exception as exc:  # a fault in a behaviour or the simulator: report it, no traceback
        run.outcome, run.reason = "error", f"{type(exc).__name__}: {exc}"
        run.detail = traceback.format_exc(limit=8)
    report = run.finish()
    if interrupted is not None:
        raise interrupted
    return report


class _Run(RunRecord):
    """The mutable state of one run (the report is built from it)."""

    def __init__(self, scenario: Scenario, out: Path, seed: int, progress: Progress | None):
        self.scenario = scenario
        self.out = out
        self.seed = seed
        self.progress = progress
        self.until = "end"
        self.video = False
        self.film: FilmRecorder | None = None
        self.stage_name = "starting"
        self.last_crop: tuple[float, ...] | None = None
        self.last_box: tuple[int, int, int, int] | None = None
        self.estimate: tuple[float, float] | None = None
        self.wall0 = time.perf_counter()
        self.cpu0 = time.process_time()
        self.guard = WallGuard(scenario.limits.wall_s)
        self.outcome = "error"
        self.reason = ""
        self.detail = ""
        self.warnings: list[str] = []
        self.conditions: RunConditions | None = None
        self.plan: ViewingPlan | None = None
        self.world: World | None = None
        self.tommy: Robot | None = None
        self.director: LilyArrives | None = None
        self.people_tracks: PeopleTracks | None = None
        self.tracks: dict[str, TrackRecorder] = {}
        self.execution: dict[str, Any] = {}
        self.drives: list[dict[str, Any]] = []
        self.detection: dict[str, Any] = {
            "time": None,
            "latency": None,
            "false_matches": 0,
            "rule": scenario.vision.rule,
        }
        self.truth: dict[str, Any] = {}
        self.timing: dict[str, Any] = {}
        self.frames = FrameKeeper(out)
        self.frames_seen = 0
        self.vision_s = 0.0
        self.watch_start: float | None = None
        self.rejected: list[dict[str, Any]] = []
        self.unconfirmed_outside = 0
        self.region = scenario.scene.region(scenario.goal)
        self.camera = camera_spec(scenario)
        self.spec = TOMMY.with_camera(self.camera)
        self.radius = max(scenario.planner.robot_radius, collision_radius(self.spec))

    def stage_started(self, name: str) -> None:
        self.stage_name = name
        if self.progress is not None:
            self.progress(name)

    # -- the experiment, in the paper's order -------------------------------------------------

    def execute(self) -> None:
        sc = self.scenario
        self.conditions = draw_conditions(sc, self.seed, robot_radius=self.radius)
        self.stage_started("calibrating")
        t0 = time.perf_counter()
        target = target_model(self.camera, sc.vision.model_distance)
        self.timing["calibration_s"] = time.perf_counter() - t0
        self.stage_started("planning")
        t1 = time.perf_counter()
        self.plan = plan = self._plan(target)
        self.timing["plan_s"] = time.perf_counter() - t1
        if not plan.reachable:
            self.outcome, self.reason = "unreachable", f"{plan.failure}: {plan.reason}"
            return
        if plan.sensing_satisfied is False:
            self.warnings.append(
                "no viewpoint satisfies the sensing constraints; planned by the paper's rule"
            )
        self.stage_started("driving")
        world = self._build_world()
        tommy = self.tommy
        assert tommy is not None
        if not self._drive_to_viewpoint(world, tommy, plan):
            return
        self.stage_started("watching")
        sighted = self._watch(world, tommy, plan, target)
        if sighted is None:
            return
        self.outcome = "detected"
        if self.until == "detection":
            return
        self.stage_started("approaching")
        self._approach(world, tommy, plan, sighted)
        director = self.director
        if director is not None and director.script is not None:
            script = director.script
            if script.status is Status.RUNNING:
                self.stage_started("lily leaving")
                world.run_until(
                    lambda: script.status is not Status.RUNNING, min(60.0, self.remaining_sim())
                )

    def _plan(self, target: Any) -> ViewingPlan:
        sc = self.scenario
        assert self.conditions is not None
        sensing = None
        if sc.planner.sensing != "paper":
            sensing = SensingModel(
                self.camera,
                target,
                threshold=sc.vision.threshold,
                fraction=sc.vision.fraction,
                position_uncertainty=sc.noise.position_uncertainty,
                heading_uncertainty=sc.noise.heading_uncertainty,
            )
        return plan_viewpoint(
            sc.scene.environment,
            self.region,
            self.conditions.tommy_start,
            robot_radius=self.radius,
            position_uncertainty=sc.noise.position_uncertainty,
            spacing=sc.planner.spacing,
            seed=self.seed,
            time_limit=sc.planner.time_limit,
            use_ompl=sc.planner.use_ompl,
            sensing=sensing,
            sensing_rule="fallback" if sc.planner.sensing == "fallback" else "required",
            iterations=sc.planner.iterations,
        )

    def _build_world(self) -> World:
        sc = self.scenario
        c = self.conditions
        assert c is not None
        world = self.world = World(sc.scene, seed=self.seed, lighting=c.lighting)
        world.spawn(self.guard)
        noise = OdometryNoise(
            slip=sc.noise.odometry_slip, wheel_radius_error=sc.noise.wheel_radius_error
        )
        tommy = self.tommy = world.add_robot(
            self.spec, c.tommy_start, noise=noise, camera_noise=c.camera
        )
        tommy.lock_ground_truth()
        self.tracks["tommy"] = world.spawn(TrackRecorder(tommy, 0.1))  # type: ignore[assignment]
        self.director, self.people_tracks = stage(world, sc, c)
        if self.video:
            self.film = FilmRecorder(
                world,
                tommy,
                sc.scene,
                self.plan,
                lily=lambda: self.lily,
                stage=lambda: self.stage_name,
                overlay=lambda: (self.last_crop, self.last_box, self.estimate),
            )
            world.spawn(self.film)
        return world

    def _drive_settings(self) -> DriveSettings:
        sc = self.scenario
        return DriveSettings(
            iterations=sc.planner.iterations, time_cap=sc.planner.time_limit, seed=self.seed
        )

    def _drive_to_viewpoint(self, world: World, tommy: Robot, plan: ViewingPlan) -> bool:
        assert plan.viewpoint is not None
        tommy.log("planned", planner=plan.planner, length=rounded(plan.path_length))
        settings = self._drive_settings()
        drive = DriveTo(
            tommy,
            self.scenario.scene.environment,
            [p[:2] for p in plan.path],
            plan.viewpoint[2],
            radius=self.radius,
            settings=settings,
        )
        turns = math.pi * len(plan.path)
        limit = drive_timeout(plan.path_length, turns, settings) * (1 + settings.max_replans)
        status = self.run_step(drive, limit)
        self._record_drive("viewpoint", drive, plan.viewpoint)
        self.execution = dict(self.drives[-1])
        if status is not Status.SUCCEEDED:
            self.outcome = "error"
            self.reason = f"TOMMY did not reach the viewpoint: {drive.reason or status.value}"
            return False
        tommy.log("arrived", replans=drive.replans)
        return True

    def _watch(self, world: World, tommy: Robot, plan: ViewingPlan, target: Any) -> Sighted | None:
        sc = self.scenario
        v = sc.vision
        watch: WatchGoal | WatchDoorway
        if v.rule == "footprint":
            watch = WatchGoal(
                tommy,
                target,
                self.region,
                period=v.frame_period,
                threshold=v.threshold,
                fraction=v.fraction,
                reverse_fraction=v.reverse_fraction,
                confirm=v.confirm_frames,
                position_uncertainty=sc.noise.position_uncertainty,
                heading_uncertainty=sc.noise.heading_uncertainty,
                blur=v.blur,
                on_frame=self._on_frame,
            )
        else:
            assert plan.distance_to_goal is not None
            distance = max(0.3, plan.distance_to_goal - self.camera.forward)
            scaled = scale_model(target.edges, distance)
            corners = [
                (x, y, h)
                for x, y in list(self.region.exterior.coords)[:-1]
                for h in (0.0, LILY.height)
            ]
            watch = WatchDoorway(
                tommy,
                scaled,
                corners,
                period=v.frame_period,
                fraction=v.fraction,
                threshold=v.threshold,
                margin=v.crop_margin,
                blur=v.blur,
                on_frame=self._on_frame,
            )
        self.watch_start = world.time
        self.detection["watch_start"] = rounded(world.time)
        t2 = time.perf_counter()
        status = self.run_step(watch, sc.limits.watch_s)
        self.vision_s = time.perf_counter() - t2
        self.detection["frames"] = watch.frames
        if isinstance(watch, WatchGoal):
            self.detection["pose_error_m"] = rounded(watch.pose_error)
        sighted = watch.sighted
        if status is not Status.SUCCEEDED or sighted is None:
            self.outcome = "not_detected"
            self.reason = f"no match in {sc.limits.watch_s:g} s of watching ({watch.frames} frames)"
            tommy.log("not-detected", frames=watch.frames)
            self.frames.save_last()
            return None
        t_det = float(watch.finished_at if watch.finished_at is not None else world.time)
        self.detection.update(
            {
                "time": rounded(t_det),
                "pixel": [rounded(sighted.pixel[0], 2), rounded(sighted.pixel[1], 2)],
                "box": list(sighted.box),
                "fraction": rounded(sighted.fraction),
                "accepted": plain(
                    {
                        "position": None
                        if sighted.position is None
                        else [rounded(c, 3) for c in sighted.position],
                        "depth_m": None if sighted.depth is None else rounded(sighted.depth, 3),
                        **sighted.details,
                    }
                ),
            }
        )
        self.frames.save_detection(sighted.box, sighted.pixel)
        self.estimate = sighted.position
        return sighted

    def _approach(self, world: World, tommy: Robot, plan: ViewingPlan, s: Sighted) -> None:
        x, y, th = tommy.odometry.pose
        if s.position is not None:
            lily = s.position
        else:  # the paper's rule: the bearing and the planned distance
            assert plan.distance_to_goal is not None
            d = max(0.3, plan.distance_to_goal - self.camera.forward)
            b = bearing_of(
                s.pixel[0],
                self.camera.width,
                self.camera.hfov,
                offset=self.camera.forward,
                distance=d,
            )
            reach = self.camera.forward + d
            lily = (x + reach * math.cos(th + b), y + reach * math.sin(th + b))
        turn = wrap_angle(math.atan2(lily[1] - y, lily[0] - x) - th)
        self.detection["bearing"] = rounded(turn)
        tommy.log("centring", bearing=rounded(turn))
        self.run_step(Rotate(tommy, turn), 20.0)
        assert tommy.camera is not None
        self.frames.save("frame-centred.png", tommy.camera.capture())
        approach = ApproachLily(
            tommy,
            self.scenario.scene.environment,
            lily,
            self._inward_heading(),
            radius=self.radius,
            lily_radius=LILY.radius,
            settings=ApproachSettings(drive=self._drive_settings()),
        )
        status = self.run_step(approach, 240.0)
        self.detection["approach"] = {
            "status": status.value,
            "reason": approach.reason,
            "bumped_lily": approach.bumped_lily,
            "unexpected_bumps": approach.bumps,
            "estimate": [rounded(c, 3) for c in lily],
        }
        if status is not Status.SUCCEEDED:
            tommy.log("approach-failed", reason=approach.reason)
            self.reason = f"detected, but the approach failed: {approach.reason}"

    def _inward_heading(self) -> float:
        """The heading [rad] of a robot coming in through the door nearest the goal (map)."""
        sc = self.scenario
        if not sc.scene.doors:
            c = self.conditions
            return c.lily_start[2] if c is not None and c.lily_start is not None else 0.0
        n = door_normal(sc.scene, nearest_door(sc.scene, sc.goal))
        return math.atan2(-n[1], -n[0])

    # -- stepping ------------------------------------------------------------------------------

    def remaining_sim(self) -> float:
        assert self.world is not None
        return max(0.0, self.scenario.limits.sim_s - self.world.time)

    def run_step(self, behaviour: Behaviour, timeout: float) -> Status:
        assert self.world is not None
        t = min(timeout, self.remaining_sim())
        if t <= 0:
            raise SimTimeError(behaviour.name)
        r = self.world.run(behaviour, timeout_s=t)
        if r.status is Status.TIMEOUT and self.remaining_sim() <= 1e-9:
            raise SimTimeError(behaviour.name)
        return r.status

    # -- recorders (ground truth, for the report only) -----------------------------------------

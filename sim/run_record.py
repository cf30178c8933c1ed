"""The record of a run: what the recorders saw, turned into ``report.json`` and its pictures.

:class:`RunRecord` is the half of the scenario runner (:mod:`sim.runner`) that keeps the books:
every frame the watch saw and what it made of it, each drive's end (odometry against ground
truth), LILY's times in the goal, the people's visits, and at the end the report
(:class:`sim.report.RunReport`), ``map.png`` and the film, written atomically. It is the only
code besides :mod:`sim.report` that opens the robots' ground truth, and only to record it: the
behaviours never see what it writes.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from sim.calibration import lily_reference_height
from sim.drive import DriveTo
from sim.film import FilmRecorder
from sim.report import FrameKeeper, RunReport, check_expectation, plain, rounded
from sim.robots import LILY, Robot
from sim.stage import LilyArrives, PeopleTracks, person_path
from sim.tommy import TrackRecorder
from sim.world import World
from visplan.atomic import write_text
from visplan.conditions import RunConditions
from visplan.geometry import wrap_angle
from visplan.placement import ViewingPlan
from visplan.scenario import Scenario


class RunRecord:
    """The books of one run (mixed into the runner's state, which sets these attributes)."""

    scenario: Scenario
    out: Path
    seed: int
    outcome: str
    reason: str
    detail: str
    warnings: list[str]
    conditions: RunConditions | None
    plan: ViewingPlan | None
    world: World | None
    tommy: Robot | None
    director: LilyArrives | None
    people_tracks: PeopleTracks | None
    tracks: dict[str, TrackRecorder]
    execution: dict[str, Any]
    drives: list[dict[str, Any]]
    detection: dict[str, Any]
    truth: dict[str, Any]
    timing: dict[str, Any]
    frames: FrameKeeper
    frames_seen: int
    vision_s: float
    watch_start: float | None
    rejected: list[dict[str, Any]]
    unconfirmed_outside: int
    region: BaseGeometry
    wall0: float
    cpu0: float
    film: FilmRecorder | None
    last_crop: tuple[float, ...] | None
    last_box: tuple[int, int, int, int] | None

    @property
    def lily(self) -> Robot | None:
        return None if self.director is None else self.director.lily

    def lily_in_goal(self) -> bool:
        """LILY's base reaches the goal region (ground truth)."""
        lily = self.lily
        if lily is None:
            return False
        with lily.ground_truth():
            x, y, _ = lily.true_pose()
        return bool(self.region.distance(Point(x, y)) <= lily.spec.radius)

    def _on_frame(
        self, now: float, frame: np.ndarray, crop: tuple[float, ...], found: list[Any], verdict: Any
    ) -> None:
        self.frames_seen += 1
        self.frames.add(now, frame, crop)
        self.last_crop = crop
        self.last_box = getattr(verdict, "box", None) if verdict is not None else None
        accepted = [s for s in found if getattr(s, "accepted", True)]
        if accepted and verdict is None and not self.lily_in_goal():
            self.unconfirmed_outside += 1  # accepted once, not confirmed: no match reported
        for s in found:
            if getattr(s, "accepted", True) or len(self.rejected) >= 100:
                continue
            self.rejected.append(
                {
                    "t": rounded(now, 3),
                    "at": [rounded(c, 3) for c in s.position],
                    "fraction": rounded(s.fraction),
                    "why": s.reason,
                }
            )
        if verdict is None:
            return
        tommy = self.tommy
        assert tommy is not None and tommy.camera is not None
        in_goal = self.lily_in_goal()
        if not in_goal:
            self.detection["false_matches"] += 1
        truth: dict[str, Any] = {"lily_in_goal": in_goal, "lily_pose": None}
        lily = self.lily
        if lily is not None:
            with lily.ground_truth():
                lp = lily.true_pose()
            truth["lily_pose"] = [rounded(v) for v in lp]
            u, v = tommy.camera.project((lp[0], lp[1], lily_reference_height()))
            truth["lily_pixel"] = [rounded(u, 2), rounded(v, 2)]
        with tommy.ground_truth():
            truth["tommy_pose"] = [rounded(v) for v in tommy.true_pose()]
        truth["tommy_odometry"] = [rounded(v) for v in tommy.odometry.pose]
        self.truth["at_detection"] = truth

    def _record_drive(self, name: str, drive: DriveTo, planned: tuple[float, ...]) -> None:
        """A drive's end: odometry against ground truth (a drive that ends far from where the
        odometry says is reported; the behaviours never learn it)."""
        tommy = self.tommy
        assert tommy is not None
        with tommy.ground_truth():
            true = tommy.true_pose()
        odo = tommy.odometry.pose
        drift = math.dist(true[:2], odo[:2])
        heading_drift = abs(wrap_angle(true[2] - odo[2]))
        eps = self.scenario.noise.position_uncertainty
        diverged = drift > eps or heading_drift > self.scenario.noise.heading_uncertainty
        entry = {
            "name": name,
            "status": drive.status.value,
            "reason": drive.reason,
            "bumps": len(drive.bumps),
            "replans": drive.replans,
            "final_pose": [rounded(v) for v in true],
            "odometry_pose": [rounded(v) for v in odo],
            "position_error": rounded(math.dist(true[:2], planned[:2])),
            "heading_error": rounded(wrap_angle(true[2] - planned[2])),
            "odometry_drift_m": rounded(drift),
            "odometry_heading_drift_rad": rounded(heading_drift),
            "diverged": diverged,
            "ompl_capped": drive.capped,
        }
        self.drives.append(entry)
        if diverged:
            self.warnings.append(
                f"the {name} drive ended {drift:.2f} m and {heading_drift:.2f} rad from where the "
                "odometry says (ground truth; TOMMY does not know)"
            )

    # -- the report ----------------------------------------------------------------------------

    def lily_times(self) -> tuple[float | None, float | None, float | None]:
        """(first time her base reached the goal, first time her centre was in it, when she
        came to rest in it) [s], by ground truth; None for what did not happen."""
        rec = self.director.track if self.director is not None else None
        if rec is None:
            return None, None, None
        reach = inside = None
        if rec.poses:
            # Every recorded position at once: the same GEOS distance and containment tests as
            # one Point at a time, without making a Point of each.
            track = np.asarray(rec.poses, dtype=float)
            at = shapely.points(track[:, 1:3])
            reached = np.flatnonzero(shapely.distance(self.region, at) <= LILY.radius)
            within = np.flatnonzero(shapely.contains(self.region, at))
            reach = float(rec.poses[reached[0]][0]) if len(reached) else None
            inside = float(rec.poses[within[0]][0]) if len(within) else None
        rest = None
        script = self.director.script if self.director is not None else None
        if script is not None:
            for t, kind in script.events:
                if kind == "in-doorway":
                    near = [p for p in rec.poses if abs(p[0] - t) <= 0.05]
                    if near:
                        x, y = near[0][1], near[0][2]
                        self.truth["lily_rest_pose"] = [rounded(near[0][1]), rounded(near[0][2])]
                        # Wholly inside: her footprint in the goal, where the rule must see her.
                        self.truth["lily_rest_wholly_in_goal"] = bool(
                            self.region.buffer(-LILY.radius).covers(Point(x, y))
                        )
                        if self.region.distance(Point(x, y)) <= LILY.radius:
                            rest = float(t)
                    break
        return reach, inside, rest

    def finish(self) -> RunReport:
        """Gather the truth, build the report, write its files (atomically) and return it."""
        sc = self.scenario
        world = self.world
        sim_s = world.time if world is not None else 0.0
        events = self._close_world(world, sim_s) if world is not None else []
        self.detection["rejected"] = self.rejected
        self.detection["accepted_unconfirmed_outside"] = self.unconfirmed_outside
        placement, motion = self._plan_sections()
        wall = time.perf_counter() - self.wall0
        self.timing.update(
            {
                "wall_s": wall,
                # This process's CPU time over the same span: on a shared machine it does not
                # grow with the other jobs as the wall time does (benchmarks/bench_run.py).
                "cpu_s": time.process_time() - self.cpu0,
                "sim_s": sim_s,
                "real_time_factor": sim_s / wall if wall > 0 else None,
                "vision_s": self.vision_s,
                "frames": self.frames_seen,
            }
        )
        partial = plain(
            {
                "outcome": self.outcome,
                "reason": self.reason,
                "motion": motion,
                "detection": self.detection,
                "truth": self.truth,
            }
        )
        failures = check_expectation(sc, partial)
        report = RunReport(
            scenario=sc.name,
            seed=self.seed,
            outcome=self.outcome,
            reason=self.reason,
            expectation={"met": not failures, "failures": failures},
            placement=placement,
            motion=motion,
            detection=self.detection,
            events=events,
            timing=self.timing,
            truth=self.truth,
            files=self._write_pictures(),
            conditions=self.conditions.to_dict() if self.conditions is not None else {},
            warnings=list(self.warnings),
        )
        doc = report.to_dict()
        if self.detail:
            doc["error_detail"] = self.detail
        write_text(self.out / "report.json", json.dumps(doc, indent=1))
        return report

    def _close_world(self, world: World, sim_s: float) -> list[dict[str, Any]]:
        """The timeline, and the ground truth of the run (recorders only), then close it."""
        sc = self.scenario
        truth = self.truth
        events = [
            {"t": rounded(e.t, 3), "robot": e.robot, "kind": e.kind, **plain(e.data)}
            for e in world.events
            if e.kind != "bumper"  # raw sensor edges; the behaviours' events say what they meant
        ]
        truth["bumps"] = [
            {"t": rounded(e.t, 3), "robot": e.robot, "by": e.data.get("by")}
            for e in world.events
            if e.kind == "bumper"
        ]
        if self.tommy is not None:
            with self.tommy.ground_truth():
                truth["tommy_final"] = [rounded(v) for v in self.tommy.true_pose()]
        lily = self.lily
        if lily is not None:
            with lily.ground_truth():
                lp = lily.true_pose()
            truth["lily_final"] = [rounded(v) for v in lp]
            truth["lily_left_room"] = not sc.scene.environment.boundary.covers(Point(lp[0], lp[1]))
            script = self.director.script if self.director is not None else None
            truth["lily_script"] = script.status.value if script is not None else None
        reach, inside, rest = self.lily_times()
        truth["lily_reached_goal"] = reach
        truth["lily_arrival"] = inside
        truth["lily_in_position"] = rest
        t_det = self.detection.get("time")
        self.detection["lily_in_position"] = rest
        if t_det is not None and rest is not None and self.watch_start is not None:
            self.detection["latency"] = rounded(t_det - max(rest, self.watch_start))
        truth["people"] = (
            [
                _person_visits(self, p, drawn.start_time, sim_s)
                for p, drawn in zip(sc.people, self.conditions.people, strict=True)
            ]
            if self.conditions is not None
            else []
        )
        truth["drives"] = self.drives
        tracks = {name: rec.poses for name, rec in self.tracks.items()}
        if self.director is not None and self.director.track is not None:
            tracks["lily"] = self.director.track.poses
        if self.people_tracks is not None:
            for name, poses in self.people_tracks.poses.items():
                tracks[f"person:{name}"] = poses
        truth["tracks"] = {
            name: [[rounded(v, 3) for v in p] for p in poses] for name, poses in tracks.items()
        }
        world.close()
        return events

    def _plan_sections(self) -> tuple[dict[str, Any] | None, dict[str, Any]]:
        """The report's ``placement`` and ``motion`` from the plan."""
        plan = self.plan
        placement = None
        motion: dict[str, Any] = {"planner": None, "path": [], "length": 0.0}
        if plan is not None:
            d = plan.to_dict()
            placement = d["placement"]
            if placement is not None:
                placement["constraints"] = d["constraints"]
                placement["sensing_satisfied"] = d["sensing_satisfied"]
                placement["recognition_range"] = d["recognition_range"]
            motion = {**d["motion"], "failure": plan.failure}
        motion["execution"] = self.execution
        return placement, motion

    def _write_pictures(self) -> dict[str, Any]:
        """The film and the map (a picture that cannot be drawn must not lose the report)."""
        files: dict[str, Any] = {"report": "report.json", "map": None}
        try:
            self.frames.write()
        except Exception as exc:
            files["frames_error"] = f"{type(exc).__name__}: {exc}"
        files["frames"] = self.frames.saved
        if self.film is not None:
            try:
                files["video_frames"] = self.film.write(self.out / "run.gif")
                files["video"] = "run.gif"
            except Exception as exc:
                files["video_error"] = f"{type(exc).__name__}: {exc}"
        try:
            self._draw_map(self.truth)
            files["map"] = "map.png"
        except Exception as exc:
            files["map_error"] = f"{type(exc).__name__}: {exc}"
        return files

    def _draw_map(self, truth: dict[str, Any]) -> None:
        from visplan.drawing.run import run_figure

        sc = self.scenario
        tracks = truth.get("tracks", {})
        title = f"{sc.name} (seed {self.seed}): {self.outcome}"
        if self.reason:
            title += f" ({self.reason})"
        run_figure(
            sc.scene,
            self.plan,
            tommy_track=[(p[1], p[2]) for p in tracks.get("tommy", [])],
            lily_track=[(p[1], p[2]) for p in tracks.get("lily", [])],
            detection_pose=(truth.get("at_detection") or {}).get("tommy_pose"),
            lily_estimate=((self.detection.get("accepted") or {}).get("position")),
            goal=sc.goal,
            title=title,
            path=str(self.out / "map.png"),
        )


def _person_visits(run: RunRecord, person: Any, start_time: float, until: float) -> dict[str, Any]:
    """When a person stood in the goal region: ``[t0, t1]`` intervals [s] (ground truth)."""
    path = person_path(run.scenario.scene, person, start_time)
    inside, start, spans = False, 0.0, []
    for t in np.arange(0.0, until + 0.05, 0.05):
        now = bool(run.region.contains(Point(*path.pose_at(float(t))[:2])))
        if now and not inside:
            start = float(t)
        elif inside and not now:
            spans.append([rounded(start, 2), rounded(float(t), 2)])
        inside = now
    if inside:
        spans.append([rounded(start, 2), rounded(until, 2)])
    return {"name": person.name, "kind": person.kind, "in_goal": spans}

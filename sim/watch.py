"""TOMMY's vision loop (paper 6.4): grab a frame every period, look for LILY, until she is seen.

Two decision rules, one behaviour each, both perceiving only through the camera, the odometry
pose and the map:

- :class:`WatchGoal` (the ``footprint`` rule, the default): every frame is scored by a
  :class:`visplan.recognition.FootprintSearch` laid out once from the believed pose; a sighting
  counts only if every floor point that fits lies in the goal (grown by LILY's footprint,
  shrunk by the pose error), and it must hold for ``confirm`` consecutive frames
  (:class:`visplan.recognition.Recognizer`; the rule and why it cannot be fooled are in that
  module's docstring);
- :class:`WatchDoorway` (the ``paper`` rule): the paper's own loop, the model scaled once to the
  planned distance, the frame cropped to where the goal projects, translation-only matching
  (:func:`visplan.vision.locate`). Kept as the baseline the benchmark compares against.

Either ends with a :class:`Sighted`: where in the frame, and (footprint rule) where on the floor.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.behaviour import Behaviour, Status
from sim.robots import Robot
from visplan.geometry import Region
from visplan.recognition import FootprintSearch, Recognizer, Sighting, TargetModel, accept_zone
from visplan.vision import Detection, EdgeModel, expected_box, locate

__all__ = ["Sighted", "WatchDoorway", "WatchGoal", "search_zone"]

#: Called after every frame: ``(now, frame, crop box, sightings or detections, verdict)``.
FrameHook = Callable[[float, np.ndarray, tuple[float, ...], list[Any], Any], None]


@dataclass(frozen=True)
class Sighted:
    """What the vision loop reports when it has seen LILY.

    Attributes
    ----------
    rule : str
        ``footprint`` or ``paper``.
    pixel : (u, v)
        Where her reference point is seen in the frame [px].
    box : (x0, y0, x1, y1)
        The matched model's box in the frame [px].
    fraction : float
        Fraction of model points within the threshold.
    frames : int
        Frames grabbed until the detection.
    position : (x, y) or None
        Footprint rule: her floor position [m] from the believed pose; None with the paper's.
    depth : float or None
        Footprint rule: her depth ahead of the camera [m].
    details : dict
        The rule's own figures (contact and reverse fractions, the accepted floor area's
        extent, the confirming frames; or the paper's Hausdorff distance).
    """

    rule: str
    pixel: tuple[float, float]
    box: tuple[int, int, int, int]
    fraction: float
    frames: int
    position: tuple[float, float] | None
    depth: float | None
    details: dict[str, Any]


def search_zone(accept: Region, extent: float) -> Region:
    """Where the footprint search looks: the accept zone with ``extent`` [m] of room around it
    (a component of a target just outside must be seen whole to be judged)."""
    return accept.buffer(max(0.3, extent), quad_segs=8)


class _Watch(Behaviour):
    """What both vision loops share: a frame every ``period`` of simulated time [s], the
    matcher's ``threshold`` [px] and ``fraction``, the Canny ``blur`` [px], the recorder's
    hook, and the result (``sighted``, ``frames`` grabbed)."""

    name = "watch"

    def __init__(
        self,
        robot: Robot,
        *,
        period: float,
        threshold: float,
        fraction: float,
        blur: float,
        on_frame: FrameHook | None,
    ) -> None:
        super().__init__(robot)
        self.period = float(period)
        self.threshold = float(threshold)
        self.fraction = float(fraction)
        self.blur = float(blur)
        self.on_frame = on_frame
        self.sighted: Sighted | None = None
        self.frames = 0
        self._next = 0.0

    def _grab(self, now: float) -> np.ndarray | None:
        """The camera's frame when one is due (every period, from the watch's start), else None."""
        if now < self._next - 1e-9:
            return None
        self._next += self.period
        robot = self.robot
        assert robot is not None and robot.camera is not None
        self.frames += 1
        return robot.camera.capture()


class WatchGoal(_Watch):
    """The footprint rule's vision loop.

    Parameters
    ----------
    robot : Robot
        TOMMY (with a camera), standing at the viewpoint.
    target : TargetModel
        LILY's calibrated model.
    goal : Polygon
        The goal region [m] (from the map).
    period : float
        Simulated time between frames [s].
    threshold, fraction, reverse_fraction : float
        The match (:class:`visplan.recognition.FootprintSearch`).
    confirm : int
        Consecutive frames that confirm a sighting.
    position_uncertainty, heading_uncertainty : float
        How far the believed pose may be off [m], [rad]: the accept zone is shrunk by what
        that does to a floor point.
    blur : float
        Gaussian smoothing before Canny [px].
    on_frame : callable, optional
        Called after every frame (the runner's recorder).
    """

    def __init__(
        self,
        robot: Robot,
        target: TargetModel,
        goal: Region,
        *,
        period: float,
        threshold: float,
        fraction: float,
        reverse_fraction: float,
        confirm: int,
        position_uncertainty: float,
        heading_uncertainty: float,
        blur: float = 0.0,
        on_frame: FrameHook | None = None,
    ) -> None:
        super().__init__(
            robot,
            period=period,
            threshold=threshold,
            fraction=fraction,
            blur=blur,
            on_frame=on_frame,
        )
        self.target = target
        self.goal = goal
        self.reverse_fraction = float(reverse_fraction)
        self.confirm = int(confirm)
        self.position_uncertainty = float(position_uncertainty)
        self.heading_uncertainty = float(heading_uncertainty)
        self.recognizer: Recognizer | None = None
        self.accept: Region | None = None
        self.pose_error = 0.0

    def on_start(self, now: float) -> None:
        robot = self.robot
        assert robot is not None and robot.camera is not None
        robot.stop()
        believed = robot.odometry.pose
        spec = robot.camera.spec
        eye = spec.eye(believed)
        far = max(math.dist((eye[0], eye[1]), p) for p in list(self.goal.exterior.coords))
        self.pose_error = self.position_uncertainty + far * math.sin(self.heading_uncertainty)
        self.accept = accept_zone(self.goal, self.target.footprint_radius, self.pose_error)
        depth = max(far - spec.forward, spec.near * 2)
        _, extent = self.target.matching_extent(
            depth, spec, threshold=self.threshold, fraction=self.fraction
        )
        zone = search_zone(self.accept, 1.5 * min(extent, 2.0))
        search = FootprintSearch(
            spec,
            believed,
            self.target,
            zone,
            threshold=self.threshold,
            fraction=self.fraction,
            reverse_fraction=self.reverse_fraction,
            blur=self.blur,
        )
        self.recognizer = Recognizer(search, self.accept, confirm=self.confirm)
        robot.log(
            "watching",
            rule="footprint",
            period=self.period,
            levels=len(search.levels),
            pose_error=round(self.pose_error, 3),
        )
        self._next = now

    def on_tick(self, now: float) -> Status:
        frame = self._grab(now)
        if frame is None:
            return Status.RUNNING
        robot = self.robot
        assert robot is not None and self.recognizer is not None
        verdict = self.recognizer.update(frame)
        sightings = self.recognizer.last
        if self.on_frame is not None:
            self.on_frame(now, frame, self.recognizer.search.crop, sightings, verdict)
        if verdict is None:
            return Status.RUNNING
        self.sighted = _from_sighting(verdict, self.frames, self.recognizer.streak)
        robot.log(
            "match",
            u=round(verdict.pixel[0], 2),
            v=round(verdict.pixel[1], 2),
            at=_xy(verdict.position),
            frames=self.frames,
        )
        return Status.SUCCEEDED


def _xy(p: tuple[float, float]) -> list[float]:
    return [round(p[0], 3), round(p[1], 3)]


def _from_sighting(s: Sighting, frames: int, streak: list[Sighting]) -> Sighted:
    return Sighted(
        rule="footprint",
        pixel=s.pixel,
        box=s.box,
        fraction=s.fraction,
        frames=frames,
        position=s.position,
        depth=s.depth,
        details={
            "contact": s.contact,
            "reverse": s.reverse,
            "scale": s.scale,
            "cells": s.cells,
            "components": s.components,
            "depth_range": list(s.depth_range),
            "extent_m": s.extent,
            "confirmed_by": [list(x.position) for x in streak],
        },
    )


class WatchDoorway(_Watch):
    """The paper's vision loop (paper 6.4): grab, crop, Canny, match, until a match.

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
        Called after each frame (the runner's recorder).

    Attributes
    ----------
    detection : Detection or None
        The first detection (frame coordinates).
    sighted : Sighted or None
    frames : int
    """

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
        blur: float = 0.0,
        on_frame: FrameHook | None = None,
    ) -> None:
        super().__init__(
            robot,
            period=period,
            threshold=threshold,
            fraction=fraction,
            blur=blur,
            on_frame=on_frame,
        )
        self.model = model
        self.corners = corners
        self.margin = float(margin)
        self.detection: Detection | None = None

    def on_start(self, now: float) -> None:
        assert self.robot is not None
        self.robot.stop()
        self.robot.log(
            "watching", rule="paper", period=self.period, model_points=self.model.n_points
        )
        self._next = now

    def on_tick(self, now: float) -> Status:
        frame = self._grab(now)
        if frame is None:
            return Status.RUNNING
        robot = self.robot
        assert robot is not None and robot.camera is not None
        camera = robot.camera
        believed = robot.odometry.pose
        pixels = [camera.project(c, believed) for c in self.corners]
        box = expected_box(pixels, margin=0.5 * max(self.model.size) + self.margin)
        h, w = frame.shape[:2]
        visible = box[0] < w and box[2] > 0 and box[1] < h and box[3] > 0
        dets = (
            locate(
                frame,
                self.model,
                expected=box,
                fraction=self.fraction,
                threshold=self.threshold,
                blur=self.blur,
            )
            if visible
            else []
        )
        if self.on_frame is not None:
            self.on_frame(now, frame, box, dets, dets[0] if dets else None)
        if not dets:
            return Status.RUNNING
        d = self.detection = dets[0]
        self.sighted = Sighted(
            rule="paper",
            pixel=d.centre,
            box=d.box,
            fraction=d.best.fraction,
            frames=self.frames,
            position=None,
            depth=None,
            details={"hausdorff_px": d.best.distance},
        )
        u, v = d.centre
        robot.log("match", u=round(u, 2), v=round(v, 2), frames=self.frames)
        return Status.SUCCEEDED

"""The run report: what a run did, checked against what its scenario expected.

:class:`RunReport` is ``report.json`` (docs/architecture.md's fields, and more): the outcome and
why, the drawn conditions, the placement and the constraints that shaped it, the drives, the
detection and why it was accepted, the timeline, the timings, and the simulator's ground truth
(for checks, never seen by a behaviour). :class:`FrameKeeper` keeps the last frames of the watch
and writes the ones around the detection. Every file is written atomically
(:mod:`visplan.atomic`), so a full disk or a signal leaves the old file or the new one."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from visplan.atomic import write_png
from visplan.scenario import Scenario

__all__ = ["FrameKeeper", "RunReport", "annotate", "check_expectation", "plain", "rounded"]


@dataclass(frozen=True)
class RunReport:
    """What a run did (docs/architecture.md, the run report); :meth:`to_dict` is ``report.json``.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    seed : int
    outcome : str
        ``detected``, ``not_detected``, ``unreachable``, ``error`` or ``interrupted``.
    reason : str
        Why a run failed (empty when it detected LILY and everything after went as planned).
    expectation : dict
        ``met`` (bool) and ``failures`` (list of str): the scenario's ``expect:`` checked.
    placement : dict or None
        ``x``, ``y``, ``theta``, ``distance_to_goal`` [m, m, rad, m], and ``constraints``:
        each constraint that shaped the viewpoint with the area it removed [m^2].
    motion : dict
        ``planner``, ``path`` (``[x, y, theta]`` lists), ``length`` [m], ``execution``.
    detection : dict
        ``time`` [s]; ``latency`` [s]: the detection time minus the later of the time LILY
        came to rest in the goal and the start of watching (the paper's "once LILY was in
        position"; negative when she was recognized while still driving in);
        ``false_matches`` (detections while LILY, by ground truth, did not reach the goal),
        ``frames``, ``pixel``, ``box``, ``rule``, and ``accepted`` (why: her floor position,
        depth, scale, the extent of the fitting floor points, the confirming frames).
    events : list of dict
        The timeline ``{t, robot, kind, ...}``.
    timing : dict
        ``wall_s``, ``sim_s``, ``real_time_factor`` and stage times [s]; ``cpu_s``, the
        process's CPU time over ``wall_s``'s span [s].
    truth : dict
        Ground truth for checks: LILY's and TOMMY's true poses at the detection and the end,
        where the camera projects LILY at the detection, when she reached the goal and came to
        rest, the drives' true ends against their odometry, the tracks.
    files : dict
        Names of the files written beside the report.
    conditions : dict
        What the seed drew (:class:`visplan.conditions.RunConditions`).
    warnings : list of str
        What went wrong without ending the run (a drive whose odometry diverged from the
        truth, a viewpoint chosen by the paper's rule because none satisfied the sensing
        constraints).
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
    conditions: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready values."""
        # plain() copies as it converts: dataclasses.asdict's deep copy first would be a
        # second copy of every track point (tests/test_report_plain.py: the same values).
        return plain(self)


def plain(value: Any) -> Any:
    """Numpy scalars and tuples to plain Python; non-finite floats to None (valid JSON); a
    dataclass to the dict of its fields, as :func:`dataclasses.asdict` makes it."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    if value is None or isinstance(value, str):
        return value
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in fields(value)}
    return str(value)


def rounded(x: float, nd: int = 4) -> float:
    """``x`` rounded for the report."""
    return round(float(x), nd)


def check_expectation(scenario: Scenario, report: dict[str, Any]) -> list[str]:
    """What of the scenario's ``expect:`` the (plain) report does not meet, in words."""
    e = scenario.expect
    out = []
    if report["outcome"] != e.outcome:
        why = f" ({report['reason']})" if report.get("reason") else ""
        out.append(f"outcome {report['outcome']!r}{why}, expected {e.outcome!r}")
    planner = report["motion"]["planner"]
    if e.planner is not None and planner != e.planner:
        out.append(f"planner {planner!r}, expected {e.planner!r}")
    fm = report["detection"].get("false_matches", 0)
    if e.false_matches is not None and fm > e.false_matches:
        out.append(f"{fm} false match(es), at most {e.false_matches} expected")
    latency = report["detection"].get("latency")
    if e.within_s is not None and e.outcome == "detected" and report["outcome"] == "detected":
        if latency is None:
            out.append("LILY never came to rest in the goal before the detection")
        elif latency > e.within_s:
            out.append(
                f"detected {latency:.2f} s after LILY was in position and watched, "
                f"expected within {e.within_s:g} s"
            )
    if e.lily_leaves and not report["truth"].get("lily_left_room", False):
        out.append("LILY did not leave the room")
    return out


def annotate(
    frame: np.ndarray,
    crop: tuple[float, ...] | None = None,
    box: tuple[int, int, int, int] | None = None,
    pixel: tuple[float, float] | None = None,
) -> np.ndarray:
    """A copy of an RGB frame with the vision loop's crop (orange), the match's model box
    (green) and its anchor (a red cross) drawn on it."""
    import cv2

    img = np.ascontiguousarray(frame).copy()
    if crop is not None:
        x0, y0, x1, y1 = (round(c) for c in crop)
        cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), (255, 200, 0), 1)
    if box is not None:
        x0, y0, x1, y1 = box
        cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), (0, 220, 0), 1)
    if pixel is not None:
        u, v = pixel
        cv2.drawMarker(img, (int(u), int(v)), (255, 0, 0), cv2.MARKER_CROSS, 6, 1)
    return img


class FrameKeeper:
    """The last ``keep`` frames of the watch, and the files made of them.

    A frame is kept when the run decides to keep it (:meth:`save`) and written as a file at
    the end (:meth:`write`, with the report's other files): the run's wall time
    (``timing.wall_s``) is the experiment's, the files are drawn after it.

    Parameters
    ----------
    out : Path
        The run's folder.
    keep : int
        Frames kept before the detection.

    Attributes
    ----------
    saved : list of str
        The names of the frames kept, in order (all written once :meth:`write` has run).
    """

    def __init__(self, out: Path, keep: int = 3) -> None:
        self.out = out
        self.recent: deque[tuple[float, np.ndarray, tuple[float, ...]]] = deque(maxlen=keep)
        self.saved: list[str] = []
        self._pending: list[tuple[str, np.ndarray, Any, Any, Any]] = []

    def add(self, now: float, frame: np.ndarray, crop: tuple[float, ...]) -> None:
        self.recent.append((now, frame, crop))

    def save(
        self,
        name: str,
        frame: np.ndarray,
        crop: tuple[float, ...] | None = None,
        box: tuple[int, int, int, int] | None = None,
        pixel: tuple[float, float] | None = None,
    ) -> None:
        """Keep ``frame`` (RGB) as ``name``, to be written by :meth:`write` with the crop
        (orange), the match's box (green) and its anchor (a red cross) drawn on it."""
        self._pending.append((name, frame, crop, box, pixel))
        self.saved.append(name)

    def write(self) -> None:
        """Write the frames kept so far (atomically, each as its PNG); a frame that cannot be
        written raises, and is dropped from :attr:`saved` with the ones not yet written."""
        while self._pending:
            name, frame, crop, box, pixel = self._pending[0]
            try:
                write_png(self.out / name, annotate(frame, crop, box, pixel))
            except BaseException:
                unwritten = {n for n, *_ in self._pending}
                self.saved = [n for n in self.saved if n not in unwritten]
                self._pending.clear()
                raise
            self._pending.pop(0)

    def save_detection(self, box: tuple[int, int, int, int], pixel: tuple[float, float]) -> None:
        """The frames before the detection, and the detection frame with the match."""
        frames = list(self.recent)
        if not frames:
            return
        for i, (_t, frame, crop) in enumerate(frames[:-1]):
            self.save(f"frame-before-{len(frames) - 1 - i}.png", frame, crop)
        _t, frame, crop = frames[-1]
        self.save("frame-detection.png", frame, crop, box, pixel)

    def save_last(self) -> None:
        """The last frame of a watch that saw nothing."""
        if self.recent:
            _t, frame, crop = self.recent[-1]
            self.save("frame-last.png", frame, crop)

"""The result of planning where to watch from: the viewing pose, the motion to it, and the
regions it was chosen from (paper 6.2-6.3), as :func:`visplan.plan_viewpoint` returns it.

Frames and units: world frame, metres, radians (docs/architecture.md, Conventions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Polygon

from visplan.geometry import Region

__all__ = ["FAILURES", "PlanTimings", "ViewingPlan"]

Pose = tuple[float, float, float]

#: The codes of :attr:`ViewingPlan.failure`, with what each means.
FAILURES: dict[str, str] = {
    "": "reachable",
    "start-not-free": "the robot's disc at the start overlaps a wall or an obstacle",
    "region-empty": "no placement sees the goal completely once shrunk for uncertainty and size",
    "start-enclosed": "the free space around the start does not reach the placement region",
    "no-path": "the motion planner found no verified path within its time limit",
}


@dataclass(frozen=True)
class PlanTimings:
    """Wall times of the planning stages [s]."""

    visibility_s: float
    shrink_s: float
    one_step_s: float
    motion_s: float
    total_s: float


@dataclass(frozen=True)
class ViewingPlan:
    """A viewing pose, the motion to it, and the regions it was chosen from (paper 6.2-6.3).

    Attributes
    ----------
    reachable : bool
        Whether a pose was found and a verified collision-free motion to it.
    failure : str
        ``""`` when reachable, else a code of :data:`FAILURES`.
    reason : str
        Why not reachable, in words (empty when reachable).
    viewpoint : (x, y, theta) or None
        The viewing pose [m, m, rad]: theta points at the goal's centroid.
    distance_to_goal : float or None
        From the viewpoint to the goal's centroid [m].
    goal_centroid : (x, y)
        The centroid of the goal [m] (of the target's swept area when a target is given).
    path : tuple of (x, y, theta)
        The start pose, then each waypoint with the heading of the stretch that arrives there,
        the last one being the viewpoint (see :func:`visplan.motion.poses_along`); empty when
        not reachable. Execute it as turn, drive straight, ..., final turn.
    planner : str or None
        ``"one-step"`` (turn in place and one straight move, or only a turn when the start is
        already in the region) or ``"ompl"``; None when not reachable.
    path_length : float
        Length of the path [m] (0 when not reachable).
    start_pose : (x, y, theta)
        The start [m, m, rad].
    robot_radius, position_uncertainty, spacing : float
        The parameters used [m].
    seed : int
        The OMPL seed.
    candidates : ndarray, shape (N, 2)
        The candidate points [m] on the placement region's boundary, nearest to the start first.
    visibility_region : Polygon or MultiPolygon
        The complete visibility region of the goal [m].
    shrunk_region : Polygon or MultiPolygon
        ``shrink(visibility_region, position_uncertainty)`` [m].
    placement_region : Polygon or MultiPolygon
        The shrunk region where the robot's disc fits and leaves the target alone [m].
    reachable_region : Polygon or MultiPolygon
        The part of ``placement_region`` in the start's connected component of free space
        (for the robot's disc) [m].
    target_hull : Polygon
        Where the target may be [m]: the hull of the (swept) target, or with
        ``goal_pieces="convex"`` and a goal that is not convex the union of its pieces' hulls
        (the robot keeps off it; drawn).
    timings : PlanTimings
    constraints : tuple of dict
        Each constraint in the order applied (complete visibility, field of view, recognition
        range, shrink, fit, reachability): ``name``, the ``area_m2`` left after it and the
        ``removed_m2`` it took away (and the distances of the range constraints).
    sensing_region : Polygon or MultiPolygon or None
        The robot positions satisfying the sensing constraints (None without a sensing model).
    sensing_satisfied : bool or None
        Whether some visible placement satisfied them (None without a sensing model); False
        with ``sensing_rule="fallback"``: the plan follows the paper's rule only.
    recognition_range : (float, float) or None
        The least and greatest camera distance to the goal [m] the sensing model allows.
    motion_capped : bool
        OMPL's wall-clock safety cap fired (the plan may then differ between machines).

    Two plans compare equal when everything but the candidates (an array, read-only) and the
    timings is equal: the same inputs and seed give equal plans.
    """

    reachable: bool
    failure: str
    reason: str
    viewpoint: Pose | None
    distance_to_goal: float | None
    goal_centroid: tuple[float, float]
    path: tuple[Pose, ...]
    planner: str | None
    path_length: float
    start_pose: Pose
    robot_radius: float
    position_uncertainty: float
    spacing: float
    seed: int
    candidates: np.ndarray = field(compare=False)
    visibility_region: Region
    shrunk_region: Region
    placement_region: Region
    reachable_region: Region
    target_hull: Polygon
    timings: PlanTimings = field(compare=False)
    constraints: tuple[dict[str, Any], ...] = field(default=(), compare=False)
    sensing_region: Region | None = None
    sensing_satisfied: bool | None = None
    recognition_range: tuple[float, float] | None = None
    motion_capped: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The plan as plain JSON-ready values, in the run report's terms (docs/architecture.md).

        ``outcome`` (``"planned"`` or ``"unreachable"``), ``failure``, ``reason``, ``start``,
        ``placement`` (``x``, ``y``, ``theta``, ``distance_to_goal``; None when unreachable),
        ``goal_centroid``, ``motion`` (``planner``, ``path`` as ``[x, y, theta]`` lists,
        ``length``), ``parameters``, ``constraints`` (see :attr:`constraints`),
        ``sensing_satisfied``, ``recognition_range`` [m], ``motion_capped`` and ``timing``
        (seconds).

        Examples
        --------
        >>> from visplan import Environment, plan_viewpoint
        >>> env = Environment([[0, 0], [6, 0], [6, 4], [0, 4]])
        >>> plan = plan_viewpoint(env, [[4, 1], [5, 1], [5, 2], [4, 2]], (1, 3, 0),
        ...                       robot_radius=0.2, position_uncertainty=0.1)
        >>> d = plan.to_dict()
        >>> d["outcome"], d["motion"]["planner"], sorted(d["placement"])
        ('planned', 'one-step', ['distance_to_goal', 'theta', 'x', 'y'])
        """
        placement = None
        if self.viewpoint is not None:
            x, y, t = self.viewpoint
            placement = {"x": x, "y": y, "theta": t, "distance_to_goal": self.distance_to_goal}
        tm = self.timings
        return {
            "outcome": "planned" if self.reachable else "unreachable",
            "failure": self.failure,
            "reason": self.reason,
            "start": list(self.start_pose),
            "placement": placement,
            "goal_centroid": list(self.goal_centroid),
            "motion": {
                "planner": self.planner,
                "path": [list(p) for p in self.path],
                "length": self.path_length,
            },
            "parameters": {
                "robot_radius": self.robot_radius,
                "position_uncertainty": self.position_uncertainty,
                "spacing": self.spacing,
                "seed": self.seed,
                "candidates": len(self.candidates),
            },
            "constraints": [dict(c) for c in self.constraints],
            "sensing_satisfied": self.sensing_satisfied,
            "recognition_range": (
                None if self.recognition_range is None else list(self.recognition_range)
            ),
            "motion_capped": self.motion_capped,
            "timing": {
                "visibility_s": tm.visibility_s,
                "shrink_s": tm.shrink_s,
                "one_step_s": tm.one_step_s,
                "motion_s": tm.motion_s,
                "total_s": tm.total_s,
            },
        }

    def summary(self) -> str:
        """A few lines describing the plan, for the command line and logs."""
        x, y, t = self.start_pose
        lines = [f"start      ({x:.3f}, {y:.3f}, {math.degrees(t):.1f} deg)"]
        if not self.reachable or self.viewpoint is None:
            lines.append(f"unreachable ({self.failure}): {self.reason}")
        else:
            vx, vy, vt = self.viewpoint
            lines += [
                f"viewpoint  ({vx:.3f}, {vy:.3f}, {math.degrees(vt):.1f} deg)",
                f"goal       centroid ({self.goal_centroid[0]:.3f}, {self.goal_centroid[1]:.3f})"
                f", distance {self.distance_to_goal:.3f} m",
                f"motion     {self.planner}, {len(self.path) - 1} stretch(es), "
                f"{self.path_length:.3f} m",
            ]
            lines += [
                f"  ({px:.3f}, {py:.3f}, {math.degrees(pt):.1f} deg)" for px, py, pt in self.path
            ]
        for c in self.constraints:
            removed = c.get("removed_m2")
            extra = ""
            if "max_distance_m" in c:
                extra = f" (within {c['max_distance_m']:.2f} m)"
            if "min_distance_m" in c:
                extra = f" (at least {c['min_distance_m']:.2f} m)"
            took = "" if removed is None else f", removed {removed:.2f} m^2"
            lines.append(f"  {c['name']}{extra}: {c['area_m2']:.2f} m^2 left{took}")
        if self.sensing_satisfied is False:
            lines.append("  no placement satisfies the sensing constraints: the paper's rule used")
        tm = self.timings
        lines.append(
            f"regions    visibility {self.visibility_region.area:.2f} m^2, shrunk "
            f"{self.shrunk_region.area:.2f} m^2, placement {self.placement_region.area:.2f} m^2, "
            f"{len(self.candidates)} candidates"
        )
        lines.append(
            f"timing     visibility {tm.visibility_s * 1e3:.1f} ms, "
            f"shrink {tm.shrink_s * 1e3:.1f} ms, one-step {tm.one_step_s * 1e3:.1f} ms, "
            f"motion {tm.motion_s * 1e3:.1f} ms, "
            f"total {tm.total_s * 1e3:.1f} ms"
        )
        return "\n".join(lines)

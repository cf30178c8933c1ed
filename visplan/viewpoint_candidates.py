"""Candidate viewpoints and the paper's one-step search: phase 3 of a viewing plan (paper 6.2).

The boundary of the placement region (:mod:`visplan.placement_region`) is discretised into
candidate points, its vertices and points every ``spacing`` along its edges ("we discretize the
edges of the shrunk visibility region"), sorted by distance from the robot; the first one the
robot reaches by a *one-step motion* (turn in place, then a straight segment along which its
disc stays in free space) is the viewpoint. When an OMPL path is needed instead, its end is cut
short by the same search run from each of its vertices.

Frames and units: world frame, metres.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from visplan.environment import Environment
from visplan.errors import PlanningError
from visplan.geometry import Region, polygons_of
from visplan.motion import DiscChecker, path_length
from visplan.viewing_plan import Pose

__all__ = ["MAX_CANDIDATES", "boundary_candidates"]


def _positive(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise PlanningError(f"{what}: expected a number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise PlanningError(f"{what}: must be finite and > 0, got {v}")
    return v


def boundary_candidates(region: Region, spacing: float) -> np.ndarray:
    """Points on the boundary of ``region``: its vertices and points along each edge.

    Each edge (of every exterior and hole) of length ``L`` is split into ``ceil(L / spacing)``
    equal pieces; the piece ends are the candidates, so no boundary point is farther than
    ``spacing / 2`` along the boundary from a candidate (paper 6.2: "we discretize the edges of
    the shrunk visibility region").

    Parameters
    ----------
    region
        A Polygon or MultiPolygon [m].
    spacing
        The largest distance between neighbouring candidates along an edge [m], > 0.

    Returns
    -------
    ndarray, shape (N, 2)
        The points [m], without repeats, in boundary order.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> len(boundary_candidates(box(0, 0, 2, 1), 0.5))
    12
    """
    step = _positive(spacing, "spacing")
    chunks: list[np.ndarray] = []
    for poly in polygons_of(region):
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords, dtype=float)
            for a, b in itertools.pairwise(c):
                n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
                f = np.arange(n)[:, None] / n
                chunks.append(a + f * (b - a))
    if not chunks:
        return np.zeros((0, 2))
    pts = np.concatenate(chunks)
    _, first = np.unique(pts, axis=0, return_index=True)
    return pts[np.sort(first)]


def _candidates(reach: Region, spacing: float, start: Pose, check: DiscChecker) -> np.ndarray:
    """Phase 3's candidates: boundary points of ``reach``, nearest to the start first, where the
    disc fits."""
    sx, sy, _ = start
    cands = boundary_candidates(reach, spacing) if not reach.is_empty else np.zeros((0, 2))
    if len(cands):
        order = np.argsort(np.hypot(cands[:, 0] - sx, cands[:, 1] - sy), kind="stable")
        cands = cands[order]
        cands = cands[[check.disc_free(float(x), float(y)) for x, y in cands]]
    cands.setflags(write=False)
    return cands


#: Candidate viewpoints one plan may consider at most (``spacing`` against the room's size).
MAX_CANDIDATES = 200_000


def _check_candidate_count(env: Environment, spacing: float) -> None:
    """Refuse a spacing that would lay out more candidates than :data:`MAX_CANDIDATES`."""
    perimeter = env.free_space.length
    estimate = perimeter / spacing
    if estimate > MAX_CANDIDATES:
        raise PlanningError(
            f"spacing: {spacing:g} m lays out about {estimate:.3g} candidates along "
            f"{perimeter:.3g} m of free-space boundary (at most {MAX_CANDIDATES}); use a spacing "
            f"of at least {perimeter / MAX_CANDIDATES:.2g} m"
        )


def _first_one_step(
    check: DiscChecker, origin: tuple[float, float], cands: np.ndarray
) -> tuple[float, float] | None:
    """The first candidate (in the given order) reachable from ``origin`` in one straight move."""
    for x, y in cands:
        c = (float(x), float(y))
        if check.segment_free(origin, c):
            return c
    return None


def _improve_end(
    check: DiscChecker, points: list[tuple[float, float]], cands: np.ndarray
) -> list[tuple[float, float]]:
    """Cut the path short: from the vertex that gives the shortest total, go straight to the
    nearest candidate visible from it (the paper's one-step search, run from each vertex).

    The vertices ``0 .. k`` of the path are kept and a straight stretch to the nearest
    one-step-reachable candidate from vertex ``k`` is appended; the ``k`` with the shortest
    total wins. The planned path itself is one option, so the result is never longer. Vertex 0
    (the start) has no one-step candidate, or no planner would have run.
    """
    best = points
    best_len = path_length(points)
    along = 0.0
    for k in range(1, len(points)):
        along += math.dist(points[k - 1], points[k])
        if along >= best_len:
            break
        px, py = points[k]
        order = np.argsort(np.hypot(cands[:, 0] - px, cands[:, 1] - py), kind="stable")
        for i in order:
            c = (float(cands[i, 0]), float(cands[i, 1]))
            total = along + math.dist(points[k], c)
            if total >= best_len:
                break  # farther candidates only make it longer
            if check.segment_free(points[k], c):
                best = [*points[: k + 1], c]
                best_len = total
                break
    if best is not points:
        assert check.path_free(best)
    return best

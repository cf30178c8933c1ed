"""The ray arithmetic of angular sweeps: where rays meet segments, and what a vertex sees.

An angular sweep (:mod:`visplan.angular_sweep`, paper 3.2.1) casts rays from its apexes against
the environment's and the target's edges. This module holds the arithmetic it repeats over
whole arrays of rays: the intersection parameters of rays and segments, the point where a ray
meets an edge, the angular span of each segment seen from each apex, the first hit per ray,
and the directions among a small map's vertices and edges that every sweep of that map shares
(:class:`VertexAngles`, computed once per environment).

Frames and units: world frame, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from visplan.direction_arcs import TWO_PI

__all__ = ["VertexAngles", "points_on", "vertex_angles"]


def points_on(v: np.ndarray, angles: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Where the rays from ``v`` (one row each, or one apex) at ``angles`` meet the lines of
    ``seg`` (one edge each) [m], clamped to the edges."""
    ux, uy = np.cos(angles), np.sin(angles)
    a = seg[:, 0]
    e = seg[:, 1] - a
    w = a - v
    denom = ux * e[:, 1] - uy * e[:, 0]
    num_s = w[:, 0] * uy - w[:, 1] * ux
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(denom) > 1e-300, num_s / denom, 0.0)
    s = np.clip(np.where(np.isnan(s), 0.0, s), 0.0, 1.0)  # as nan_to_num (inf clips to 1)
    return a + s[:, None] * e


def _ray_params(
    v: np.ndarray, d: np.ndarray, seg: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For rays ``v + t d`` and segments ``a + s e`` row by row: ``t``, ``s`` and the
    denominator (zero for parallel ones)."""
    a = seg[:, 0]
    e = seg[:, 1] - a
    return _ray_params_columns(
        v[:, 0], v[:, 1], d[:, 0], d[:, 1], a[:, 0], a[:, 1], e[:, 0], e[:, 1]
    )


def _ray_params_columns(
    vx: np.ndarray,
    vy: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
    ax: np.ndarray,
    ay: np.ndarray,
    ex: np.ndarray,
    ey: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_ray_params` on coordinates given one column each (contiguous columns gather and
    compute several times faster than rows of pairs)."""
    w0, w1 = ax - vx, ay - vy
    denom = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w0 * ey - w1 * ex) / denom
        s = (w0 * dy - w1 * dx) / denom
    return t, s, denom


@dataclass(frozen=True)
class VertexAngles:
    """What a dense sweep at an environment vertex computes from the environment alone.

    Row ``i`` is seen from vertex ``i``; the arithmetic is that of
    :meth:`visplan.angular_sweep.SweepContext._events` and ``_angular_hits``, element by
    element, so a sweep that reads a row gets the same floats as one that computes it.

    Attributes
    ----------
    vertex : ndarray, shape (V, V)
        Direction from vertex ``i`` to vertex ``j`` [rad], in ``(-pi, pi]``.
    span_start, span_width : ndarray, shape (V, N)
        The angular span of environment edge ``j`` seen from vertex ``i`` [rad]: its start and
        its width (at most ``pi`` unless the edge passes through the vertex).
    """

    vertex: np.ndarray
    span_start: np.ndarray
    span_width: np.ndarray


def vertex_angles(vertices: np.ndarray, env_seg: np.ndarray) -> VertexAngles:
    """The :class:`VertexAngles` of ``vertices`` (V, 2) and the edges ``env_seg`` (N, 2, 2) [m]."""
    vx = vertices[None, :, 0] - vertices[:, None, 0]
    vy = vertices[None, :, 1] - vertices[:, None, 1]
    start, width = _spans(vertices, env_seg[:, 0], env_seg[:, 1])
    for arr in (start, width):
        arr.setflags(write=False)
    vertex = np.arctan2(vy, vx)
    vertex.setflags(write=False)
    return VertexAngles(vertex, start, width)


def _spans(apex: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and width [rad] of the angular span of each segment ``a b`` (columns) seen from
    each apex (rows): a segment not through the apex spans less than pi."""
    ang_a = np.arctan2(a[None, :, 1] - apex[:, None, 1], a[None, :, 0] - apex[:, None, 0])
    ang_b = np.arctan2(b[None, :, 1] - apex[:, None, 1], b[None, :, 0] - apex[:, None, 0])
    width = np.mod(ang_b - ang_a, TWO_PI)
    flip = width > math.pi
    start = np.where(flip, ang_b, ang_a)
    width = np.where(flip, TWO_PI - width, width)
    return start, width


def _first_per_group(group: np.ndarray, value: np.ndarray, n: int) -> np.ndarray:
    """For each group ``0..n-1``, the row with the smallest value, the first such row on a
    tie (-1 for an empty group). No value may be NaN.

    Two unbuffered minimum reductions instead of a sort: the rows need no order (a stable
    sort by group and value, as before, picks the same row), and sorting was the slowest step
    of a sweep's ray casts.
    """
    rows = len(group)
    if rows == 0:
        return np.full(n, -1, dtype=np.int64)
    best = np.full(n, np.inf)
    np.minimum.at(best, group, value)
    tied = np.flatnonzero(value == best[group])
    first = np.full(n, rows, dtype=np.int64)
    np.minimum.at(first, group[tied], tied)
    return np.where(first < rows, first, -1)

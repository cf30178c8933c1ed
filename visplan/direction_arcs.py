"""Directions and arcs of directions around a point: free, pass-through and material arcs.

An *arc* ``(lo, hi)`` is the set of directions counter-clockwise from ``lo`` to ``hi`` [rad],
seen from one point (a vertex of the environment or of the target, or a placement). These are
the sets an angular sweep of the paper's section 3.2.1 runs over: the free arcs at a vertex
(the complement of the material wedges that meet there), the arcs in which a line can graze a
pass-through vertex, the half-planes of edges; and the exact ``mod 2 pi`` and point directions
that :mod:`visplan.angular_sweep` sorts its events by.

Frames and units: world frame, metres, radians.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "ANGLE_EPS",
    "TWO_PI",
    "beside",
    "clip_arcs",
    "free_arcs",
    "half_plane",
    "intersect_arcs",
    "mod_two_pi",
    "outside_arc",
    "pass_through_arcs",
    "ring_wedges",
    "wedge",
]

TWO_PI = 2.0 * math.pi
ANGLE_EPS = 1e-12


# -- arcs of directions -----------------------------------------------------------------------


# The arc helpers work on short Python lists of floats: a vertex has a handful of arcs, where
# numpy's per-call overhead dominated. Python's float ``%`` is numpy's ``mod`` (fmod, then the
# divisor's sign), so the arcs are the same floats as the array version's.


def _in_arcs(theta: list[float], arcs: list[tuple[float, float]]) -> list[bool]:
    """Whether each angle lies strictly inside one of the arcs ``(lo, hi)`` [rad]."""
    return [any((t - lo) % TWO_PI < hi - lo for lo, hi in arcs) for t in theta]


def _arcs_from_mask(cuts: list[float], keep: list[bool]) -> list[tuple[float, float]]:
    """Merge the circular pieces ``[cuts[i], cuts[i+1]]`` (last wraps) kept by ``keep``."""
    k = len(cuts)
    if k == 0:
        return []
    if all(keep):
        return [(cuts[0], cuts[0] + TWO_PI)]
    ends = [*cuts[1:], cuts[0] + TWO_PI]
    arcs: list[tuple[float, float]] = []
    # Start the scan just after a dropped piece so that runs never wrap inside the loop.
    start = keep.index(False) + 1
    cur: list[float] | None = None
    for step in range(k):
        i = (start + step) % k
        lo = cuts[i] + (TWO_PI if i < start else 0.0)
        hi = ends[i] + (TWO_PI if i < start else 0.0)
        if keep[i]:
            if cur is None:
                cur = [lo, hi]
            else:
                cur[1] = hi
        elif cur is not None:
            arcs.append((cur[0], cur[1]))
            cur = None
    if cur is not None:
        arcs.append((cur[0], cur[1]))
    return [(math.remainder(lo, TWO_PI), math.remainder(lo, TWO_PI) + hi - lo) for lo, hi in arcs]


def _cuts(angles: list[float]) -> list[float]:
    """The distinct angles in ``[0, 2 pi)``, sorted (``[0.0]`` for none)."""
    if not angles:
        return [0.0]
    return sorted({float(a) % TWO_PI for a in angles})


def _mids(cuts: list[float]) -> list[float]:
    ends = [*cuts[1:], cuts[0] + TWO_PI]
    return [0.5 * (c + e) for c, e in zip(cuts, ends, strict=True)]


def free_arcs(blocked: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The complement of a union of open arcs, as closed arcs."""
    if not blocked:
        return [(-math.pi, math.pi)]
    cuts = _cuts([a for arc in blocked for a in arc])
    keep = [not inside for inside in _in_arcs(_mids(cuts), blocked)]
    return _arcs_from_mask(cuts, keep)


def pass_through_arcs(free: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Directions ``theta`` with both ``theta`` and ``theta + pi`` in the *same* free arc.

    A line through the apex whose two halves lie in different free arcs passes between two
    pieces of blocking material that touch at the apex (a pinch point, where obstacles, or an
    obstacle and the wall, meet at a corner): it is blocked, as a user drawing touching
    obstacles expects. Within one free arc of width ``f > pi`` starting at ``a`` the line can
    graze the apex: ``[a, a + f - pi]`` and ``[a + pi, a + f]``.

    Examples
    --------
    >>> [tuple(round(x, 3) for x in arc) for arc in pass_through_arcs([(0.0, 4.0)])]
    [(0.0, 0.858), (3.142, 4.0)]
    >>> pass_through_arcs([(0.5, 2.5), (3.6, 5.6)])  # two wedges of a pinch point
    []
    """
    out: list[tuple[float, float]] = []
    for lo, hi in free:
        spare = hi - lo - math.pi
        if spare >= TWO_PI - math.pi - ANGLE_EPS:
            return [(lo, lo + math.pi), (lo + math.pi, lo + TWO_PI)]  # no material at all
        if spare > ANGLE_EPS:
            for start in (lo, lo + math.pi):
                a = math.remainder(start, TWO_PI)
                out.append((a, a + spare))
    return out


def beside(
    free: list[tuple[float, float]], material: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    """The free arcs that share an end with one of the ``material`` arcs.

    At a point of a body's boundary, these are the directions a sight line from the body can
    leave in without passing between two pieces of material that touch at the point (a pinch
    point: see :func:`pass_through_arcs`).

    Examples
    --------
    >>> beside([(0.5, 2.5), (3.6, 5.6)], [(2.5, 3.6)])  # both wedges border the body
    [(0.5, 2.5), (3.6, 5.6)]
    >>> beside([(0.5, 2.5), (3.6, 5.6)], [(5.6, 6.5)])  # the body fills one wedge of a pinch
    [(3.6, 5.6)]
    """

    def meets(x: float, y: float) -> bool:
        return abs(math.remainder(x - y, TWO_PI)) <= ANGLE_EPS * 1e3

    return [
        (lo, hi)
        for lo, hi in free
        if any(meets(lo, m_hi) or meets(hi, m_lo) for m_lo, m_hi in material)
    ]


def intersect_arcs(
    a: list[tuple[float, float]], b: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    """The common directions of two unions of arcs."""
    if not a or not b:
        return []
    cuts = _cuts([x for arc in (*a, *b) for x in arc])
    mids = _mids(cuts)
    keep = [x and y for x, y in zip(_in_arcs(mids, a), _in_arcs(mids, b), strict=True)]
    return _arcs_from_mask(cuts, keep)


def wedge(v: np.ndarray, incoming: np.ndarray, outgoing: np.ndarray) -> tuple[float, float]:
    """The material wedge at a ring vertex ``v`` (material on the left of both edges)."""
    lo = math.atan2(*(outgoing[1] - outgoing[0])[::-1])
    back = incoming[0] - incoming[1]
    hi = math.atan2(back[1], back[0])
    width = (hi - lo) % TWO_PI
    return (lo, lo + width)


def ring_wedges(ring: np.ndarray) -> list[tuple[float, float]]:
    """:func:`wedge` at every vertex of a ring ``(m, 2)`` [m] (its edges ``ring[k]`` to
    ``ring[k + 1]``, closing round), in plain floats: the same operations on the same numbers,
    so the same arcs [rad], without a numpy call per vertex."""
    pts = ring.tolist()
    m = len(pts)
    out = []
    for k in range(m):
        x0, y0 = pts[k - 1]
        x1, y1 = pts[k]
        x2, y2 = pts[(k + 1) % m]
        lo = math.atan2(y2 - y1, x2 - x1)
        hi = math.atan2(y0 - y1, x0 - x1)
        out.append((lo, lo + (hi - lo) % TWO_PI))
    return out


def half_plane(seg: np.ndarray) -> tuple[float, float]:
    """The directions into the left side of a segment (its material side)."""
    lo = math.atan2(*(seg[1] - seg[0])[::-1])
    return (lo, lo + math.pi)


def clip_arcs(
    owner: np.ndarray, lo: np.ndarray, hi: np.ndarray, s0: np.ndarray, s1: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The intersections of arcs ``[lo, hi]`` with arcs ``[s0, s1]``, row by row.

    Both are arcs of width at most ``2 pi``; their intersection has up to two pieces. Returns
    ``(row, lo, hi)`` of the non-empty pieces, ``row`` indexing the inputs.
    """
    wa = hi - lo
    ws = s1 - s0
    full_a = wa >= TWO_PI - ANGLE_EPS
    full_s = ws >= TWO_PI - ANGLE_EPS
    rows, los, his = [], [], []
    # Piece starting where S starts (S's start inside A).
    d1 = np.mod(s0 - lo, TWO_PI)
    start1 = lo + d1
    end1 = np.minimum(lo + wa, start1 + ws)
    ok1 = (d1 < wa) & ~full_a & ~full_s
    # Piece starting where A starts (A's start inside S), unless both start together.
    d2 = np.mod(lo - s0, TWO_PI)
    end2 = np.minimum(lo + wa, lo + ws - d2)
    ok2 = (d2 < ws) & (d1 > 0.0) & ~full_a & ~full_s
    for ok, a0, a1 in ((ok1, start1, end1), (ok2, lo, end2)):
        ok = ok & (a1 - a0 > ANGLE_EPS)
        rows.append(np.flatnonzero(ok))
        los.append(a0[ok])
        his.append(a1[ok])
    # A full circle meets S in S (and the other way round).
    fa = full_a & ~full_s
    rows.append(np.flatnonzero(fa))
    los.append(s0[fa])
    his.append(s1[fa])
    fs = full_s
    rows.append(np.flatnonzero(fs))
    los.append(lo[fs])
    his.append(hi[fs])
    row = np.concatenate(rows)
    out_lo = np.concatenate(los)
    out_hi = np.concatenate(his)
    order = np.lexsort((out_lo, owner[row]))
    return row[order], out_lo[order], out_hi[order]


#: Below this many elements numpy's ``mod`` is faster than :func:`mod_two_pi`'s fast path.
_MOD_FAST = 800


def mod_two_pi(x: np.ndarray) -> np.ndarray:
    """``np.mod(x, TWO_PI)`` [rad], bit for bit, faster on large arrays.

    numpy's float ``mod`` is C's ``fmod`` followed by adding the divisor when the remainder is
    negative (and ``+0.0`` for a zero remainder). For ``x`` in ``[-4 pi, 4 pi)`` the ``fmod``
    is ``x``, ``x - 2 pi`` or ``x + 2 pi``, exactly (Sterbenz's lemma: a difference of two
    floats within a factor of two of each other is exact), so the result is that, plus
    ``2 pi`` if negative: the same operations as numpy's on the same floats. ``+ 0.0`` turns
    a zero remainder's ``-0.0`` into numpy's ``+0.0``. Anything outside that range (or NaN)
    goes to ``np.mod``; so do small arrays, where ``np.mod`` is faster.
    """
    if x.size < _MOD_FAST:
        return np.mod(x, TWO_PI)
    lo, hi = x.min(), x.max()
    if not (lo >= -2.0 * TWO_PI and hi < 2.0 * TWO_PI):
        return np.mod(x, TWO_PI)
    if lo < -TWO_PI:
        x = np.where(x < -TWO_PI, x + TWO_PI, x)  # fmod's exact result below -2 pi
    return np.where(x >= TWO_PI, x - TWO_PI, np.where(x < 0.0, x + TWO_PI, x)) + 0.0


def _directions(apex: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Direction [rad] from each apex (rows, ``(n, 2)``) to each point (``(m, 2)``), apex-major,
    ``(n * m,)``: ``arctan2`` of the same differences as ``np.tile``-ing the points and
    ``np.repeat``-ing the apexes would give, on a contiguous array, so the same floats."""
    dy = points[None, :, 1] - apex[:, None, 1]
    dx = points[None, :, 0] - apex[:, None, 0]
    return np.arctan2(dy, dx).reshape(-1)


def outside_arc(lo: float, hi: float) -> list[tuple[float, float]]:
    """:func:`free_arcs` of ``[(lo, hi)]`` for one open arc, in plain floats: the same
    operations in the same order, so the same numbers, without the numpy calls (about a tenth
    of a sweep at a target with few vertices).

    Examples
    --------
    >>> outside_arc(0.0, 1.0) == free_arcs([(0.0, 1.0)])
    True
    """
    a, b = lo % TWO_PI, hi % TWO_PI
    cuts = [a] if a == b else sorted((a, b))
    ends = [*cuts[1:], cuts[0] + TWO_PI]
    width = hi - lo
    keep = [not ((0.5 * (c + e) - lo) % TWO_PI < width) for c, e in zip(cuts, ends, strict=True)]
    return _arcs_from_mask(cuts, keep)

"""The arc helpers of :mod:`visplan.direction_arcs` on plain float lists, against the numpy ones.

``free_arcs`` and ``intersect_arcs`` (the free directions at a vertex, and their common part
with a half-plane or an end arc) now cut, test and merge arcs with Python floats instead of
small numpy arrays. The oracle below is the array implementation they replaced, kept here
verbatim: on random unions of arcs (wrapping round, nested, sharing ends, repeated, tiny, a
full circle, negative and large angles) both must give the same arcs, float for float.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from visplan.direction_arcs import TWO_PI, free_arcs, intersect_arcs

# -- the array implementation, as it was ------------------------------------------------------


def _in_arcs_np(theta: np.ndarray, arcs: list[tuple[float, float]]) -> np.ndarray:
    out = np.zeros(theta.shape, dtype=bool)
    for lo, hi in arcs:
        rel = np.mod(theta - lo, TWO_PI)
        out |= rel < hi - lo
    return out


def _arcs_from_mask_np(cuts: np.ndarray, keep: np.ndarray) -> list[tuple[float, float]]:
    k = len(cuts)
    if k == 0:
        return []
    if keep.all():
        return [(float(cuts[0]), float(cuts[0]) + TWO_PI)]
    ends = np.append(cuts[1:], cuts[0] + TWO_PI)
    arcs: list[tuple[float, float]] = []
    start = int(np.flatnonzero(~keep)[0]) + 1
    cur: list[float] | None = None
    for step in range(k):
        i = (start + step) % k
        lo = float(cuts[i]) + (TWO_PI if i < start else 0.0)
        hi = float(ends[i]) + (TWO_PI if i < start else 0.0)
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


def _cuts_np(angles: list[float]) -> np.ndarray:
    if not angles:
        return np.array([0.0])
    return np.unique(np.mod(np.asarray(angles, dtype=float), TWO_PI))


def _mids_np(cuts: np.ndarray) -> np.ndarray:
    ends = np.append(cuts[1:], cuts[0] + TWO_PI)
    return 0.5 * (cuts + ends)


def free_arcs_np(blocked: list[tuple[float, float]]) -> list[tuple[float, float]]:
    if not blocked:
        return [(-math.pi, math.pi)]
    cuts = _cuts_np([a for arc in blocked for a in arc])
    keep = ~_in_arcs_np(_mids_np(cuts), blocked)
    return _arcs_from_mask_np(cuts, keep)


def intersect_arcs_np(
    a: list[tuple[float, float]], b: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    if not a or not b:
        return []
    cuts = _cuts_np([x for arc in (*a, *b) for x in arc])
    mids = _mids_np(cuts)
    return _arcs_from_mask_np(cuts, _in_arcs_np(mids, a) & _in_arcs_np(mids, b))


# -- random unions of arcs --------------------------------------------------------------------


def _arcs(rng: np.random.Generator, pool: list[float]) -> list[tuple[float, float]]:
    out = []
    for _ in range(int(rng.integers(0, 5))):
        kind = rng.integers(0, 6)
        lo = float(rng.choice(pool)) if kind < 2 and pool else float(rng.uniform(-7.0, 7.0))
        if kind == 2:
            lo = float(rng.uniform(-1e3, 1e3))
        width = {
            0: float(rng.uniform(0.0, math.pi)),
            1: float(rng.choice(pool)) - lo if pool else 1.0,  # ends shared with another arc
            2: float(rng.uniform(0.0, TWO_PI)),
            3: 1e-13,
            4: TWO_PI,
            5: math.pi,
        }[int(kind)]
        if width < 0.0:
            width += TWO_PI
        out.append((lo, lo + width))
        pool.extend([lo, lo + width])
    if out and rng.random() < 0.2:
        out.append(out[0])  # repeated
    return out


def _same(x: list[tuple[float, float]], y: list[tuple[float, float]]) -> bool:
    return len(x) == len(y) and all(
        np.float64(a).tobytes() == np.float64(b).tobytes()
        for p, q in zip(x, y, strict=True)
        for a, b in zip(p, q, strict=True)
    )


@pytest.mark.parametrize("seed", range(10))
def test_free_and_common_arcs_are_those_of_the_array_version(seed: int) -> None:
    rng = np.random.default_rng(seed)
    nonempty = 0
    for _ in range(400):
        pool: list[float] = []
        a = _arcs(rng, pool)
        b = _arcs(rng, pool)
        fa = free_arcs(a)
        assert _same(fa, free_arcs_np(a)), a
        got = intersect_arcs(a, b)
        assert _same(got, intersect_arcs_np(a, b)), (a, b)
        assert _same(intersect_arcs(fa, b), intersect_arcs_np(free_arcs_np(a), b)), (a, b)
        nonempty += bool(got) and len(got) < 3
    assert nonempty > 100  # the comparison is not vacuous


def test_known_arcs() -> None:
    assert free_arcs([]) == [(-math.pi, math.pi)]
    # The complement of (0, 1) starts at 1 and ends at 2 pi.
    assert free_arcs([(0.0, 1.0)]) == [(1.0, TWO_PI)]
    assert intersect_arcs([(0.0, 2.0)], [(1.0, 3.0)]) == [(1.0, 2.0)]
    assert intersect_arcs([(0.0, 1.0)], [(2.0, 3.0)]) == []
    # Across the wrap: (5, 7) holds all of (-1, 0.5) = (2 pi - 1, 2 pi) and (0, 0.5).
    got = intersect_arcs([(5.0, 7.0)], [(-1.0, 0.5)])
    assert len(got) == 1 and got[0] == pytest.approx((-1.0, 0.5), abs=1e-15)
    got = intersect_arcs([(5.0, 7.0)], [(-2.0, 0.0)])  # (2 pi - 2, 2 pi): only from 5 on
    assert len(got) == 1 and got[0] == pytest.approx((5.0 - TWO_PI, 0.0), abs=1e-15)

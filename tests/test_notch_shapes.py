"""A certified cell's notch rectangles and walls built in one call, against one by one (paper 5.2).

``edr_notches._build_shapes`` makes every notch's rectangle and its three walls with one
``shapely.polygons`` call before :func:`visplan.edr_notches._carve` uses them. Checked here, on
random targets' edges and random notch boxes (thin walls, negative depths, edges in every
direction): each polygon has the WKB (every float's bits) of the one ``Notch._rect`` builds
alone, from the corners written out here as ``e.a + s * e.u + t * e.n`` coordinate by coordinate;
and a notch whose rectangle is already cached keeps it.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

import visplan.edr_notches as en
from visplan.edr_overlap import target_edges
from visplan.testing import random_polygon


def _by_hand(e, s0: float, s1: float, t0: float, t1: float) -> Polygon:  # type: ignore[no-untyped-def]
    ax, ay = float(e.a[0]), float(e.a[1])
    ux, uy = float(e.u[0]), float(e.u[1])
    nx, ny = float(e.n[0]), float(e.n[1])
    pts = [
        (ax + s * ux + t * nx, ay + s * uy + t * ny)
        for s, t in ((s0, t0), (s1, t0), (s1, t1), (s0, t1))
    ]
    return Polygon(pts)


@pytest.mark.parametrize("seed", range(6))
def test_built_shapes_are_the_rectangles_one_by_one(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(20):
        a = random_polygon(
            rng,
            (0.0, 0.0),
            rng.uniform(0.1, 2.0),
            int(rng.integers(3, 8)),
            convex=bool(rng.random() < 0.5),
        )
        if not a.is_valid:
            continue
        notches = []
        for e in target_edges(a):
            c0 = rng.uniform(0.0, 0.4) * e.length
            c1 = c0 + rng.uniform(1e-6, 0.5) * e.length
            h0 = rng.uniform(-0.3, 0.3)
            h1 = h0 + rng.uniform(0.0, 0.2)
            notches.append(en.Notch(e, c0, c1, h0, h1, rng.uniform(1e-6, 1e-2) * e.length))
        en._build_shapes(notches)
        for n in notches:
            w = n.wall / 16.0
            want = [
                _by_hand(n.e, n.c0, n.c1, n.h0, n.h1 + n.wall),
                _by_hand(n.e, n.c0 - w, n.c0, n.h0, n.h1),
                _by_hand(n.e, n.c1, n.c1 + w, n.h0, n.h1),
                _by_hand(n.e, n.c0, n.c1, n.h0 - w, n.h0),
            ]
            got = [n.rect, *n.walls]
            assert [shapely.to_wkb(g) for g in got] == [shapely.to_wkb(g) for g in want]
            # And as the cached properties alone would have made them.
            fresh = en.Notch(n.e, n.c0, n.c1, n.h0, n.h1, n.wall)
            assert shapely.to_wkb(fresh.rect) == shapely.to_wkb(n.rect)
            assert [shapely.to_wkb(x) for x in fresh.walls] == [shapely.to_wkb(x) for x in n.walls]


def test_a_cached_rectangle_is_kept() -> None:
    e = target_edges(Polygon([(0, 0), (1, 0), (1, 1), (0, 1)]))[0]
    n = en.Notch(e, 0.2, 0.8, 0.0, 0.1, 1e-3)
    first = n.rect
    en._build_shapes([n, en.Notch(e, 0.1, 0.3, 0.0, 0.1, 1e-3)])
    assert n.rect is first
    assert len(n.walls) == 3

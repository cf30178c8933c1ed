"""Convex Minkowski sums as hulls of vertex sums, and EDR's certified cells built on them.

:func:`visplan.minkowski.convex_sum` replaces, for convex inputs, the union of translates and
edge-pair parallelograms of :func:`visplan.minkowski.minkowski_sum` and
:func:`visplan.minkowski.segment_sum`; :func:`visplan.edr_notches.certified_cell` uses it for
the target swept over a cell and for the overlap sets when the target and the other region
are convex. Checked here:

* ``convex_sum`` against ``minkowski_sum`` / ``segment_sum`` (an independent construction:
  pieces and a GEOS union) on random convex polygons, with collinear vertices, thin ones,
  triangles, a segment parallel to an edge, a single point; and degenerate sums (segment plus
  parallel segment, point plus point) against hand-made answers;
* ``certified_cell`` with the hulls against the same cell with the general sums (forced), on
  random scenes: the same outcome (split or not, certified or not) and regions within 1e-9 m^2
  (symmetric difference) and 1e-9 m (Hausdorff, as mutual containment in the other grown by
  1e-9 m), a target touching a wall and a non-convex failure region (which must keep the
  general overlap sets) included;
* ``edr_placements`` end to end, hulls against general sums, on the small room;
* the vectorised ``Overlap.pieces`` against the one-edge-at-a-time loop it replaced, and the
  plain-float ``Notch._rect`` against the array expression it replaced (byte for byte).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box

import visplan
import visplan.edr as edr
import visplan.edr_overlap as edr_overlap
from visplan.convex_pieces import is_convex
from visplan.edr_notches import certified_cell
from visplan.edr_overlap import Overlap
from visplan.minkowski import convex_sum, minkowski_sum, segment_sum
from visplan.testing import random_polygon


def _ring(p: Polygon) -> np.ndarray:
    return np.asarray(p.exterior.coords, dtype=float)[:-1]


def _with_collinear(p: Polygon, rng: np.random.Generator) -> Polygon:
    """``p`` with points inserted on some of its edges (straight angles)."""
    c = _ring(p)
    out = []
    for a, b in zip(c, np.roll(c, -1, axis=0), strict=True):
        out.append(a)
        if rng.random() < 0.5:
            out.append(a + rng.uniform(0.2, 0.8) * (b - a))
    return Polygon(out)


def _random_convex(rng: np.random.Generator, kind: int) -> Polygon:
    centre = tuple(rng.uniform(-5.0, 5.0, 2))
    p = random_polygon(rng, centre, rng.uniform(0.05, 1.0), int(rng.integers(3, 12)))
    if kind == 1:
        p = _with_collinear(p, rng)
    elif kind == 2:  # thin
        p = affinity.scale(p, 1.0, 0.01, origin=p.centroid)
        p = affinity.rotate(p, float(rng.uniform(0, 180)), origin=p.centroid)
    elif kind >= 3:  # a rectangle, axis-aligned (the grid's cells); exactly collinear points
        x, y = centre
        w, h = rng.uniform(0.05, 1.0, 2)
        p = box(x, y, x + w, y + h)
        if kind == 4:
            p = _with_collinear(p, rng)
    return p


def within_hausdorff(a: shapely.Geometry, b: shapely.Geometry, eps: float) -> bool:
    """Whether the Hausdorff distance between the regions is at most ``eps`` [m]: each lies in
    the other grown by ``eps`` (a buffer's chords lie inside the true dilation, so a pass
    proves it). GEOS's discrete ``hausdorff_distance`` is no oracle here: on thin polygons
    whose vertices all lie on each other's boundary it reported 1.8e-4 m."""
    if a.is_empty or b.is_empty:
        return a.is_empty and b.is_empty
    return bool(b.buffer(eps).covers(a) and a.buffer(eps).covers(b))


def _close(a: shapely.Geometry, b: shapely.Geometry, scale: float) -> tuple[float, bool]:
    return a.symmetric_difference(b).area / scale**2, within_hausdorff(a, b, 1e-12 * scale)


@pytest.mark.parametrize("seed", range(12))
def test_convex_sum_is_the_minkowski_sum_of_convex_polygons(seed: int) -> None:
    rng = np.random.default_rng(seed)
    tested = 0
    for _ in range(30):
        a = _random_convex(rng, int(rng.integers(0, 5)))
        b = _random_convex(rng, int(rng.integers(0, 5)))
        if not (is_convex(a) and is_convex(b)):
            continue  # a point put on an edge can round to a reflex vertex: not for the hull
        tested += 1
        hull = convex_sum(_ring(a), _ring(b))
        general = minkowski_sum(a, b)
        assert isinstance(hull, Polygon) and hull.is_valid and not hull.interiors
        scale = max(math.sqrt(general.area), 1e-3)
        sym, haus = _close(hull, general, scale)
        assert sym < 1e-12 and haus, (seed, sym)
        # No vertex beyond the sums of the two polygons' vertices.
        assert len(hull.exterior.coords) - 1 <= len(_ring(a)) + len(_ring(b))
    assert tested >= 15


@pytest.mark.parametrize("seed", range(8))
def test_convex_sum_of_a_segment_is_segment_sum(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for k in range(20):
        z = _random_convex(rng, int(rng.integers(0, 5)))
        if not is_convex(z):
            continue
        c = _ring(z)
        if k % 3 == 0:
            # Parallel to an edge of z: collinear edges in the pieces.
            i = int(rng.integers(0, len(c)))
            d = np.roll(c, -1, axis=0)[i] - c[i]
            p0 = rng.uniform(-1.0, 1.0, 2)
            seg = np.stack([p0, p0 + rng.uniform(-2.0, 2.0) * d])
        else:
            seg = rng.uniform(-1.0, 1.0, (2, 2))
        hull = convex_sum(seg, c)
        general = segment_sum(seg[0], seg[1], z)
        scale = max(math.sqrt(general.area), 1e-3)
        sym, haus = _close(hull, general, scale)
        assert sym < 1e-12 and haus, (seed, k, sym)


def test_convex_sum_known_and_degenerate_answers() -> None:
    sq = _ring(box(-1, -1, 1, 1))
    assert (
        convex_sum(sq, _ring(box(0, 0, 0.5, 0.5)))
        .normalize()
        .equals_exact(box(-1, -1, 1.5, 1.5).normalize(), 0.0)
    )
    # A point: the polygon moved there, exactly.
    moved = convex_sum(np.array([[0.25, -0.5]]), sq)
    assert moved.normalize().equals_exact(box(-0.75, -1.5, 1.25, 0.5).normalize(), 0.0)
    # A segment plus a parallel one is a segment; two points a point.
    s = convex_sum(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[2.0, 1.0], [2.5, 1.0]]))
    assert isinstance(s, LineString) and s.equals(LineString([(2, 1), (3.5, 1)]))
    pt = convex_sum(np.array([[1.0, 2.0]]), np.array([[0.5, 0.5]]))
    assert isinstance(pt, Point) and (pt.x, pt.y) == (1.5, 2.5)
    # A triangle plus its reflection: the hexagon of their difference body.
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    hexagon = convex_sum(tri, -tri)
    assert hexagon.area == pytest.approx(3.0, abs=1e-15)
    assert len(hexagon.exterior.coords) - 1 == 6


# -- certified cells with hulls against the general sums ----------------------------------------


def _room() -> visplan.Environment:
    return visplan.Environment(
        [[0, 0], [6, 0], [6, 4], [0, 4]],
        [box(1.5, 1.0, 2.0, 1.6), box(2.2, 2.6, 2.6, 3.4), box(4.6, 0.4, 5.2, 1.0)],
    )


def _scene(seed: int) -> tuple[visplan.Environment, Polygon, Polygon, Polygon]:
    """A convex target (sometimes with collinear vertices), a goal and a failure region
    stacked one above the other so that parallel edges overlap; some goals are L-shaped (their
    cells include triangles), some failures non-convex, one goal touches the east wall."""
    rng = np.random.default_rng(seed)
    env = _room()
    r = rng.uniform(0.1, 0.2)
    a = random_polygon(rng, (0.0, 0.0), r, int(rng.integers(3, 7)))
    if seed % 3 == 1:
        a = _with_collinear(a, rng)
    if seed % 4 == 2:
        a = box(-r, -r, r, r)  # parallel edges on both sides: overlaps on two of them
    w, h = rng.uniform(0.2, 0.4), rng.uniform(0.2, 0.35)
    # Some goals put the target, swept through them, against the wall x = 6.
    x0 = 6.0 - a.bounds[2] - w if seed % 5 == 4 else rng.uniform(3.2, 4.2)
    y0 = rng.uniform(1.3, 1.6)
    g: Polygon = box(x0, y0, x0 + w, y0 + h)
    if seed % 3 == 2:
        g = Polygon([(x0, y0), (x0 + w, y0), (x0 + w, y0 + h / 2), (x0 + w / 2, y0 + h / 2),
                     (x0 + w / 2, y0 + h), (x0, y0 + h)])  # fmt: skip
    gap = rng.uniform(0.0, 0.1)
    y1 = y0 + h + gap
    hh: Polygon = box(x0, y1, x0 + w, y1 + h)
    if seed % 2 == 1:
        hh = Polygon([(x0, y1), (x0 + w, y1), (x0 + w, y1 + h), (x0 + w / 2, y1 + h / 3),
                      (x0, y1 + h)])  # fmt: skip
    return env, a, g, hh


def _cells_both_ways(seed: int) -> list[tuple[tuple, tuple, bool]]:
    env, a, g, hh = _scene(seed)
    pb = edr._problem(env, a, g, hh, 0.1, edr.ANGLE_TOLERANCE)
    out = []
    for ov, place in ((Overlap(pb.edges, pb.parallel, pb.h, pb.tol), pb.g),
                      (Overlap(pb.edges, pb.parallel, pb.g, pb.tol), pb.h)):  # fmt: skip
        assert place.poly is not None
        cells, _ = edr._cells(place.poly, 0.1, place.what)
        convex = pb.a.convex_hull.area - pb.a.area <= 1e-9 * pb.a.area
        strictly = is_convex(pb.a)  # as edr._side decides
        general = Overlap(pb.edges, pb.parallel, ov.other, pb.tol)
        general.other_convex = False
        for cell in cells:
            for refine in (True, False):
                fast = certified_cell(
                    env, pb.a, convex, pb.edges, ov, cell, pb.tol, refine, strictly_convex=strictly
                )
                slow = certified_cell(
                    env, pb.a, convex, pb.edges, general, cell, pb.tol, refine,
                    strictly_convex=False,
                )  # fmt: skip
                out.append((fast, slow, strictly or ov.other_convex))
    return out


@pytest.mark.parametrize("seed", range(10))
def test_certified_cells_with_hulls_are_those_with_general_sums(seed: int) -> None:
    results = _cells_both_ways(seed)
    certified = 0
    assert any(hulls for _, _, hulls in results)  # the hulls are used on this scene
    for (r_fast, split_fast), (r_slow, split_slow), _ in results:
        assert split_fast == split_slow
        assert (r_fast is None) == (r_slow is None)
        if r_fast is None:
            continue
        certified += 1
        assert isinstance(r_slow, shapely.Geometry)
        sym = r_fast.symmetric_difference(r_slow).area
        assert sym < 1e-9 and within_hausdorff(r_fast, r_slow, 1e-9), (seed, sym)
    assert certified > 0  # the comparison is not vacuous


def test_non_convex_failure_keeps_the_general_overlap_sets() -> None:
    env, a, g, hh = _scene(1)
    assert not is_convex(hh)
    pb = edr._problem(env, a, g, hh, 0.1, edr.ANGLE_TOLERANCE)
    assert not Overlap(pb.edges, pb.parallel, pb.h, pb.tol).other_convex
    assert Overlap(pb.edges, pb.parallel, pb.g, pb.tol).other_convex


def test_edr_placements_with_hulls_are_those_with_general_sums(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    env = _room()
    a = Polygon([[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]])
    g, hh = box(3.6, 1.6, 4.0, 2.0), box(3.6, 2.1, 4.0, 2.5)
    fast = visplan.edr_placements(env, a, g, hh, resolution=0.1)
    monkeypatch.setattr(edr, "is_convex", lambda p: False)
    monkeypatch.setattr(edr_overlap, "is_convex", lambda p: False)
    slow = visplan.edr_placements(env, a, g, hh, resolution=0.1)
    assert fast.recognizable.area > 1.0
    for x, y in (
        (fast.recognizable, slow.recognizable),
        (fast.recognizable_outer, slow.recognizable_outer),
        (fast.confusable, slow.confusable),
    ):
        assert x.symmetric_difference(y).area < 1e-9
        assert within_hausdorff(x, y, 1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_overlap_pieces_are_those_of_one_edge_at_a_time(seed: int) -> None:
    # Overlap.pieces cuts every edge of A_q with its overlap set in one vectorised call; the
    # oracle cuts them one by one with the scalar method, as the loop it replaced did.
    env, a, g, hh = _scene(seed)
    pb = edr._problem(env, a, g, hh, 0.1, edr.ANGLE_TOLERANCE)
    rng = np.random.default_rng(seed)
    for ov, place in ((Overlap(pb.edges, pb.parallel, pb.h, pb.tol), g),
                      (Overlap(pb.edges, pb.parallel, pb.g, pb.tol), hh)):  # fmt: skip
        x0, y0, x1, y1 = place.bounds
        qs = [np.asarray(c, dtype=float) for c in place.exterior.coords[:-1]]
        qs += [rng.uniform([x0, y0], [x1, y1]) for _ in range(6)]
        for q in qs:
            expected = []
            for i, e in enumerate(pb.edges):
                line = LineString([e.a + q, e.b + q])
                bad = edr_overlap.line_intervals(e.a + q, e.u, line.intersection(ov.grown(i)))
                expected.append(edr_overlap.good_intervals(bad, e.length, pb.tol))
            assert ov.pieces(q) == expected


def test_notch_rectangles_are_the_array_formula_float_for_float() -> None:
    # Notch._rect computes its corners in plain floats; the oracle is the array expression it
    # replaced, e.a + s * e.u + t * e.n, compared byte for byte (WKB), with offsets given as
    # Python floats and as numpy scalars.
    from visplan.edr_notches import Notch
    from visplan.edr_overlap import target_edges

    rng = np.random.default_rng(3)
    for _ in range(100):
        centre = tuple(rng.uniform(-5.0, 5.0, 2))
        a = random_polygon(rng, centre, rng.uniform(0.05, 1.0), int(rng.integers(3, 9)))
        for e in target_edges(a):
            s0, s1, t0, t1 = (
                np.float64(x) if rng.random() < 0.5 else float(x) for x in rng.uniform(-1, 1, 4)
            )
            corners = [(s0, t0), (s1, t0), (s1, t1), (s0, t1)]
            expected = Polygon([e.a + s * e.u + t * e.n for s, t in corners])
            got = Notch(e, 0.0, 1.0, 0.0, 1.0, 0.01)._rect(s0, s1, t0, t1)
            assert shapely.to_wkb(got) == shapely.to_wkb(expected)

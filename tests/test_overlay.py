"""Unions that lose nothing and intersections that stay bounded (visplan.overlay)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from random_scenes import random_scene
from shapely.geometry import Polygon, box

import visplan
from visplan import overlay


def _union_losing(real, sliver):  # type: ignore[no-untyped-def]
    """A stand-in for GEOS's cascaded union that loses a sliver, as ``union_all`` lost a
    1.6e-4 m^2 piece about 1 mm high along a target edge (a pairwise union kept it)."""

    def union_all(geoms, *args, **kwargs):  # type: ignore[no-untyped-def]
        arr = np.asarray(geoms, dtype=object).reshape(-1)
        out = real(arr, *args, **kwargs)
        return out.difference(sliver) if len(arr) > 20 else out

    return union_all


@pytest.mark.parametrize("seed", range(4))
def test_a_sliver_lost_by_the_cascaded_union_is_put_back(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    env, target = random_scene(seed)
    exact = visplan.partial_visibility(env, target)
    x, y = exact.representative_point().coords[0]
    sliver = box(x - 0.08, y - 0.0005, x + 0.08, y + 0.0005).intersection(exact)
    assert sliver.area > 1e-5
    monkeypatch.setattr(shapely, "union_all", _union_losing(shapely.union_all, sliver))
    region = visplan.partial_visibility(env, target)
    # By area, fan by fan: every fan, clipped to free space minus the target, lies in the
    # region (the check that caught the real defect; sampled points missed it).
    fans = visplan.visibility_triangles(env, target).fans
    keep = env.free_space.difference(target)
    lost = max(f.intersection(keep).difference(region).area for f in fans if f.is_valid)
    assert lost < 1e-9
    assert region.symmetric_difference(exact).area < 1e-9


def test_union_polygons_keeps_every_input() -> None:
    rng = np.random.default_rng(1)
    polys = [box(x, y, x + 0.3, y + 0.01) for x, y in rng.uniform(0, 5, (200, 2))]
    u = overlay.union_polygons(polys)
    assert all(p.difference(u).area < 1e-12 for p in polys)
    assert u.area == pytest.approx(shapely.union_all(polys).area)
    assert overlay.union_polygons([]).is_empty


def test_meet_is_the_intersection() -> None:
    rng = np.random.default_rng(2)
    parts = [box(0, 0, 10, 10).difference(box(*c, *(c + 0.5))) for c in rng.uniform(0, 9, (60, 2))]
    want = parts[0]
    for p in parts[1:]:
        want = want.intersection(p)
    for inner in (True, False):
        got = overlay.meet(parts, 10.0, inner=inner)
        assert got.symmetric_difference(want).area < 1e-9
    assert overlay.meet([], 1.0, inner=True).is_empty


def test_opened_is_a_subset_and_closed_a_superset() -> None:
    comb = box(0, 0, 10, 1).union(
        shapely.union_all([box(x, 1, x + 1e-5, 2) for x in np.arange(0, 10, 0.5)])
    )
    opened = overlay.opened(comb, 10.0)
    assert opened.difference(comb).area < 1e-12 and opened.area < comb.area
    gappy = box(0, 0, 10, 1).difference(box(5, 0, 5 + 1e-5, 1))
    closed = overlay.closed(gappy, 10.0)
    assert gappy.difference(closed).area < 1e-12 and closed.area > gappy.area
    assert isinstance(overlay.opened(Polygon(), 1.0), Polygon)

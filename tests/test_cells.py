"""The one cell grid of the swept bounds and EDR: cells, samples, splits, work limits."""

from __future__ import annotations

import pytest
from shapely.geometry import Polygon, box

from visplan import cells
from visplan.errors import SceneError


def test_grid_samples_keep_the_last_row_despite_rounding() -> None:
    # 0.1 + 6 * 0.1 overshoots 0.7 in floating point: the far row must still be sampled.
    g = cells.grid(box(0.1, 0.1, 0.7, 0.4), 0.1)
    assert len(g.parts) == 6 * 3
    assert len(g.samples) == 7 * 4
    assert g.samples[:, 0].max() == 0.7 and g.samples[:, 1].max() == 0.4


def test_cells_cover_the_region_and_do_not_overlap() -> None:
    ell = Polygon([(0, 0), (1, 0), (1, 0.3), (0.3, 0.3), (0.3, 1), (0, 1)])
    g = cells.grid(ell, 0.17)
    assert sum(p.area for p in g.parts) == pytest.approx(ell.area, rel=1e-12)
    for p in g.parts:
        assert ell.buffer(1e-12).covers(p)
        assert p.bounds[2] - p.bounds[0] <= 0.17 + 1e-12
    # The region's vertices are samples, and every sample is in the region.
    for x, y in list(ell.exterior.coords)[:-1]:
        assert ((g.samples[:, 0] == x) & (g.samples[:, 1] == y)).any()
    convex = [c for p in g.parts for c in cells.convex_cells(p)]
    assert sum(c.area for c in convex) == pytest.approx(ell.area, rel=1e-9)
    assert all(c.convex_hull.area == pytest.approx(c.area) for c in convex)


def test_split_in_four_keeps_the_area() -> None:
    tri = Polygon([(0, 0), (1, 0), (0, 1)])
    pieces = cells.split_in_four(tri)
    assert len(pieces) == 3  # the upper right quarter misses the triangle
    assert sum(p.area for p in pieces) == pytest.approx(tri.area)


def test_too_many_cells_are_refused_before_any_work() -> None:
    with pytest.raises(SceneError, match=r"limit of 20,000.*visplan.cells.MAX_CELLS"):
        cells.grid(box(0, 0, 1, 1), 1e-6, "goal")
    with pytest.raises(SceneError, match="goal"):
        cells.check_cell_count(box(0, 0, 1, 1), 0.005, "goal")
    cells.check_cell_count(box(0, 0, 1, 1), 0.01, "goal")  # 101 x 101 cells: allowed


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "0.1", True])
def test_bad_resolutions(bad: object) -> None:
    with pytest.raises(SceneError, match="resolution"):
        cells.check_resolution(bad)
    assert cells.check_resolution(None) is None

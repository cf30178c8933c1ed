"""Cell grids over a goal or failure region, and the sample placements at their corners.

The certified bounds of swept partial visibility (paper 3.2.2-3.2.3) and of EDR (5.2) split a
region of reference-point placements into small cells and certify each cell; their outer bounds
intersect exact regions at sampled placements. Both use this one grid: squares of side
``resolution`` aligned at the region's lower-left corner, clipped to the region, and the grid
corners inside the region together with its vertices as the samples.

The work grows with the number of cells (one exact visibility computation or more each), so it
is estimated from the region's extent before any cell is built and refused beyond
:data:`MAX_CELLS` with a message that names the limit and how to raise it.

Frames and units: world frame, metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon, box
from shapely.geometry.polygon import orient

from visplan.errors import SceneError
from visplan.geometry import polygons_of, real_number

__all__ = [
    "MAX_CELLS",
    "MAX_DEFAULT_CELLS",
    "CellBudget",
    "CellGrid",
    "check_cell_count",
    "check_resolution",
    "convex_cells",
    "default_resolution",
    "grid",
    "split_in_four",
]

#: Most cells one region may be split into (grid squares, and the squares split further when a
#: cell cannot be certified). Each cell costs at least one exact visibility computation (a few
#: milliseconds in a furnished room), so the default allows about a minute of work. Set
#: ``visplan.cells.MAX_CELLS`` higher to allow finer resolutions.
MAX_CELLS = 20_000

#: At most about this many cells with the default resolution.
MAX_DEFAULT_CELLS = 256

#: Parts of a region smaller than this fraction of its area are rounding noise, not cells.
_NOISE = 1e-12


def check_resolution(value: Any) -> float | None:
    """A validated cell size [m] (a finite number > 0), or None for the default.

    Raises
    ------
    SceneError
        A non-number, NaN, infinite, zero or negative resolution.
    """
    if value is None:
        return None
    return real_number(value, "resolution", unit="m", low=0.0, low_open=True)


def default_resolution(preferred: float, region: Polygon) -> float:
    """``preferred`` [m], made coarser so that the region gets at most about
    :data:`MAX_DEFAULT_CELLS` cells, and never finer than a quarter of its extent allows."""
    x0, y0, x1, y1 = region.bounds
    r = min(preferred, max(x1 - x0, y1 - y0) / 4.0)
    return max(r, math.sqrt(region.area / MAX_DEFAULT_CELLS), 1e-6)


def _counts(region: Polygon, r: float) -> tuple[int, int]:
    x0, y0, x1, y1 = region.bounds
    nx = max(1, math.ceil((x1 - x0) / r - 1e-9))
    ny = max(1, math.ceil((y1 - y0) / r - 1e-9))
    return nx, ny


def check_cell_count(region: Polygon, r: float, what: str) -> None:
    """SceneError if a grid of side ``r`` over ``region`` would have more than MAX_CELLS cells.

    Estimated from the bounding box before any cell is built.
    """
    x0, y0, x1, y1 = region.bounds
    n = ((x1 - x0) / r + 1.0) * ((y1 - y0) / r + 1.0)
    if n > MAX_CELLS:
        finest = math.sqrt((x1 - x0) * (y1 - y0) / MAX_CELLS)
        raise SceneError(
            f"resolution: {r:g} m would split the {what} ({x1 - x0:.3g} x {y1 - y0:.3g} m) into "
            f"about {n:.3g} cells, more than the limit of {MAX_CELLS:,}; use a resolution of at "
            f"least {finest:.3g} m, or raise visplan.cells.MAX_CELLS"
        )


@dataclass(frozen=True)
class CellGrid:
    """The cells of a region and its sample placements.

    Attributes
    ----------
    parts : list of Polygon
        The region's parts in the grid squares (each a polygon; a square may cut the region in
        several) [m].
    samples : ndarray, shape (S, 2)
        The grid corners inside the region and the region's vertices, without repeats [m].
    """

    parts: list[Polygon]
    samples: np.ndarray


def grid(region: Polygon, r: float, what: str = "region") -> CellGrid:
    """Squares of side ``r`` [m] aligned at the region's lower-left corner, clipped to it.

    Raises
    ------
    SceneError
        More than :data:`MAX_CELLS` cells (see :func:`check_cell_count`).

    Examples
    --------
    >>> g = grid(box(0.1, 0.1, 0.7, 0.4), 0.1)
    >>> len(g.parts), len(g.samples)
    (18, 28)
    """
    check_cell_count(region, r, what)
    x0, y0, x1, y1 = region.bounds
    nx, ny = _counts(region, r)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    squares = shapely.box(
        x0 + i.ravel() * r, y0 + j.ravel() * r, x0 + (i.ravel() + 1) * r, y0 + (j.ravel() + 1) * r
    )
    shapely.prepare(region)
    inside = shapely.covers(region, squares)
    clipped = np.where(inside, squares, shapely.intersection(squares, region))
    parts = [p for g in clipped for p in polygons_of(g) if p.area > _NOISE * region.area]
    # Clamped: x0 + nx * r can overshoot x1 by a rounding error and drop the last row.
    gx, gy = np.meshgrid(
        np.minimum(x0 + r * np.arange(nx + 1), x1), np.minimum(y0 + r * np.arange(ny + 1), y1)
    )
    corners = np.column_stack([gx.ravel(), gy.ravel()])
    covered = shapely.covers(region, shapely.points(corners))
    verts = np.asarray(region.exterior.coords, dtype=float)[:-1]
    return CellGrid(parts, np.unique(np.vstack([corners[covered], verts]), axis=0))


def split_in_four(part: Polygon) -> list[Polygon]:
    """The pieces of ``part`` in the four quarters of its bounding box."""
    x0, y0, x1, y1 = part.bounds
    xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    out: list[Polygon] = []
    for sub in (box(x0, y0, xm, ym), box(xm, y0, x1, ym), box(x0, ym, xm, y1), box(xm, ym, x1, y1)):
        out.extend(p for p in polygons_of(part.intersection(sub)) if p.area > _NOISE * part.area)
    return out


def convex_cells(part: Polygon) -> list[Polygon]:
    """``part`` if convex, else its constrained Delaunay triangles (counter-clockwise)."""
    if part.convex_hull.area - part.area <= 1e-9 * part.area:
        return [orient(part.convex_hull, sign=1.0)]
    tris = shapely.constrained_delaunay_triangles(part)
    return [orient(t, sign=1.0) for t in polygons_of(tris) if t.area > _NOISE * part.area]


class CellBudget:
    """Counts the cells processed (the grid's and those split from them) against MAX_CELLS."""

    def __init__(self, what: str) -> None:
        self.what = what
        self.used = 0

    def take(self, n: int = 1) -> None:
        """Count ``n`` more cells; SceneError past the limit."""
        self.used += n
        if self.used > MAX_CELLS:
            raise SceneError(
                f"{self.what}: splitting cells that could not be certified passed the limit of "
                f"{MAX_CELLS:,} cells; use a coarser resolution, or raise visplan.cells.MAX_CELLS"
            )

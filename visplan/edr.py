"""EDR placements: where goal and failure are both recognizable and never confused (paper 5).

An Error Detection and Recovery plan ends with the target's reference point in the goal ``G`` or
in the failure region ``H`` and must report which (paper 2). The sensor is a range finder that
returns the distance and the surface normal of what it sees. This module computes the sensor
placements ``R(G) & R(H) - C(G, H)`` from which the target is seen wherever it is in
``G u H`` and a reading of ``A`` in ``G`` can never be mistaken for one of ``A`` in ``H``.

Meaning of the inputs
---------------------
* ``target``: the polygon ``A`` in its body frame, reference point at the origin, at the fixed
  orientation given [m]; ``A_q`` is ``A`` translated by ``q``.
* ``goal`` ``G`` and ``failure`` ``H``: world regions of the reference point [m], polygons. A
  point (a shapely Point, an ``(x, y)`` pair, or a polygon no wider than ``1e-6`` times the
  environment's size) is the discrete case of the paper's 5.1. ``G`` and ``H`` must not
  overlap (they may touch), and the target swept through each must lie in free space
  (``SceneError`` otherwise).

Overlap and confusion (5)
-------------------------
The sensor confuses ``A_q`` (``q`` in ``G``) with ``A_q'`` (``q'`` in ``H``) at a point ``x``
that lies on an edge ``e_i`` of ``A_q`` and on an edge ``e_j`` of ``A_q'`` with the same
outward normal (within ``angle_tolerance``, default 1e-9 rad): both give the same reading. For
every such pair the *overlap region* is ``O(e_i, e_j) = (e_i (+) G) & (e_j (+) H)``; ``O_alpha``
is their union for the edges of orientation ``alpha`` (paper Figure 12). For discrete ``G`` and
``H`` the overlap regions are edge segments (Figure 13).

The *non-overlap target* ``A'(q)`` is the part of ``A_q``'s boundary outside the overlap regions
of the matching orientation (for ``q`` in ``G``, the points of edge ``e_i + q`` not on any
``e_j (+) H`` with ``e_j`` parallel to ``e_i``; symmetrically for ``q`` in ``H``). It is a set of
one-sided segments: each is seen only from the side of its outward normal, and the rest of
``A_q`` still occludes.

* ``C(G, H)`` (:func:`confusable_placements`): the placements ``p`` for which some ``q`` in
  ``G u H`` exists such that ``p`` sees part of ``A_q`` and all that it sees of ``A_q`` lies in
  the overlap regions (paper 5's definition, read as its text says: "the only visible portion of
  the target"; placements that see nothing of ``A_q`` are not counted, they are outside
  ``R(G) & R(H)`` anyway, so ``R(G) & R(H) - C(G, H)`` is the same either way).
* ``R(G) & R(H) - C(G, H)`` (:func:`recognizable_placements`): the placements that, for every
  ``q`` in ``G`` and every ``q`` in ``H``, see some point of ``A'(q)``: the partial visibility of
  ``A'`` swept through ``G``, intersected with the same through ``H`` (5.2 steps 1-5).

How it is computed and how exact it is
--------------------------------------
* Discrete ``G`` and ``H`` (5.1): ``A'`` is a fixed set of segments; its visibility is computed
  exactly by the angular sweeps of 3.2.1 on the target with its edges split at the overlap ends
  and only the non-overlap pieces to be seen
  (:func:`visplan.visibility_graph.sweep_visibility_triangles` with ``visible`` flags). Both
  functions are exact (up to floating point and the distance tolerance ``env.tolerance``, by
  which the overlap is grown).
* A polygonal region: :func:`recognizable_placements` returns a **certified inner bound**
  (conservative, as section 4 asks): the region is split into convex cells ``C`` of side at most
  ``resolution``. For an edge ``e_i`` and an interval ``sigma`` of it whose sweep over the cell
  misses the overlap, the translates ``sigma + q`` (``q`` in ``C``) all cross a *notch*
  rectangle ``N`` aligned with the edge (its width the part of ``sigma`` common to all of them,
  its depth the cell's extent along the normal). Any sight line that enters ``N`` through its top
  and reaches its bottom crosses every ``sigma + q``, from the outward side, before anything of
  ``A_q`` can hide it. So the placements that see the notch bottoms of the opaque body
  ``(A (+) C) - notches`` see ``A'(q)`` for every ``q`` in the cell; they are computed exactly by
  the same one-sided sweep, and the bound is their intersection over the cells. A cell where an
  interval of ``A'`` is too short for a notch (near the ends of the overlap) is split in four,
  twice at most; a cell where no notch fits is split in four, and if that fails three times the
  bound is empty (nothing certified).
  The gap to the true region comes from sight lines too grazing to cross a whole notch; it
  shrinks with ``resolution``. :func:`edr_placements` also returns an outer bound: the
  intersection of the exact regions at sampled placements (the cells' grid corners and the
  regions' vertices).
* :func:`confusable_placements` for a polygonal region is an **inner bound** of ``C(G, H)``: the
  union over the same samples ``q`` of the exact placements that see part of ``A_q`` but nothing
  of ``A'(q)``. Every placement in it is confusable; near the sampled placements' confusable
  regions some true confusable placements can be missing. It never meets the recognizable
  region.

* Intersecting many nearly equal regions whose thin shadow wedges cross can multiply their
  vertices; when an intersection gets 20 times the vertices of its largest input it is opened
  (inner bounds: parts thinner than ``SIMPLIFY`` = 1e-4 of the environment's size are removed)
  or closed (the outer bound: gaps that thin are filled), so the bounds stay bounds.

All regions exclude obstacles, the outside of the room and the area the target sweeps through
``G`` and ``H``. Units: metres and radians, world frame; the target in its body frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from visplan.cells import (
    CellBudget,
    check_resolution,
    convex_cells,
    default_resolution,
    grid,
    split_in_four,
)
from visplan.convex_pieces import is_convex
from visplan.edr_notches import certified_cell, seen_flagged
from visplan.edr_overlap import (
    ANGLE_TOLERANCE,
    POINT_SIZE,
    Edge,
    Overlap,
    Place,
    as_place,
    check_angle,
    check_disjoint,
    non_overlap_target,
    overlap_region,
    overlap_regions,
    overlaps_by_orientation,
    parallel_edges,
    split_body,
    swept_through,
    target_edges,
)
from visplan.environment import Environment, as_environment
from visplan.geometry import Region, as_polygon, as_region
from visplan.overlay import SIMPLIFY, budget, meet, opened, union_polygons

__all__ = [
    "ANGLE_TOLERANCE",
    "POINT_SIZE",
    "SIMPLIFY",
    "EDRPlacements",
    "confusable_placements",
    "edr_placements",
    "non_overlap_target",
    "overlap_region",
    "overlap_regions",
    "recognizable_placements",
]

#: How often a cell where no notch fits is split in four before the bound is given up.
_MAX_SPLITS = 3
#: How often a cell where an interval of A' is too short for a notch is split in four.
_MAX_REFINE = 2


def _default_resolution(edges: list[Edge], region: Polygon) -> float:
    """A third of the median edge (notches need cells shorter than the edges), capped."""
    typical = float(np.median([e.length for e in edges]))
    return default_resolution(typical / 3.0, region)


def _cells(region: Polygon, r: float, what: str) -> tuple[list[Polygon], np.ndarray]:
    """Convex cells of side at most ``r`` covering the region, and sample placements."""
    g = grid(region, r, what)
    return [c for part in g.parts for c in convex_cells(part)], g.samples


def _split(part: Polygon) -> list[Polygon]:
    return [c for piece in split_in_four(part) for c in convex_cells(piece)]


# -- one side (G or H) --------------------------------------------------------------------------


@dataclass
class _Side:
    inner: BaseGeometry | None = None  # None: nothing certified
    outer: BaseGeometry | None = None
    confusable: BaseGeometry = field(default_factory=Polygon)
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    cells: list[Polygon] = field(default_factory=list)
    uncertified_area: float = 0.0


def _at(
    env: Environment, edges: list[Edge], ov: Overlap, q: np.ndarray, tol: float
) -> tuple[BaseGeometry, BaseGeometry]:
    """Exact ``(sees A'(q), sees overlap only)`` for one placement (unclipped)."""
    body, flags = split_body(edges, q, ov.pieces(q), tol)
    good = seen_flagged(env, body, flags)
    if flags.all():
        return good, Polygon()
    return good, seen_flagged(env, body, ~flags).difference(good)


def _side(
    env: Environment,
    a: Polygon,
    edges: list[Edge],
    ov: Overlap,
    place: Place,
    resolution: float | None,
    tol: float,
    *,
    inner: bool,
    samples: bool,
) -> _Side:
    out = _Side()
    if place.point is not None:
        good, conf = _at(env, edges, ov, place.point, tol)
        return _Side(good, good, conf, place.point[None, :].copy(), [], 0.0)
    assert place.poly is not None
    r = resolution if resolution is not None else _default_resolution(edges, place.poly)
    cells, pts = _cells(place.poly, r, place.what)
    work = CellBudget(place.what)
    work.take(len(cells))
    if inner:
        convex = a.convex_hull.area - a.area <= 1e-9 * a.area
        strictly_convex = is_convex(a)
        regions: list[BaseGeometry] = []
        todo = [(c, 0) for c in cells]
        while todo:
            cell, depth = todo.pop()
            seen, split = certified_cell(
                env,
                a,
                convex,
                edges,
                ov,
                cell,
                tol,
                refine=depth < _MAX_REFINE,
                strictly_convex=strictly_convex,
            )
            if split:
                pieces = _split(cell)
                work.take(len(pieces))
                todo.extend((c, depth + 1) for c in pieces)
                continue
            if seen is None:
                if depth >= _MAX_SPLITS:
                    out.uncertified_area = float(cell.area)
                    regions = []
                    break
                pieces = _split(cell)
                work.take(len(pieces))
                todo.extend((c, depth + 1) for c in pieces)
                continue
            out.cells.append(cell)
            regions.append(seen)
        out.inner = meet(regions, env.scale, inner=True) if regions else None
    if samples:
        goods, confs = [], []
        for q in pts:
            good, conf = _at(env, edges, ov, q, tol)
            goods.append(good)
            if not conf.is_empty:
                confs.append(conf)
        out.outer = meet(goods, env.scale, inner=False)
        if confs:
            out.confusable = opened(union_polygons(confs), env.scale, budget(confs))
        out.samples = pts
    return out


# -- public API ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class EDRPlacements:
    """EDR placements and what they are made of (paper section 5).

    Attributes
    ----------
    recognizable : Polygon or MultiPolygon
        ``R(G) & R(H) - C(G, H)`` [m]: exact for point-sized regions, else a certified inner
        bound (every placement in it sees a non-overlap point of ``A_q`` for every ``q`` in
        ``G`` and in ``H``).
    recognizable_outer : Polygon or MultiPolygon
        An outer bound of it: the intersection of the exact regions at the sampled placements.
    confusable : Polygon or MultiPolygon
        ``C(G, H)`` [m]: exact for point-sized regions, else an inner bound (a union over the
        sampled placements).
    overlap : list of (float, BaseGeometry)
        The overlap regions ``O_alpha`` (paper Figure 12), each with the direction of its edges'
        outward normal ``alpha`` [rad]: polygons, or segments when ``G`` and ``H`` are points.
    swept_goal, swept_failure : Polygon or MultiPolygon
        The area the target sweeps through each region [m].
    goal, failure : Polygon or Point
        The regions as used (a point for the discrete case).
    samples_goal, samples_failure : ndarray, shape (S, 2)
        The sampled placements of the reference point [m].
    cells_goal, cells_failure : list of Polygon
        The convex cells certified for the inner bound [m].
    resolution : float or None
        The cell size asked for [m] (None: automatic per region).
    exact : bool
        Both regions are points: ``recognizable`` and ``confusable`` are exact.
    uncertified_area : float
        Area of a cell given up (no notch fits even after splitting) [m^2]; when positive the
        recognizable region is empty.
    """

    recognizable: Region
    recognizable_outer: Region
    confusable: Region
    overlap: list[tuple[float, BaseGeometry]]
    swept_goal: Region
    swept_failure: Region
    goal: BaseGeometry
    failure: BaseGeometry
    samples_goal: np.ndarray
    samples_failure: np.ndarray
    cells_goal: list[Polygon]
    cells_failure: list[Polygon]
    resolution: float | None
    exact: bool
    uncertified_area: float


@dataclass(frozen=True)
class _Problem:
    env: Environment
    a: Polygon
    edges: list[Edge]
    parallel: list[tuple[int, ...]]
    g: Place
    h: Place
    swept_g: Region
    swept_h: Region
    tol: float
    resolution: float | None


def _problem(
    env: Any, target: Any, goal: Any, failure: Any, resolution: Any, angle_tolerance: Any
) -> _Problem:
    env = as_environment(env)
    a = as_polygon(target, "target")
    r = check_resolution(resolution)
    angle_tol = check_angle(angle_tolerance)
    g = as_place(goal, "goal", env.scale)
    h = as_place(failure, "failure", env.scale)
    check_disjoint(g, h, env.tolerance)
    swept_g = swept_through(env, a, g)
    swept_h = swept_through(env, a, h)
    edges = target_edges(a)
    return _Problem(
        env, a, edges, parallel_edges(edges, angle_tol), g, h, swept_g, swept_h, env.tolerance, r
    )


def _clip(pb: _Problem, geom: BaseGeometry | None) -> Region:
    if geom is None or geom.is_empty:
        return Polygon()
    return as_region(
        geom.intersection(pb.env.free_space).difference(pb.swept_g).difference(pb.swept_h)
    )


def _sides(pb: _Problem, *, inner: bool, samples: bool) -> tuple[_Side, _Side]:
    ov_g = Overlap(pb.edges, pb.parallel, pb.h, pb.tol)
    ov_h = Overlap(pb.edges, pb.parallel, pb.g, pb.tol)
    kw = {"inner": inner, "samples": samples}
    sg = _side(pb.env, pb.a, pb.edges, ov_g, pb.g, pb.resolution, pb.tol, **kw)
    sh = _side(pb.env, pb.a, pb.edges, ov_h, pb.h, pb.resolution, pb.tol, **kw)
    return sg, sh


def _recognizable(pb: _Problem, sg: _Side, sh: _Side) -> Region:
    if sg.inner is None or sh.inner is None:
        return Polygon()
    return _clip(pb, sg.inner.intersection(sh.inner))


def _confusable(pb: _Problem, sg: _Side, sh: _Side) -> Region:
    return _clip(pb, union_polygons([sg.confusable, sh.confusable]))


def edr_placements(
    env: Environment,
    target: Any,
    goal: Any,
    failure: Any,
    *,
    resolution: float | None = None,
    angle_tolerance: float = ANGLE_TOLERANCE,
) -> EDRPlacements:
    """The EDR placements with their bounds, overlap regions and samples (paper 5.1 and 5.2).

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in its body frame, reference point at the origin [m].
    goal, failure
        World regions of the reference point [m]: polygons, or points (the discrete case).
    resolution
        The largest cell side for polygonal regions [m], a finite number > 0 that gives at most
        :data:`visplan.cells.MAX_CELLS` cells over each region (refused before any work
        otherwise); None: a third of the target's median edge length (capped so that a region
        has at most a few hundred cells).
    angle_tolerance
        Edges whose outward normals differ by at most this much have "the same orientation"
        [rad] (the sensor's normal tolerance, paper 5).

    Returns
    -------
    EDRPlacements

    Raises
    ------
    SceneError
        A malformed target, goal, failure, resolution or tolerance; overlapping goal and
        failure; a target that, swept through either region, overlaps an obstacle or leaves
        the room.
    """
    pb = _problem(env, target, goal, failure, resolution, angle_tolerance)
    sg, sh = _sides(pb, inner=True, samples=True)
    outer = _clip(pb, shapely.intersection(sg.outer, sh.outer))
    rec = _recognizable(pb, sg, sh)
    if not rec.is_empty:
        # Certified inside every sampled exact region up to rounding: make it so.
        rec = as_region(rec.intersection(outer))
    conf = as_region(_confusable(pb, sg, sh).difference(rec))
    return EDRPlacements(
        recognizable=rec,
        recognizable_outer=outer,
        confusable=conf,
        overlap=overlaps_by_orientation(pb.edges, pb.parallel, pb.g, pb.h, pb.tol),
        swept_goal=pb.swept_g,
        swept_failure=pb.swept_h,
        goal=pb.g.geom,
        failure=pb.h.geom,
        samples_goal=sg.samples,
        samples_failure=sh.samples,
        cells_goal=sg.cells,
        cells_failure=sh.cells,
        resolution=pb.resolution,
        exact=pb.g.point is not None and pb.h.point is not None,
        uncertified_area=sg.uncertified_area + sh.uncertified_area,
    )


def recognizable_placements(
    env: Environment,
    target: Any,
    goal: Any,
    failure: Any,
    *,
    resolution: float | None = None,
    angle_tolerance: float = ANGLE_TOLERANCE,
) -> Region:
    """``R(G) & R(H) - C(G, H)``: placements that tell goal from failure (paper 5.1-5.2).

    Parameters
    ----------
    env
        The environment.
    target
        The target polygon in its body frame, reference point at the origin [m].
    goal, failure
        World regions of the reference point [m]: polygons, or points (the discrete case 5.1).
    resolution
        The largest cell side for polygonal regions [m] (None: automatic); the bound grows
        towards the true region as it shrinks.
    angle_tolerance
        "The same orientation" within this angle [rad].

    Returns
    -------
    Polygon or MultiPolygon
        The placements [m], world frame, from which for every ``q`` in the goal and every ``q``
        in the failure region some point of the non-overlap target ``A'(q)`` is visible from
        its outward side. Exact for point-sized regions; for polygonal ones a certified inner
        bound (see the module docstring).

    Raises
    ------
    SceneError
        As :func:`edr_placements`.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [8, 0], [8, 5], [0, 5]], [])
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> region = recognizable_placements(env, square, (4.0, 2.0), (4.0, 2.3))
    >>> from shapely.geometry import Point
    >>> region.covers(Point(4.0, 0.5)), region.covers(Point(4.0, 2.0))
    (True, False)
    """
    pb = _problem(env, target, goal, failure, resolution, angle_tolerance)
    sg, sh = _sides(pb, inner=True, samples=False)
    return _recognizable(pb, sg, sh)


def confusable_placements(
    env: Environment,
    target: Any,
    goal: Any,
    failure: Any,
    *,
    resolution: float | None = None,
    angle_tolerance: float = ANGLE_TOLERANCE,
) -> Region:
    """``C(G, H)``: placements from which goal and failure can be confused (paper 5).

    Parameters
    ----------
    env, target, goal, failure, resolution, angle_tolerance
        As :func:`recognizable_placements`; ``resolution`` sets the spacing of the sampled
        placements for polygonal regions.

    Returns
    -------
    Polygon or MultiPolygon
        The placements [m] that, for some placement ``q`` of the target in the goal or the
        failure region, see part of ``A_q`` and nothing of it outside the overlap regions.
        Exact for point-sized regions; for polygonal ones an **inner bound** (the union over
        the sampled placements ``q``: every placement in it is confusable).

    Raises
    ------
    SceneError
        As :func:`edr_placements`.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [8, 0], [8, 5], [0, 5]], [])
    >>> square = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    >>> confusable_placements(env, square, (4.0, 2.0), (4.0, 2.3)).is_empty  # an empty room
    True
    """
    pb = _problem(env, target, goal, failure, resolution, angle_tolerance)
    sg, sh = _sides(pb, inner=False, samples=True)
    return _confusable(pb, sg, sh)

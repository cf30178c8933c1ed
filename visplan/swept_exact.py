"""Exact partial visibility of a target translating through a goal (paper 3.2.2-3.2.3, problem 4).

The region is ``P(G) = {p : for every g in G, p sees part of A + g}`` outside the swept area
``A (+) G``, for a target ``A`` at a fixed orientation (body frame, reference point at the
origin) whose reference point may be anywhere in the goal polygon ``G``. Its complement in free
space is the union of the paper's swept shadows, bounded by obstacle edges, straight lines and
the conics traced by free shadow vertices.

**Membership of one placement.** ``p`` sees part of ``A + g`` iff ``A + g`` meets ``p``'s
visibility polygon ``V(p)``, i.e. iff ``g`` lies in ``W(p) = V(p) (+) (-A)``. So ``p`` is in
``P(G)`` iff ``G`` lies inside ``W(p)`` (:func:`hidden_placements` returns ``G - W(p)``).

**Where membership can change.** As ``p`` moves, ``G`` starts to leave ``W(p)`` when a vertex of
one touches an edge of the other. ``W(p)``'s edges that move with ``p`` are the windows of
``V(p)`` (segments from ``p`` through a pass-through vertex ``w``, tangent to the obstacle at
``w``) shifted by ``-a_i`` for a target vertex ``a_i`` that is a silhouette vertex of ``A`` along
them. Unless the target touches an obstacle somewhere in the goal, the contacts are:

* a goal vertex ``g_v`` on a shifted window: ``p`` on the ray from ``w`` away from
  ``g_v + a_i`` (the paper's moving visibility ray at a goal vertex);
* the crossing of two shifted windows (through ``w1`` with ``a_i`` and ``w2`` with ``a_j``) on a
  goal edge ``g(t) = g0 + t (g1 - g0)``: ``p`` is the free shadow vertex where the rays from
  ``a_i + g(t)`` through ``w1`` and from ``a_j + g(t)`` through ``w2`` meet. Both rays pivot
  about fixed points with directions linear in ``t``, so ``p(t)`` traces a conic through
  ``w1`` and ``w2`` (Steiner's construction; the paper's "point conics", 3.2.2).

These rays and conic arcs (generated in :mod:`visplan.swept_shadow_curves`), cut to the
t-ranges where both rays are tangent at both ends and ``p`` lies beyond both pivots, cut the
frame ``F`` (free space minus the swept area, inside the stationary partial visibility regions
of the target at the goal's vertices and edge midpoints, which contain ``P(G)``) into faces;
each face is labelled by the exact test at one deep point (:mod:`visplan.curve_arrangement`).
The conic arcs are approximated from inside: the returned polygon lies in ``P(G)`` and misses
only points within ``2 * tolerance`` of a candidate conic arc. The arcs on the boundary are
returned with their conic coefficients.

Complexity: ``O(k m^2 n^2)`` candidate arcs before pruning, for a goal of ``k`` edges, a target of
``m`` vertices and ``n`` pass-through vertices (the paper's sweep is ``O(k m n^3 (n + m))``); the
labelling is one Minkowski sum per face.

Units: metres, world frame; the target in its body frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from visplan.curve_arrangement import Arrangement, boundary_on, inner_region, label_faces
from visplan.environment import Environment, as_environment
from visplan.errors import SceneError
from visplan.geometry import (
    CHORD_TOLERANCE,
    Region,
    as_polygon,
    as_region,
    chord_tolerance,
    exterior_vertices,
    polygons_of,
)
from visplan.minkowski import minkowski_sum
from visplan.partial_visibility import partial_visibility
from visplan.point_visibility import pass_through_vertices, visibility_polygon
from visplan.swept_shadow_curves import ConicArc, _conics, _rays, _segment_distance

__all__ = [
    "ExactSweptPartial",
    "hidden_placements",
    "sees_throughout",
    "swept_partial_visibility",
    "swept_partial_visibility_details",
]

#: Default arc tolerance as a fraction of the scene size (its bounding-box diagonal).
DEFAULT_TOLERANCE = CHORD_TOLERANCE


@dataclass(frozen=True)
class ExactSweptPartial:
    """The exact partial visibility region over a goal and how it was built (paper 3.2.2-3.2.3).

    Attributes
    ----------
    region : Polygon or MultiPolygon
        Conservative: inside the exact region, within ``2 * tolerance`` of it near conic arcs [m].
    merged : Polygon or MultiPolygon
        The inside faces merged before the band along conic arcs is cut away; equal to the exact
        region up to the lenses between arcs and their chords (not conservative) [m].
    tolerance : float
        The chord tolerance of the conic arcs [m].
    arcs : tuple of ConicArc
        The conic arcs that bound the region (its exact curved boundary).
    frame : Polygon or MultiPolygon
        The outer region that was cut into faces [m].
    swept : Polygon or MultiPolygon
        The swept area ``A (+) G`` [m].
    band : Polygon or MultiPolygon
        What was cut from ``merged`` along conic boundary arcs: within ``tolerance`` of them [m].
    candidates : tuple of ConicArc
        Every candidate conic arc that meets the frame (the arrangement's curves).
    n_faces, n_candidate_arcs, n_rays : int
        Size of the arrangement: faces, candidate conic arcs and rays that met the frame.
    """

    region: Region
    merged: Region
    tolerance: float
    arcs: tuple[ConicArc, ...] = ()
    frame: Region = field(default_factory=Polygon)
    swept: Region = field(default_factory=Polygon)
    band: Region = field(default_factory=Polygon)
    candidates: tuple[ConicArc, ...] = ()
    n_faces: int = 0
    n_candidate_arcs: int = 0
    n_rays: int = 0


# -- input -----------------------------------------------------------------------------------


def _inputs(env: Any, body: Any, goal: Any) -> tuple[Environment, Polygon, Polygon, Region]:
    env = as_environment(env)
    a = as_polygon(body, "target")
    g = as_polygon(goal, "goal")
    swept = minkowski_sum(a, g)
    env.validate_swept(swept)
    return env, a, g, swept


# -- the exact test --------------------------------------------------------------------------


def _hidden(env: Environment, a: Polygon, g: Polygon, p: np.ndarray) -> Region:
    # Only the part of V(p) inside the swept area's box can meet A + g for g in G; a star-shaped
    # polygon cut by a convex box falls into simple pieces, each summed on its own.
    x0, y0, x1, y1 = minkowski_sum(a, g).bounds
    pad = 1e-6 * env.scale
    seen = visibility_polygon(env, p).intersection(box(x0 - pad, y0 - pad, x1 + pad, y1 + pad))
    flipped = affinity.scale(a, -1.0, -1.0, origin=(0, 0))
    reach = [minkowski_sum(part, flipped) for part in polygons_of(seen)]
    if not reach:
        return g
    return _difference(g, shapely.union_all(reach), env.scale)


def _difference(g: Polygon, w: BaseGeometry, scale: float) -> Region:
    """``g - w``, checked: GEOS's overlay has returned all of ``g`` (and an empty ``g & w``)
    for a ``w`` that covers ``g`` but for a sliver hole near ``g``'s corner. So each part of
    the answer is checked with a point-in-polygon test (no overlay) at one inner point; when a
    part's point is covered by ``w`` the overlay failed, and ``w`` is snapped to a fine grid,
    then stripped of its sliver holes, and the difference taken again. If no try passes, the
    largest answer is kept (the placement is labelled outside: conservative)."""
    tries = [w, shapely.set_precision(w, 1e-10 * scale)]
    tries.append(
        shapely.union_all(
            [shapely.difference(Polygon(p.exterior), _big_holes(p, scale)) for p in polygons_of(w)]
        )
    )
    answers = []
    for cand in tries:
        d = as_region(g.difference(cand))
        inner = [part.representative_point() for part in polygons_of(d)]
        if not any(cand.covers(pt) and cand.boundary.distance(pt) > 1e-9 * scale for pt in inner):
            return d
        answers.append(d)
    return max(answers, key=lambda r: r.area)


def _big_holes(p: Polygon, scale: float) -> BaseGeometry:
    holes = [Polygon(h) for h in p.interiors]
    return shapely.union_all([h for h in holes if h.area > 1e-12 * scale * scale])


def _sees_throughout(env: Environment, a: Polygon, g: Polygon, p: np.ndarray) -> bool:
    hidden = _hidden(env, a, g, p)
    # Rounding in V(p) leaves slivers about 1e-8 m wide along edges that truly touch.
    return bool(hidden.is_empty or hidden.buffer(-1e-7 * env.scale).is_empty)


def hidden_placements(env: Environment, body: Any, goal: Any, p: Any) -> Region:
    """The placements of the reference point in the goal from which ``p`` sees none of the target.

    Parameters
    ----------
    env
        The environment.
    body
        The target in its body frame, reference point at the origin [m].
    goal
        The world region of the reference point [m].
    p
        The sensor placement ``(x, y)`` [m], in free space outside the swept area.

    Returns
    -------
    Polygon or MultiPolygon
        ``G - (V(p) (+) (-A))`` [m]; empty iff ``p`` sees part of the target everywhere in ``G``.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]],
    ...                           [[[2.5, 1.5], [3.0, 1.5], [3.0, 2.5], [2.5, 2.5]]])
    >>> body = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    >>> goal = [[4.5, 1.0], [5.0, 1.0], [5.0, 3.0], [4.5, 3.0]]
    >>> round(hidden_placements(env, body, goal, (1.0, 2.0)).area, 3)   # behind the box
    1.0
    >>> hidden_placements(env, body, goal, (5.7, 2.0)).is_empty
    True
    """
    env, a, g, _ = _inputs(env, body, goal)
    pv = _placement(env, p)
    return _hidden(env, a, g, pv)


def _placement(env: Environment, p: Any) -> np.ndarray:
    try:
        pv = np.asarray([float(v) for v in p], dtype=float)
    except (TypeError, ValueError):
        pv = np.zeros(0)
    if pv.shape != (2,) or not np.isfinite(pv).all() or not env.is_free(*pv):
        raise SceneError(f"p: expected a placement (x, y) in free space, got {p!r:.60}")
    return pv


def sees_throughout(env: Environment, body: Any, goal: Any, p: Any) -> bool:
    """Whether ``p`` sees part of the target wherever its reference point is in the goal.

    The exact per-placement test behind :func:`swept_partial_visibility` (see the module
    docstring); ``False`` inside the swept area. ``p`` must lie in free space (SceneError).
    """
    env, a, g, swept = _inputs(env, body, goal)
    pv = _placement(env, p)
    if swept.covers(Point(pv)):
        return False
    return _sees_throughout(env, a, g, pv)


# -- the frame the curves cut -----------------------------------------------------------------


def _frame(env: Environment, a: Polygon, g: Polygon, swept: Region) -> Region:
    """Free space minus the swept area, inside the stationary regions at sampled placements."""
    ring = exterior_vertices(g)
    samples = np.vstack([ring, 0.5 * (ring + np.roll(ring, -1, axis=0))])
    out: BaseGeometry = env.free_space
    for s in samples:
        out = out.intersection(partial_visibility(env, affinity.translate(a, s[0], s[1])))
        if out.is_empty:
            break
    return as_region(out.difference(swept))


# -- the region ------------------------------------------------------------------------------


def swept_partial_visibility_details(
    env: Environment, body: Any, goal: Any, *, tolerance: float | None = None
) -> ExactSweptPartial:
    """The exact partial visibility region over a goal, with its conic arcs (paper 3.2.2-3.2.3).

    Parameters
    ----------
    env
        The environment.
    body
        The target in its body frame, reference point at the origin [m], fixed orientation.
    goal
        The world region that the reference point may occupy [m]: a simple polygon.
    tolerance
        How far the polygonal approximation may stay inside a conic arc [m]; default
        ``1e-4`` of the scene size.

    Returns
    -------
    ExactSweptPartial

    Raises
    ------
    SceneError
        A malformed target, goal or tolerance, or a target whose sweep through the goal leaves
        the room or overlaps an obstacle.
    """
    env, a, g, swept = _inputs(env, body, goal)
    tol = chord_tolerance(tolerance, env.scale)
    frame = _frame(env, a, g, swept)
    if frame.is_empty:
        return ExactSweptPartial(Polygon(), Polygon(), tol, (), frame, swept, Polygon())
    pv = pass_through_vertices(env)
    rays = _rays(env, a, g, pv)
    conics = _conics(env, a, g, pv)
    polylines, kept = _meeting(conics, frame, tol)
    arr = Arrangement.build(frame, rays, polylines, tol)
    labels = label_faces(arr, lambda p: _sees_throughout(env, a, g, p), tol, env.scale)
    region, merged, band = inner_region(arr, labels, tol)
    on_boundary = tuple(
        piece
        for arc, line in zip(kept, polylines, strict=True)
        if boundary_on(line, merged, env.scale)
        for piece in _boundary_pieces(arc, merged, tol, env.scale)
    )
    return ExactSweptPartial(
        region,
        merged,
        tol,
        on_boundary,
        frame,
        swept,
        band,
        tuple(kept),
        len(arr.faces),
        len(kept),
        len(rays),
    )


def _meeting(
    conics: list[ConicArc], frame: Region, tol: float
) -> tuple[list[np.ndarray], list[ConicArc]]:
    """The arcs that meet the frame, with their polylines."""
    if not conics:
        return [], []
    # A coarse sampling first: an arc meets the frame only if its coarse polyline comes within
    # the coarse polyline's own chord error of it.
    ts = np.linspace(0.0, 1.0, 17)
    coarse, err = [], []
    for arc in conics:
        tt = arc.t0 + ts * (arc.t1 - arc.t0)
        pts = arc.point(tt)
        mid = arc.point(0.5 * (tt[1:] + tt[:-1]))
        coarse.append(pts)
        err.append(float(_segment_distance(mid, pts[:-1], pts[1:]).max()))
    lines = shapely.linestrings(coarse)
    dist = shapely.distance(lines, frame)
    near = dist <= 4.0 * np.asarray(err) + tol
    polylines, kept = [], []
    for arc, ok in zip(conics, near, strict=True):
        if not ok:
            continue
        line = arc.polyline(tol)
        if shapely.intersects(shapely.linestrings(line), frame):
            polylines.append(line)
            kept.append(arc)
    return polylines, kept


def _boundary_pieces(arc: ConicArc, merged: Region, tol: float, scale: float) -> list[ConicArc]:
    """The sub-arcs of ``arc`` whose chords run along ``merged``'s boundary.

    Inclusive on purpose (every chord that carries a piece of the cut band is reported); a
    run's first and last chords are trimmed to the part that is on the boundary.
    """
    ts, pts = arc.samples(tol)
    chords = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
    along = shapely.intersection(merged.boundary, shapely.buffer(chords, 1e-9 * scale))
    on = shapely.length(along) > 1e-8 * scale
    steps = np.diff(np.concatenate([[0], on.astype(int), [0]]))
    first, last = np.flatnonzero(steps == 1), np.flatnonzero(steps == -1) - 1

    def fractions(k: int) -> tuple[float, float]:
        """Where the boundary piece along chord ``k`` starts and ends, as fractions of it."""
        xy = shapely.get_coordinates(along[k])
        d = pts[k + 1] - pts[k]
        f = ((xy - pts[k]) @ d) / max(float(d @ d), 1e-300)
        return float(np.clip(f.min(), 0.0, 1.0)), float(np.clip(f.max(), 0.0, 1.0))

    out = []
    for i, j in zip(first, last, strict=True):
        t0 = ts[i] + fractions(int(i))[0] * (ts[i + 1] - ts[i])
        t1 = ts[j] + fractions(int(j))[1] * (ts[j + 1] - ts[j])
        out.append(arc.between(float(t0), float(t1)))
    return out


def swept_partial_visibility(
    env: Environment, body: Any, goal: Any, *, tolerance: float | None = None
) -> Region:
    """The placements that see part of the target wherever it is in the goal, exactly.

    The paper's swept-shadow region (3.2.2-3.2.3, problem 4), computed in the arrangement of its
    candidate boundary curves and approximated from inside: every point of the result sees part
    of ``body + g`` for every ``g`` in ``goal``.

    Parameters
    ----------
    env
        The environment.
    body
        The target in its body frame, reference point at the origin [m], fixed orientation.
    goal
        The world region of the reference point [m].
    tolerance
        How far the result may stay inside a conic boundary arc [m]; default ``1e-4`` of the
        scene size.

    Returns
    -------
    Polygon or MultiPolygon
        The region [m], world frame; see :func:`swept_partial_visibility_details` for its arcs.

    Examples
    --------
    >>> import visplan
    >>> env = visplan.Environment([[0, 0], [6, 0], [6, 4], [0, 4]],
    ...                           [[[2.5, 1.5], [3.0, 1.5], [3.0, 2.5], [2.5, 2.5]]])
    >>> body = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    >>> goal = [[4.5, 1.0], [5.0, 1.0], [5.0, 3.0], [4.5, 3.0]]
    >>> region = swept_partial_visibility(env, body, goal)
    >>> region.covers(Point(5.7, 2.0)), region.covers(Point(1.0, 2.0))
    (True, False)
    """
    return swept_partial_visibility_details(env, body, goal, tolerance=tolerance).region

"""Regions bounded by lines and curves, computed exactly in their arrangement and approximated
from inside.

The exact regions of :mod:`visplan.swept_exact` (conic arcs) and :mod:`visplan.aim_cone`
(circular arcs) share one construction:

1. every curve on which membership can change is listed (a superset of the region's boundary),
   each curve as a polyline that stays within ``tolerance`` of it;
2. the curves cut a frame (a polygon known to contain the region) into faces;
3. each face is labelled by an exact membership test at one point, the centre of the largest
   disc inscribed in the face away from the curves: a point farther than ``tolerance`` from
   every curved polyline lies on the same side of every true curve as its face, so the label
   holds for the whole face up to the thin lenses between curves and chords; a face that lies
   wholly within ``tolerance`` of curves is labelled outside;
4. the inside faces are merged and every piece of the merged boundary that runs along a curve's
   polyline is cut away with a band of half-width ``tolerance``, which covers the lens between
   the polyline and the true curve. What is left lies inside the exact region (conservative),
   and misses only points within ``2 * tolerance`` of a curve.

Units: metres, world frame.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Polygon
from shapely.geometry.base import BaseGeometry

from visplan.geometry import Region, as_region, polygons_of

__all__ = ["Arrangement", "boundary_on", "inner_region", "label_faces"]


@dataclass(frozen=True)
class Arrangement:
    """The faces that a set of straight and curved polylines cut out of a frame.

    Attributes
    ----------
    faces : ndarray of Polygon
        The faces [m].
    poles : ndarray, shape (F, 2)
        Each face's pole: the centre of its largest inscribed disc [m].
    radii : ndarray, shape (F,)
        The inscribed discs' radii [m].
    curved : BaseGeometry
        The union of the curved polylines (straight lines and the frame excluded) [m].
    """

    faces: np.ndarray
    poles: np.ndarray
    radii: np.ndarray
    curved: BaseGeometry

    @classmethod
    def build(
        cls,
        frame: Region,
        straight: Sequence[np.ndarray],
        curved: Sequence[np.ndarray],
        tolerance: float,
    ) -> Arrangement:
        """Cut ``frame`` by polylines (arrays of shape (K, 2)) [m].

        ``straight`` polylines are exact (segments and rays); ``curved`` ones approximate curves
        to within ``tolerance`` [m] and get the inside band of step 4.
        """
        if frame.is_empty:
            empty = np.empty(0, dtype=object)
            return cls(empty, np.zeros((0, 2)), np.zeros(0), LineString())
        cut = np.asarray(
            [LineString(np.asarray(c, dtype=float)) for c in (*straight, *curved) if len(c) >= 2],
            dtype=object,
        )
        clipped = shapely.intersection(cut, frame) if len(cut) else cut
        lines = [frame.boundary, *[c for c in clipped if not c.is_empty]]
        noded = shapely.node(shapely.union_all(lines))
        faces = np.asarray(
            list(shapely.get_parts(shapely.polygonize(list(shapely.get_parts(noded)))))
        )
        if len(faces):
            # Polygonize also fills the frame's holes: keep the faces inside the frame.
            inside = shapely.covers(frame.buffer(1e-9 * max(1.0, frame.length)), faces)
            faces = faces[inside & (shapely.area(faces) > 0.0)]
        if len(faces) == 0:
            empty = np.empty(0, dtype=object)
            return cls(empty, np.zeros((0, 2)), np.zeros(0), LineString())
        circles = shapely.maximum_inscribed_circle(faces, tolerance / 8.0)
        starts = shapely.get_coordinates(shapely.get_point(circles, 0))
        radii = shapely.length(circles)
        curved_lines = [np.asarray(c, dtype=float) for c in curved if len(c) >= 2]
        curved_geom: BaseGeometry = MultiLineString(curved_lines) if curved_lines else LineString()
        return cls(faces, starts, radii, curved_geom)


def label_faces(
    arr: Arrangement, inside: Callable[[np.ndarray], bool], tolerance: float, scale: float
) -> np.ndarray:
    """Each face's label from the exact test ``inside(pole)`` (see the module docstring).

    A point of the face farther than ``tolerance`` from every curved polyline is on the same
    side of every true curve as the face, so its label holds for the face: the pole, or when
    the pole is nearer a curve, the pole of what is left of the face away from the curves. A
    face that lies wholly within ``tolerance`` of curves, or is thinner than ``1e-7 * scale``
    [m] (where the test could not be trusted), is labelled outside, conservatively.
    """
    out = np.zeros(len(arr.faces), dtype=bool)
    if len(arr.faces) == 0:
        return out
    points = arr.poles.copy()
    ok = arr.radii > 1e-7 * scale
    if not arr.curved.is_empty:
        near = shapely.distance(arr.curved, shapely.points(points)) <= tolerance
        if near.any():
            # Another point of the face, away from the curves, decides it just as well.
            keep_out = arr.curved.buffer(tolerance)
            for k in np.flatnonzero(near):
                rest = as_region(arr.faces[k].difference(keep_out))
                best = max(polygons_of(rest), key=lambda p: p.area, default=None)
                if best is None:
                    ok[k] = False
                    continue
                circle = shapely.maximum_inscribed_circle(best, tolerance / 8.0)
                points[k] = shapely.get_coordinates(shapely.get_point(circle, 0))[0]
                ok[k] = circle.length > 1e-7 * scale
    for k in np.flatnonzero(ok):
        out[k] = bool(inside(points[k]))
    return out


def inner_region(
    arr: Arrangement, labels: np.ndarray, tolerance: float
) -> tuple[Region, Region, Region]:
    """The inside faces merged, minus the band along curved boundary pieces (step 4).

    Returns
    -------
    region : Polygon or MultiPolygon
        The conservative approximation [m].
    merged : Polygon or MultiPolygon
        The inside faces merged, before the band is cut away [m].
    band : Polygon or MultiPolygon
        What was cut away: the curved boundary pieces grown by ``tolerance`` [m].
    """
    kept = arr.faces[labels]
    if len(kept) == 0:
        return Polygon(), Polygon(), Polygon()
    merged = as_region(shapely.union_all(kept))
    if arr.curved.is_empty:
        return merged, merged, Polygon()
    scale = max(1.0, float(np.ptp(np.asarray(merged.bounds).reshape(2, 2), axis=0).max()))
    near = arr.curved.buffer(1e-9 * scale)
    along = merged.boundary.intersection(near)
    # A piece shorter than this is where a straight boundary crosses a curve, not a lens.
    pieces = [g for g in shapely.get_parts(shapely.line_merge(along)) if g.length > 1e-7 * scale]
    if not pieces:
        return merged, merged, Polygon()
    band = as_region(shapely.union_all([shapely.buffer(g, tolerance) for g in pieces]))
    return as_region(merged.difference(band)), merged, band


def boundary_on(curve: np.ndarray, region: Region, scale: float) -> bool:
    """Whether some length of ``region``'s boundary runs along the polyline ``curve`` [m]."""
    if region.is_empty or len(curve) < 2:
        return False
    near = LineString(curve).buffer(1e-9 * scale)
    return bool(region.boundary.intersection(near).length > 1e-8 * scale)

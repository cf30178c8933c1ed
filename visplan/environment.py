"""The planar environment: a room boundary and polygonal obstacles (paper section 2).

Free space is the closed set inside the boundary and outside every obstacle interior. Obstacles
may be non-convex; obstacles that touch or overlap are merged into one (a merged obstacle may
enclose a pocket of free space, which then appears as a hole of that obstacle).

Obstacles that touch only at points (two boxes corner to corner) cannot be one simple polygon,
so they stay separate polygons, but they act as one blocker: a sight line through a point where
they touch, a *pinch point* (:attr:`Environment.pinch_points`), counts as blocked, as a user
drawing touching obstacles expects, in complete and partial visibility alike; a disc robot
cannot pass there either (its centre would have to come within its radius of both).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from functools import cached_property
from typing import Any, TypeVar

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.prepared import PreparedGeometry, prep

from visplan.errors import SceneError
from visplan.geometry import (
    Region,
    as_polygon,
    as_polygons,
    as_region,
    counter_clockwise,
    ring_edges,
)

__all__ = ["Environment", "as_environment"]

_T = TypeVar("_T")


class Environment:
    """A validated 2-D environment (immutable).

    Parameters
    ----------
    boundary
        The room walls: a simple polygon, as a shapely ``Polygon`` or a sequence of ``(x, y)``
        vertices [m] in the world frame, in either orientation.
    obstacles
        Polygon footprints [m], each inside the boundary (touching it is allowed).
    names
        Optional names of the obstacles, used in error messages (default ``obstacles[i]``).

    Attributes
    ----------
    boundary : Polygon
        The boundary, counter-clockwise.
    obstacles : tuple of Polygon
        The obstacles after merging touching and overlapping ones, counter-clockwise exteriors.
        A merged obstacle may have holes (enclosed pockets of free space).
    free_space : Polygon or MultiPolygon
        ``boundary`` minus the obstacles.
    pinch_points : ndarray, shape (P, 2)
        The points [m] where obstacles (or an obstacle and the wall) touch, so that free space
        around them falls into separate wedges; sight lines through them are blocked.

    Raises
    ------
    SceneError
        A malformed polygon, or an obstacle that leaves the boundary.

    Notes
    -----
    An environment never changes after it is built (setting an attribute raises
    ``AttributeError``), so what the algorithms derive from it alone (edge indices, blocking
    edges) is computed once and kept on the instance (:meth:`derived`).

    Examples
    --------
    >>> env = Environment([[0, 0], [4, 0], [4, 3], [0, 3]],
    ...                   [[[1, 1], [2, 1], [2, 2], [1, 2]], [[2, 1], [3, 1], [3, 2], [2, 2]]])
    >>> len(env.obstacles)          # the two touching squares are merged
    1
    >>> env.free_space.area
    10.0
    """

    boundary: Polygon
    raw_obstacles: tuple[Polygon, ...]
    obstacles: tuple[Polygon, ...]

    def __init__(
        self,
        boundary: Any,
        obstacles: Iterable[Any] = (),
        *,
        names: Iterable[str] | None = None,
    ) -> None:
        init = object.__setattr__
        init(self, "_derived", {})
        init(self, "boundary", as_polygon(boundary, "boundary"))
        if isinstance(obstacles, (str, bytes, dict)) or not isinstance(obstacles, Iterable):
            raise SceneError(
                f"obstacles: expected a list of polygons, got {type(obstacles).__name__}"
            )
        obstacles = list(obstacles)
        labels = list(names) if names is not None else []
        if len(labels) != len(obstacles):
            labels = [f"obstacles[{i}]" for i in range(len(obstacles))]
        raw = as_polygons(obstacles, labels)
        self._check_inside(raw, labels)
        init(self, "raw_obstacles", tuple(raw))
        init(self, "obstacles", tuple(self._merge(raw)))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Environment is immutable: cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Environment is immutable: cannot delete {name!r}")

    def _check_inside(self, raw: list[Polygon], labels: list[str]) -> None:
        """SceneError naming the first obstacle that leaves the boundary (checked all at once)."""
        if not raw:
            return
        arr = np.asarray(raw, dtype=object)
        shapely.prepare(self.boundary)
        out = np.flatnonzero(~shapely.covers(self.boundary, arr))
        if len(out) == 0:
            return
        outside = shapely.area(shapely.difference(arr[out], self.boundary))
        limit = self.tolerance * np.maximum(shapely.length(arr[out]), 1.0)
        bad = np.flatnonzero(outside > limit)
        if len(bad):
            k = int(bad[0])
            raise SceneError(
                f"{labels[int(out[k])]}: lies outside the boundary ({outside[k]:.3g} m^2 outside)"
            )

    def _merge(self, raw: list[Polygon]) -> list[Polygon]:
        """Touching and overlapping obstacles merged, clipped to the room.

        An STRtree query finds the pairs of obstacles that meet (touch or overlap); their
        connected components are the groups that become one obstacle each (or several that
        touch at points only). Only the groups of two or more go through a union, each on its
        own and all in a few vectorised calls (:func:`_group_unions`); the others are kept as
        they are. Merging leaves collinear vertices along the seams, which are no corners of
        the map, so merged ones are simplified. The input polygons are counter-clockwise
        already (:func:`~visplan.geometry.as_polygons`); only the new ones are reoriented.
        """
        if not raw:
            return []
        arr = np.asarray(raw, dtype=object)
        tree = shapely.STRtree(arr)
        i, j = tree.query(arr, predicate="intersects")
        apart = i != j
        group = _components(len(arr), i[apart], j[apart])
        sizes = np.bincount(group, minlength=len(arr))
        meets = sizes[group] > 1
        parts = arr[~meets]
        if meets.any():
            merged = shapely.simplify(_group_unions(arr[meets], group[meets]), 0.0)
            parts = np.concatenate([parts, counter_clockwise(_polygon_parts(merged))])
        # Obstacles are only meaningful inside the room: clip slivers that poke through a wall
        # by less than the tolerance so that every obstacle edge lies in the closed boundary.
        shapely.prepare(self.boundary)
        out = ~shapely.covers(self.boundary, parts)
        if out.any():
            clipped = shapely.simplify(shapely.intersection(parts[out], self.boundary), 0.0)
            parts = np.concatenate([parts[~out], counter_clockwise(_polygon_parts(clipped))])
        return list(parts[shapely.area(parts) > 0.0])

    def derived(self, key: str, build: Callable[[Environment], _T]) -> _T:
        """What ``build(self)`` returns, computed on the first call for ``key`` and kept.

        For data that depends on the environment alone (the algorithms' edge indices); the
        environment is immutable, so it never goes stale.
        """
        cache: dict[str, Any] = self.__dict__["_derived"]
        if key not in cache:
            cache[key] = build(self)
        return cache[key]

    # -- sizes and tolerances -------------------------------------------------------------

    @cached_property
    def scale(self) -> float:
        """The diagonal of the boundary's bounding box [m]; tolerances are relative to it."""
        x0, y0, x1, y1 = self.boundary.bounds
        return float(np.hypot(x1 - x0, y1 - y0))

    @property
    def tolerance(self) -> float:
        """The length below which two points are treated as one [m]: 1e-9 of the scene size."""
        return 1e-9 * self.scale

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the boundary [m]."""
        b = self.boundary.bounds
        return (float(b[0]), float(b[1]), float(b[2]), float(b[3]))

    # -- combinatorics ---------------------------------------------------------------------

    @cached_property
    def edges(self) -> np.ndarray:
        """Every edge of the boundary and of the merged obstacles, ``(N, 2, 2)`` [m]."""
        return ring_edges([self.boundary, *self.obstacles])

    @property
    def n_vertices(self) -> int:
        """The number of vertices of the boundary and the merged obstacles (n in the paper)."""
        return len(self.edges)

    # -- queries ---------------------------------------------------------------------------

    @cached_property
    def obstacle_union(self) -> BaseGeometry:
        """The merged obstacles as one geometry (computed on first use).

        A ``Polygon`` (empty when there are no obstacles, the obstacle itself when there is
        one) or a ``MultiPolygon`` of :attr:`obstacles`.
        """
        if len(self.obstacles) <= 1:
            return self.obstacles[0] if self.obstacles else Polygon()
        return shapely.multipolygons(np.asarray(self.obstacles, dtype=object))

    @cached_property
    def free_space(self) -> Region:
        """``boundary`` minus the obstacles (computed on first use)."""
        return as_region(self.boundary.difference(self.obstacle_union))

    @cached_property
    def pinch_points(self) -> np.ndarray:
        """The pinch points ``(P, 2)`` [m], read-only: where blocking material touches itself.

        Vertices around which free space falls into two or more wedges: obstacles touching
        corner to corner or a corner on an edge, an obstacle touching the wall, a pocket that
        meets the outside at a point (within :attr:`tolerance`). A sight line through one, from
        one wedge to another, is blocked (:func:`visplan.visibility_graph.pinch_points`).

        Examples
        --------
        >>> env = Environment([[0, 0], [6, 0], [6, 4], [0, 4]],
        ...                   [[[1, 1], [2, 1], [2, 2], [1, 2]], [[2, 2], [3, 2], [3, 3], [2, 3]]])
        >>> len(env.obstacles), env.pinch_points.tolist()
        (2, [[2.0, 2.0]])
        """
        from visplan.visibility_graph import pinch_points  # built on this module

        points = pinch_points(self)
        points.setflags(write=False)
        return points

    @cached_property
    def _prepared_free(self) -> PreparedGeometry:
        return prep(self.free_space)

    @cached_property
    def _prepared_obstacles(self) -> PreparedGeometry:
        return prep(self.obstacle_union)

    def is_free(self, x: float, y: float) -> bool:
        """Whether the point ``(x, y)`` [m] lies in closed free space."""
        return bool(self._prepared_free.covers(Point(x, y)))

    def disc_is_free(self, x: float, y: float, radius: float) -> bool:
        """Whether a disc of ``radius`` [m] at ``(x, y)`` stays in free space (touching allowed)."""
        c = Point(x, y)
        if self.boundary.exterior.distance(c) < radius or not self.boundary.covers(c):
            return False
        return not self.obstacles or self.obstacle_union.distance(c) >= radius

    def validate_target(self, target: Any, what: str = "target") -> Polygon:
        """A target polygon that lies in free space (it may touch obstacles and walls).

        Raises
        ------
        SceneError
            If the target is malformed, overlaps an obstacle or leaves the boundary.
        """
        poly = as_polygon(target, what)
        tol = self.tolerance * max(poly.length, 1.0)
        try:
            outside = poly.difference(self.boundary).area
            inside_obstacles = poly.intersection(self.obstacle_union).area if self.obstacles else 0
        except shapely.errors.ShapelyError as exc:  # pragma: no cover - defensive
            raise SceneError(f"{what}: could not be placed in the environment ({exc})") from exc
        if outside > tol:
            raise SceneError(f"{what}: leaves the boundary ({outside:.3g} m^2 outside)")
        if inside_obstacles > tol:
            raise SceneError(f"{what}: overlaps an obstacle ({inside_obstacles:.3g} m^2)")
        return poly

    def validate_swept(self, swept: Any, how: str = "swept") -> None:
        """Check the area a target sweeps through its goal: inside the boundary, off obstacles.

        ``how`` says how it moved, for the message (``"swept"``, ``"rotating and translating"``).

        Raises
        ------
        SceneError
            Naming ``target`` and the area [m^2] outside the boundary or on an obstacle.
        """
        tol = self.tolerance * max(swept.length, 1.0)
        outside = swept.difference(self.boundary).area
        if outside > tol:
            raise SceneError(
                f"target: {how} through the goal it leaves the boundary ({outside:.3g} m^2 outside)"
            )
        if self.obstacles:
            overlap = swept.intersection(self.obstacle_union).area
            if overlap > tol:
                raise SceneError(
                    f"target: {how} through the goal it overlaps an obstacle ({overlap:.3g} m^2)"
                )

    def with_obstacles(self, extra: Iterable[Any]) -> Environment:
        """A new environment with ``extra`` obstacles added to this one's."""
        return Environment(self.boundary, [*self.raw_obstacles, *extra])

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickle the inputs, not the caches (they are rebuilt on demand).
        return (Environment, (self.boundary, self.raw_obstacles))

    def __repr__(self) -> str:
        return (
            f"Environment(boundary={len(self.boundary.exterior.coords) - 1} vertices, "
            f"obstacles={len(self.obstacles)}, n={self.n_vertices})"
        )


def as_environment(value: Any) -> Environment:
    """``value`` if it is an :class:`Environment`, else a SceneError naming ``env``.

    The one check of the ``env`` argument of every geometry function.
    """
    if not isinstance(value, Environment):
        raise SceneError(f"env: expected a visplan.Environment, got {type(value).__name__}")
    return value


#: Rounds of hooking before :func:`_components` finishes with a sequential union-find.
_HOOK_ROUNDS = 32


def _components(n: int, i: np.ndarray, j: np.ndarray, rounds: int = _HOOK_ROUNDS) -> np.ndarray:
    """The connected component of each of ``n`` nodes joined by the edges ``(i[k], j[k])``.

    Each component is labelled by its smallest node. A union-find done with array operations
    (in the manner of Shiloach and Vishkin): each round hooks the root of every component onto
    the smallest root of a component it shares an edge with, then compresses every path until
    each node points at its root; edges inside one component are dropped as they appear. A
    handful of rounds suffice on the maps seen (11 for a path of 200,000 nodes in random
    order); should one need more than ``rounds``, the rest is finished by a sequential
    union-find over the edges still left, near-linear whatever the order.
    """
    label = np.arange(n)
    for _ in range(rounds):
        li, lj = label[i], label[j]
        apart = li != lj
        if not apart.any():
            return label
        i, j, li, lj = i[apart], j[apart], li[apart], lj[apart]
        np.minimum.at(label, np.maximum(li, lj), np.minimum(li, lj))
        label = _compress(label)
    return _union_find(label, i, j)


def _compress(label: np.ndarray) -> np.ndarray:
    """Pointer jumping until every node points at its root (a node that points at itself)."""
    while True:
        up = label[label]
        if np.array_equal(up, label):
            return label
        label = up


def _union_find(label: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """:func:`_components` finished one edge at a time (roots stay the smallest nodes)."""
    parent = label.tolist()

    def root(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]  # path halving
            x = parent[x]
        return x

    for a, b in zip(i.tolist(), j.tolist(), strict=True):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return _compress(np.asarray(parent, dtype=label.dtype))


def _group_unions(geoms: np.ndarray, group: np.ndarray) -> np.ndarray:
    """The union of each group of ``geoms`` (one geometry per distinct label in ``group``).

    Groups are padded into rows with None (which a union ignores) and united row by row with
    one ``shapely.union_all(..., axis=1)`` per size class (sizes rounded up to a power of two),
    so the padding stays under half of each class and a large group does not widen the rest.
    Groups come out in the order of their labels.
    """
    order = np.argsort(group, kind="stable")
    geoms, group = geoms[order], group[order]
    starts = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
    sizes = np.diff(np.r_[starts, len(group)])
    column = np.arange(len(group)) - np.repeat(starts, sizes)
    row = np.repeat(np.arange(len(starts)), sizes)
    size_class = np.ceil(np.log2(sizes)).astype(int)
    out = np.empty(len(starts), dtype=object)
    for c in np.unique(size_class):
        rows = np.flatnonzero(size_class == c)
        pick = np.flatnonzero(size_class[row] == c)
        table = np.full((len(rows), int(sizes[rows].max())), None, dtype=object)
        table[np.searchsorted(rows, row[pick]), column[pick]] = geoms[pick]
        out[rows] = shapely.union_all(table, axis=1)
    return out


def _polygon_parts(geoms: np.ndarray) -> np.ndarray:
    """The polygons with area among the parts of polygonal geometries (a flat object array)."""
    parts = shapely.get_parts(geoms)
    keep = (shapely.get_type_id(parts) == 3) & (shapely.area(parts) > 0.0)
    return np.asarray(parts[keep], dtype=object)

"""Building an Environment from many obstacles: the merge and the bulk validation.

The environment merges only the obstacles that meet another one (an STRtree query, connected
components, one union per group) and validates all plain vertex lists in one pass. The oracles
here are written the plain way: one ``shapely.union_all`` of every obstacle clipped to the room
for the merge, a breadth-first search for the components, and :func:`as_polygon` called on
each input alone for the validation (results and error messages alike).
"""

from __future__ import annotations

import math
import pickle
from collections import deque

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

import visplan
from visplan.environment import _components, _group_unions
from visplan.errors import SceneError
from visplan.geometry import as_polygon, as_polygons, polygons_of
from visplan.testing import random_polygon

W, H = 20.0, 15.0
BOUNDARY = [[0.0, 0.0], [W, 0.0], [W, H], [0.0, H]]
#: Vertices computed by a union may move by a few ulps with the order of the overlays.
CLOSE = 1e-9


def _as_input(rng: np.random.Generator, poly: Polygon) -> object:
    """The polygon in one of the forms a user may pass, in either orientation."""
    ring = np.asarray(poly.exterior.coords)[:-1]
    if rng.random() < 0.3:
        ring = ring[::-1]
    form = rng.integers(6)
    if form == 0:
        return ring.tolist()  # plain lists of floats
    if form == 1:
        return [*ring.tolist(), ring[0].tolist()]  # closed ring
    if form == 2:
        return [tuple(v) for v in ring.tolist()]  # tuples
    if form == 3:
        return ring  # a numpy array
    if form == 4:
        return Polygon(ring)
    return [list(map(np.float64, v)) for v in ring]  # numpy scalars in lists


def crowded_obstacles(seed: int) -> list[object]:
    """Random obstacles in the room that overlap, touch along edges and at corners, nest,
    chain into a long group, enclose a pocket and touch the walls."""
    rng = np.random.default_rng(seed)
    shapes: list[Polygon] = []
    for _ in range(40):  # dense random blobs: many overlap
        c = (rng.uniform(2.0, W - 2.0), rng.uniform(2.0, H - 2.0))
        shapes.append(
            random_polygon(
                rng, c, rng.uniform(0.3, 1.2), int(rng.integers(3, 9)), convex=rng.random() < 0.5
            )
        )
    x, y = float(rng.integers(2, 6)), float(rng.integers(2, 5))
    shapes += [box(x, y, x + 1, y + 1), box(x + 1, y, x + 2, y + 1)]  # sharing an edge
    shapes += [box(x, y + 3, x + 1, y + 4), box(x + 1, y + 4, x + 2, y + 5)]  # corner to corner
    big = random_polygon(rng, (14.0, 11.0), 1.5, 7, convex=True)
    shapes += [big, big.buffer(-0.5, join_style="mitre")]  # nested
    shapes += [box(2 + 0.3 * k, 12.0, 2.5 + 0.3 * k, 12.5) for k in range(40)]  # one chain of 40
    shapes += [
        box(15, 2, 18, 2.5),
        box(15, 4, 18, 4.5),
        box(15, 2, 15.5, 4.5),
        box(17.5, 2, 18, 4.5),
    ]
    shapes += [box(0.0, 7.0, 0.8, 7.6), box(W - 0.5, 0.0, W, 0.5)]  # on the wall, in a corner
    shapes = [s for s in shapes if s.is_valid]
    order = rng.permutation(len(shapes))
    return [_as_input(rng, shapes[k]) for k in order]


def _plain(value: object) -> list[list[float]]:
    """The vertices as lists of Python floats."""
    ring = value.exterior.coords if isinstance(value, Polygon) else value
    return np.asarray(ring, dtype=float).tolist()


def plain_merge(boundary: Polygon, obstacles: list[object]) -> list[Polygon]:
    """The oracle: one union of every obstacle, clipped to the room, parts with area."""
    polys = [
        Polygon(np.asarray(o.exterior.coords if isinstance(o, Polygon) else o, dtype=float))
        for o in obstacles
    ]
    union = shapely.union_all(polys).intersection(boundary).simplify(0.0)
    return [p for p in polygons_of(union) if p.area > 0.0]


def _sym_area(a: Polygon, b: Polygon) -> float:
    return float(shapely.area(shapely.symmetric_difference(a, b)))


@pytest.mark.parametrize("seed", range(12))
def test_obstacles_and_free_space_are_those_of_one_plain_union(seed: int) -> None:
    obstacles = crowded_obstacles(seed)
    if seed % 2:  # all plain lists: the one-array path
        obstacles = [_plain(o) for o in obstacles]
    env = visplan.Environment(BOUNDARY, obstacles)
    expected = plain_merge(env.boundary, obstacles)
    assert len(env.obstacles) == len(expected)
    # A bijection: each merged obstacle is the same region as exactly one part of the union.
    taken: set[int] = set()
    for got in env.obstacles:
        k = min(range(len(expected)), key=lambda m: _sym_area(got, expected[m]))
        assert k not in taken
        taken.add(k)
        assert _sym_area(got, expected[k]) < CLOSE
        assert shapely.hausdorff_distance(got, expected[k]) < CLOSE
        # No seam vertices left over, and counter-clockwise exteriors with clockwise holes.
        assert len(got.exterior.coords) == len(expected[k].exterior.coords)
        assert len(got.interiors) == len(expected[k].interiors)
        assert got.exterior.is_ccw and not any(r.is_ccw for r in got.interiors)
    free = env.boundary.difference(shapely.union_all(expected))
    assert _sym_area(env.free_space, free) < CLOSE
    assert len(polygons_of(env.free_space)) == len(polygons_of(free))
    assert sum(len(p.interiors) for p in polygons_of(env.free_space)) == sum(
        len(p.interiors) for p in polygons_of(free)
    )
    assert env.obstacle_union.geom_type in ("Polygon", "MultiPolygon")
    assert abs(env.obstacle_union.area - sum(p.area for p in expected)) < CLOSE


def test_the_hand_made_cases_merge_as_drawn() -> None:
    two = box(1, 1, 2, 2), box(2, 1, 3, 2)  # an edge shared: one 2 x 1 rectangle
    corner = box(5, 1, 6, 2), box(6, 2, 7, 3)  # a corner shared: two polygons, one pinch point
    nested = box(1, 5, 4, 8), box(2, 6, 3, 7)  # inside another: swallowed
    frame = box(8, 5, 11, 5.5), box(8, 7.5, 11, 8), box(8, 5, 8.5, 8), box(10.5, 5, 11, 8)
    lone = Polygon([(14, 1), (15, 1), (14.5, 2)])
    env = visplan.Environment(BOUNDARY, [*two, *corner, *nested, *frame, lone])
    areas = sorted(round(p.area, 9) for p in env.obstacles)
    assert areas == sorted([2.0, 1.0, 1.0, 9.0, 5.0, 0.5])
    assert sorted(len(p.exterior.coords) - 1 for p in env.obstacles) == [3, 4, 4, 4, 4, 4]
    (framed,) = (p for p in env.obstacles if len(p.interiors))
    assert math.isclose(Polygon(framed.interiors[0]).area, 4.0)  # the enclosed pocket
    assert env.pinch_points.tolist() == [[6.0, 2.0]]
    # A lone obstacle passes through untouched (no union, no reorientation).
    (kept,) = (p for p in env.obstacles if len(p.exterior.coords) == 4)
    assert shapely.equals_exact(kept, as_polygon(lone), 0.0)


def test_obstacles_that_poke_through_a_wall_by_a_hair_are_clipped() -> None:
    hair = 1e-10 * W
    env = visplan.Environment(BOUNDARY, [box(-hair, 1, 1, 2), box(1, 1, 2, 2), box(5, -hair, 6, 1)])
    assert len(env.obstacles) == 2
    assert all(env.boundary.covers(p) for p in env.obstacles)
    assert all(p.exterior.is_ccw for p in env.obstacles)


def _bfs_components(n: int, i: np.ndarray, j: np.ndarray) -> list[set[int]]:
    adj: list[list[int]] = [[] for _ in range(n)]
    for a, b in zip(i.tolist(), j.tolist(), strict=True):
        adj[a].append(b)
        adj[b].append(a)
    seen = [False] * n
    out = []
    for s in range(n):
        if seen[s]:
            continue
        seen[s] = True
        comp, todo = {s}, deque([s])
        while todo:
            for b in adj[todo.popleft()]:
                if not seen[b]:
                    seen[b] = True
                    comp.add(b)
                    todo.append(b)
        out.append(comp)
    return out


@pytest.mark.parametrize("rounds", [32, 1, 0])
@pytest.mark.parametrize("seed", range(20))
def test_components_are_those_of_a_breadth_first_search(seed: int, rounds: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    m = int(rng.integers(0, 2 * n))
    i, j = rng.integers(0, n, m), rng.integers(0, n, m)
    if seed % 4 == 0:  # a long path in scrambled order: many rounds of label passing
        perm = rng.permutation(n)
        i, j = perm[:-1], perm[1:]
    label = _components(n, i, j, rounds)  # 1 and 0: finished by the sequential union-find
    groups: dict[int, set[int]] = {}
    for node, lab in enumerate(label.tolist()):
        groups.setdefault(lab, set()).add(node)
    assert sorted(map(sorted, groups.values())) == sorted(map(sorted, _bfs_components(n, i, j)))
    assert all(lab == min(g) for lab, g in groups.items())


def test_hooking_needs_no_sequential_finish_on_a_long_chain(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Label passing without hooking roots needs one round per node on a path in random order;
    # hooking stays within the rounds, so the sequential finish is never reached.
    def finish(*_: object) -> None:
        raise AssertionError("the hooking rounds did not converge")

    monkeypatch.setattr(visplan.environment, "_union_find", finish)
    rng = np.random.default_rng(7)
    order = rng.permutation(20_000)
    label = _components(len(order), order[:-1], order[1:])
    assert (label == 0).all()


def test_a_long_shuffled_chain_of_obstacles_becomes_one() -> None:
    rng = np.random.default_rng(8)
    chain = [
        box(0.5 + 0.01 * k, 7.0 + 0.2 * math.sin(k / 50), 0.52 + 0.01 * k, 7.5) for k in range(1900)
    ]
    chain = [chain[k] for k in rng.permutation(len(chain))]
    env = visplan.Environment(BOUNDARY, [np.asarray(c.exterior.coords).tolist() for c in chain])
    (merged,) = env.obstacles
    assert _sym_area(merged, shapely.union_all(chain)) < CLOSE
    assert merged.exterior.is_ccw


def test_group_unions_match_one_union_per_group() -> None:
    rng = np.random.default_rng(3)
    sizes = [1, 2, 3, 4, 5, 9, 17, 33]
    geoms, group = [], []
    for g, k in enumerate(sizes):
        for _ in range(k):
            geoms.append(shapely.Point(10 * g + rng.uniform(0, 2), rng.uniform(0, 2)).buffer(1))
            group.append(100 - g)  # labels need not be in order
    perm = rng.permutation(len(geoms))
    got = _group_unions(np.asarray(geoms, dtype=object)[perm], np.asarray(group)[perm])
    for g, union in zip(sorted(set(group)), got, strict=True):
        want = shapely.union_all([geoms[m] for m in range(len(geoms)) if group[m] == g])
        assert _sym_area(union, want) < 1e-9


GOOD = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
BAD = {
    "bool": ([[0, 0], [True, 0], [1, 1], [0, 1]], "vertex 1: expected a number, got bool True"),
    "nan": ([[0, 0], [math.nan, 0], [1, 1], [0, 1]], "vertex 1: coordinate nan is not finite"),
    "inf": ([[0, 0], [1, 0], [1, math.inf], [0, 1]], "vertex 2: coordinate inf is not finite"),
    "huge": ([[0, 0], [1e8, 0], [1, 1], [0, 1]], "vertex 1: coordinate 1e+08 exceeds the limit"),
    "big int": ([[0, 0], [10**400, 0], [1, 1], [0, 1]], "is not representable as a float"),
    "string": ([[0, 0], ["1", 0], [1, 1], [0, 1]], "vertex 1: expected a number, got str '1'"),
    "two vertices": ([[0, 0], [1, 0]], "at least 3 distinct vertices, got 2"),
    "closed two": ([[0, 0], [1, 0], [0, 0]], "at least 3 distinct vertices, got 2"),
    "repeated two": ([[0, 0], [1, 0], [0, 0], [1, 0]], "at least 3 distinct vertices, got 2"),
    "collinear": ([[0, 0], [1, 0], [2, 0]], "the polygon has zero area"),
    "bow tie": ([[0, 0], [1, 1], [1, 0], [0, 1]], "the polygon intersects itself"),
    "3-d": ([[0, 0, 0], [1, 0, 0], [1, 1, 0]], "vertex 0: expected 2 coordinates, got 3"),
    "scalar vertex": ([[0, 0], 5, [1, 1]], "vertex 1: expected [x, y], got int"),
    "none": (None, "expected a list of [x, y] vertices, got NoneType"),
    "holes": (box(0, 0, 3, 3).difference(box(1, 1, 2, 2)), "polygons with holes are not supported"),
    "a line": (shapely.LineString([(0, 0), (1, 1)]), "expected a Polygon, got LineString"),
}


@pytest.mark.parametrize("kind", sorted(BAD))
@pytest.mark.parametrize("at", [0, 37, 99])
def test_a_bad_obstacle_among_many_is_named_with_its_reason(kind: str, at: int) -> None:
    value, reason = BAD[kind]
    obstacles: list[object] = [
        [[x + 3.0 * (k % 6), y + 2.0 * (k // 6) + 0.5] for x, y in GOOD] for k in range(100)
    ]
    boundary = [[-1.0, -1.0], [30.0, -1.0], [30.0, 40.0], [-1.0, 40.0]]
    obstacles[at] = value
    with pytest.raises(SceneError) as err:
        visplan.Environment(boundary, obstacles)
    assert str(err.value).startswith(f"obstacles[{at}]: ")
    assert reason in str(err.value)
    # The message is the one the per-polygon validator gives for that input alone.
    with pytest.raises(SceneError) as alone:
        as_polygon(value, f"obstacles[{at}]")
    assert str(err.value) == str(alone.value)
    # With names, and a second bad one later: the first is reported.
    later = [*obstacles, BAD["bow tie"][0]]
    names = [f"desk-{k}" for k in range(len(later))]
    with pytest.raises(SceneError, match=f"^desk-{at}: "):
        visplan.Environment(boundary, later, names=names)


def test_the_vertex_limit_applies_in_bulk(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(visplan.geometry, "MAX_VERTICES", 5)
    ring = [[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 7, endpoint=False)]
    with pytest.raises(SceneError, match=r"^p1: 7 vertices, more than the limit of 5"):
        as_polygons([GOOD, ring], ["p0", "p1"])
    # A closed ring may carry its repeated first vertex on top of the limit.
    assert len(as_polygons([GOOD, ring[:5] + ring[:1]], ["p0", "p1"])[1].exterior.coords) == 6


@pytest.mark.parametrize("seed", range(6))
def test_bulk_validation_gives_what_each_polygon_alone_gives(seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = crowded_obstacles(seed)
    values += [
        [[0, 0], [1, 0], [1, 0], [1, 1], [0, 1]],  # a repeated vertex (dropped, then valid)
        [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0], [0, 0]],  # closed twice
        [[0, 0], [0, 1], [1, 1], [1, 0]],  # clockwise, ints
        [[1e7, 1e7], [1e7 - 1, 1e7], [1e7 - 1, 1e7 - 1]],  # at the coordinate limit
    ]
    values = [values[k] for k in rng.permutation(len(values))]
    if seed % 2:  # all plain lists: the one-array path
        values = [_plain(v) for v in values]
    names = [f"o{k}" for k in range(len(values))]
    got = as_polygons(values, names)
    want = [as_polygon(v, n) for v, n in zip(values, names, strict=True)]
    assert all(shapely.equals_exact(got, want, 0.0))
    assert all(p.exterior.is_ccw for p in got)


def test_the_lazy_union_is_kept_read_only_and_rebuilt_after_pickling() -> None:
    env = visplan.Environment(BOUNDARY, crowded_obstacles(0))
    union = env.obstacle_union
    assert env.obstacle_union is union  # built once
    assert _sym_area(union, shapely.union_all(env.obstacles)) < CLOSE
    with pytest.raises(AttributeError, match="immutable"):
        env.obstacle_union = Polygon()  # type: ignore[misc]
    again = pickle.loads(pickle.dumps(env))
    assert len(again.obstacles) == len(env.obstacles)
    assert _sym_area(again.obstacle_union, union) < CLOSE
    assert visplan.Environment(BOUNDARY).obstacle_union.is_empty
    one = visplan.Environment(BOUNDARY, [box(1, 1, 2, 2)])
    assert one.obstacle_union is one.obstacles[0]

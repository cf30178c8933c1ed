"""Scene files and the Environment constructor: every validation rule, from a file and from Python.

Each malformed case is checked for the error type (SceneError, a ValueError), for the entry's
name in the message and for the reason; from a file, the message also starts with the path.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from shapely.geometry import Point, Polygon, box

import visplan
from visplan import Environment, SceneError, load_scene, scene_from_dict

SQUARE = [[0, 0], [10, 0], [10, 8], [0, 8]]


def valid_scene() -> dict[str, Any]:
    """A small valid scene; each test breaks one thing in a copy."""
    return {
        "name": "test-room",
        "boundary": copy.deepcopy(SQUARE),
        "wall_height": 2.5,
        "doors": [{"name": "door", "at": [[10, 3], [10, 4]]}],
        "obstacles": [
            {
                "name": "desk",
                "kind": "desk",
                "height": 0.75,
                "polygon": [[1, 1], [3, 1], [3, 2], [1, 2]],
            },
            {
                "name": "shelf",
                "kind": "bookshelf",
                "height": 2.0,
                "polygon": [[5, 5], [7, 5], [7, 5.4], [5, 5.4]],
            },
        ],
        "regions": {"goal": [[8, 3], [9, 3], [9, 4], [8, 4]]},
        "poses": {"start": [1, 6, 0.0]},
    }


def _write(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _set(data: dict[str, Any], keys: tuple[Any, ...], value: Any) -> dict[str, Any]:
    d = copy.deepcopy(data)
    target = d
    for k in keys[:-1]:
        target = target[k]
    target[keys[-1]] = value
    return d


def _delete(data: dict[str, Any], keys: tuple[Any, ...]) -> dict[str, Any]:
    d = copy.deepcopy(data)
    target = d
    for k in keys[:-1]:
        target = target[k]
    del target[keys[-1]]
    return d


NAN = float("nan")
INF = float("inf")

# (id, how to break the scene, words the message must contain)
MALFORMED = [
    (
        "boundary-2-vertices",
        lambda d: _set(d, ("boundary",), [[0, 0], [1, 0]]),
        ["boundary", "at least 3"],
    ),
    (
        "obstacle-2-vertices",
        lambda d: _set(d, ("obstacles", 0, "polygon"), [[1, 1], [2, 2]]),
        ["'desk'", "at least 3"],
    ),
    (
        "obstacle-repeated-vertices",
        lambda d: _set(d, ("obstacles", 0, "polygon"), [[1, 1], [2, 2], [1, 1], [2, 2]]),
        ["'desk'", "at least 3"],
    ),
    (
        "region-nan",
        lambda d: _set(d, ("regions", "goal"), [[8, 3], [NAN, 3], [9, 4]]),
        ["'goal'", "not finite"],
    ),
    ("boundary-inf", lambda d: _set(d, ("boundary", 1), [INF, 0]), ["boundary", "not finite"]),
    (
        "obstacle-huge",
        lambda d: _set(d, ("obstacles", 1, "polygon", 0), [1e300, 5]),
        ["'shelf'", "exceeds"],
    ),
    (
        "self-intersecting",
        lambda d: _set(d, ("obstacles", 0, "polygon"), [[1, 1], [3, 2], [3, 1], [1, 2]]),
        ["'desk'", "intersects itself"],
    ),
    (
        "zero-area",
        lambda d: _set(d, ("obstacles", 1, "polygon"), [[5, 5], [6, 5], [7, 5]]),
        ["'shelf'", "zero area"],
    ),
    (
        "obstacle-outside",
        lambda d: _set(d, ("obstacles", 1, "polygon"), [[9, 5], [12, 5], [12, 6], [9, 6]]),
        ["'shelf'", "outside the boundary"],
    ),
    (
        "obstacle-far-outside",
        lambda d: _set(d, ("obstacles", 1, "polygon"), [[20, 5], [22, 5], [22, 6], [20, 6]]),
        ["'shelf'", "outside the boundary"],
    ),
    (
        "region-in-obstacle",
        lambda d: _set(d, ("regions", "goal"), [[2, 1.5], [4, 1.5], [4, 3]]),
        ["'goal'", "outside free space"],
    ),
    (
        "region-outside-room",
        lambda d: _set(d, ("regions", "goal"), [[9, 3], [11, 3], [11, 4]]),
        ["'goal'", "outside free space"],
    ),
    (
        "pose-in-obstacle",
        lambda d: _set(d, ("poses", "start"), [2, 1.5, 0]),
        ["'start'", "not in free space"],
    ),
    ("pose-two-numbers", lambda d: _set(d, ("poses", "start"), [2, 1.5]), ["'start'", "3 numbers"]),
    (
        "duplicate-obstacle-name",
        lambda d: _set(d, ("obstacles", 1, "name"), "desk"),
        ["obstacles[1]", "duplicate obstacle name"],
    ),
    (
        "duplicate-door-name",
        lambda d: _set(
            d,
            ("doors",),
            [{"name": "a", "at": [[10, 1], [10, 2]]}, {"name": "a", "at": [[10, 5], [10, 6]]}],
        ),
        ["doors[1]", "duplicate door name"],
    ),
    (
        "pose-named-like-region",
        lambda d: _set(d, ("poses", "goal"), [1, 6, 0]),
        ["'goal'", "used by a region"],
    ),
    ("unknown-top-key", lambda d: _set(d, ("obstacels",), []), ["top level", "'obstacels'"]),
    (
        "unknown-obstacle-key",
        lambda d: _set(d, ("obstacles", 0, "hieght"), 1.0),
        ["'desk'", "'hieght'"],
    ),
    ("unknown-door-key", lambda d: _set(d, ("doors", 0, "width"), 1.0), ["doors[0]", "'width'"]),
    ("missing-boundary", lambda d: _delete(d, ("boundary",)), ["missing", "'boundary'"]),
    (
        "missing-polygon",
        lambda d: _delete(d, ("obstacles", 0, "polygon")),
        ["'desk'", "missing", "'polygon'"],
    ),
    (
        "boundary-is-string",
        lambda d: _set(d, ("boundary",), "square"),
        ["boundary", "expected a list"],
    ),
    (
        "height-is-string",
        lambda d: _set(d, ("obstacles", 0, "height"), "tall"),
        ["'desk'", "height", "expected a number"],
    ),
    (
        "height-negative",
        lambda d: _set(d, ("obstacles", 0, "height"), -1),
        ["'desk'", "height", "positive"],
    ),
    (
        "vertex-is-string",
        lambda d: _set(d, ("obstacles", 0, "polygon", 2), "3,2"),
        ["'desk'", "vertex 2"],
    ),
    (
        "coordinate-is-bool",
        lambda d: _set(d, ("obstacles", 0, "polygon", 2), [True, 2]),
        ["'desk'", "expected a number"],
    ),
    (
        "regions-is-list",
        lambda d: _set(d, ("regions",), [[8, 3], [9, 3], [9, 4]]),
        ["regions", "mapping"],
    ),
    (
        "obstacles-is-mapping",
        lambda d: _set(d, ("obstacles",), {"desk": [[1, 1]]}),
        ["obstacles", "expected a list"],
    ),
    (
        "unknown-kind",
        lambda d: _set(d, ("obstacles", 0, "kind"), "sofa"),
        ["'desk'", "'sofa'", "valid kinds"],
    ),
    (
        "door-off-the-wall",
        lambda d: _set(d, ("doors", 0, "at"), [[9, 3], [9, 4]]),
        ["'door'", "from the boundary"],
    ),
    ("door-one-point", lambda d: _set(d, ("doors", 0, "at"), [[10, 3]]), ["'door'", "two points"]),
    ("name-empty", lambda d: _set(d, ("name",), ""), ["name", "non-empty"]),
    ("top-is-list", lambda d: [d], ["top level", "mapping"]),
]


@pytest.mark.parametrize(
    ("breaker", "words"), [m[1:] for m in MALFORMED], ids=[m[0] for m in MALFORMED]
)
def test_malformed_scene_from_python(breaker: Any, words: list[str]) -> None:
    with pytest.raises(SceneError) as info:
        scene_from_dict(breaker(valid_scene()), "room.yaml")
    message = str(info.value)
    assert message.startswith("room.yaml: ")
    for w in words:
        assert w in message, (w, message)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    ("breaker", "words"), [m[1:] for m in MALFORMED], ids=[m[0] for m in MALFORMED]
)
def test_malformed_scene_from_file(tmp_path: Path, breaker: Any, words: list[str]) -> None:
    path = _write(tmp_path, breaker(valid_scene()))
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert message.startswith(str(path))
    for w in words:
        assert w in message, (w, message)


def test_valid_scene_loads_from_file_and_python(tmp_path: Path) -> None:
    from_dict = scene_from_dict(valid_scene())
    from_file = load_scene(_write(tmp_path, valid_scene()))
    for scene in (from_dict, from_file):
        assert scene.name == "test-room"
        assert scene.wall_height == 2.5
        assert [o.name for o in scene.obstacles] == ["desk", "shelf"]
        assert scene.obstacles[1].kind == "bookshelf"
        assert scene.doors[0].width == pytest.approx(1.0)
        assert scene.region("goal").area == pytest.approx(1.0)
        assert scene.pose("start") == (1.0, 6.0, 0.0)
        # 80 m^2 room, 2 + 0.8 m^2 of furniture.
        assert scene.environment.free_space.area == pytest.approx(80 - 2 - 0.8)


def test_duplicate_yaml_keys_are_errors(tmp_path: Path) -> None:
    path = tmp_path / "dup.yaml"
    path.write_text(
        "name: a\nboundary: [[0, 0], [1, 0], [1, 1]]\nregions:\n"
        "  goal: [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]]\n"
        "  goal: [[0.5, 0.1], [0.6, 0.1], [0.6, 0.2]]\n"
    )
    with pytest.raises(SceneError, match=r"dup\.yaml: line 5: duplicate key 'goal'"):
        load_scene(path)


def test_malformed_yaml_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("name: a\nboundary: [[0, 0], [1, 0]\n")
    with pytest.raises(SceneError, match=r"bad\.yaml: line \d+: malformed YAML"):
        load_scene(path)


def test_missing_file_lists_shipped_scenes(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match=r"no such scene file .*cornell_lab"):
        load_scene(tmp_path / "nope.yaml")


def test_unknown_region_and_pose_names() -> None:
    scene = scene_from_dict(valid_scene(), "room.yaml")
    with pytest.raises(
        SceneError, match=r"room\.yaml: unknown region 'gaol' \(known regions: goal"
    ):
        scene.region("gaol")
    with pytest.raises(SceneError, match=r"unknown pose 'stat' \(known poses: start"):
        scene.pose("stat")


def test_shipped_scene_found_by_bare_name_from_any_directory(
    tmp_path: Path, monkeypatch: Any
) -> None:
    monkeypatch.chdir(tmp_path)
    for name in ("cornell_lab", "lab", "office", "warehouse.yaml"):
        assert load_scene(name).environment.free_space.area > 0
    assert {"cornell_lab", "office", "warehouse"} <= set(visplan.available_scenes())


@pytest.mark.parametrize(
    "path", ["scenes/cornell_lab.yaml", "/nonexistent/office.yaml", "./office.yaml"]
)
def test_a_path_that_does_not_exist_is_an_error(
    tmp_path: Path, monkeypatch: Any, path: str
) -> None:
    """A path with a folder never falls back to the shipped file of the same name."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SceneError, match="no such scene file") as info:
        load_scene(path)
    assert str(info.value).startswith(path)


def test_a_local_file_wins_over_the_shipped_one(tmp_path: Path, monkeypatch: Any) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "office.yaml").write_text(
        "name: my-office\nboundary: [[0, 0], [3, 0], [3, 2], [0, 2]]\n"
    )
    assert load_scene("office.yaml").name == "my-office"
    assert load_scene("office").name == "open-plan-office"  # the bare name: the shipped one


# -- the Environment constructor ------------------------------------------------------------


def test_touching_and_overlapping_obstacles_merge() -> None:
    a = [[1, 1], [2, 1], [2, 2], [1, 2]]
    touching = [[2, 1], [3, 1], [3, 2], [2, 2]]
    overlapping = [[2.5, 1.5], [4, 1.5], [4, 3], [2.5, 3]]
    far = [[6, 6], [7, 6], [7, 7]]
    env = Environment(SQUARE, [a, touching, overlapping, far])
    assert len(env.obstacles) == 2
    union_area = Polygon(a).union(Polygon(touching)).union(Polygon(overlapping)).area
    assert sorted(o.area for o in env.obstacles) == pytest.approx(sorted([0.5, union_area]))
    assert env.free_space.area == pytest.approx(80 - union_area - 0.5)


def test_vertex_order_does_not_matter() -> None:
    ccw = [[1, 1], [3, 1], [3, 2], [2, 3], [1, 2]]
    cw = list(reversed(ccw))
    e1 = Environment(SQUARE, [ccw])
    e2 = Environment(list(reversed(SQUARE)), [cw])
    assert e1.boundary.exterior.is_ccw and e2.boundary.exterior.is_ccw
    assert e1.obstacles[0].exterior.is_ccw and e2.obstacles[0].exterior.is_ccw
    assert e1.free_space.symmetric_difference(e2.free_space).area == pytest.approx(0.0)


def test_ring_of_obstacles_encloses_a_pocket() -> None:
    ring = box(2, 2, 6, 6).difference(box(3, 3, 5, 5))
    pieces = [ring.intersection(box(0, 0, 4, 10)), ring.intersection(box(4, 0, 10, 10))]
    env = Environment(SQUARE, [list(p.exterior.coords) for p in pieces])
    assert len(env.obstacles) == 1 and len(env.obstacles[0].interiors) == 1
    assert env.is_free(4, 4) and not env.is_free(2.5, 4) and env.is_free(1, 1)
    # Edges count the pocket's ring too: 4 (room) + 4 (outer) + 4 (pocket).
    assert env.n_vertices == 12


def test_obstacle_touching_the_boundary_is_allowed() -> None:
    env = Environment(SQUARE, [[[0, 0], [2, 0], [2, 1], [0, 1]]])
    assert env.free_space.area == pytest.approx(78.0)


def test_free_space_queries() -> None:
    env = Environment(SQUARE, [[[4, 4], [6, 4], [6, 6], [4, 6]]])
    assert env.is_free(1, 1) and env.is_free(4, 5)  # closed: the obstacle's edge is free
    assert not env.is_free(5, 5) and not env.is_free(11, 1)
    assert env.disc_is_free(3, 5, 1.0) and not env.disc_is_free(3, 5, 1.01)
    assert not env.disc_is_free(0.5, 4, 0.6)
    assert env.scale == pytest.approx(math.hypot(10, 8))


def test_validate_target() -> None:
    env = Environment(SQUARE, [[[4, 4], [6, 4], [6, 6], [4, 6]]])
    touching = env.validate_target([[6, 4], [7, 4], [7, 5]])
    assert touching.area == pytest.approx(0.5)
    with pytest.raises(SceneError, match="target: overlaps an obstacle"):
        env.validate_target([[5, 5], [7, 5], [7, 6]])
    with pytest.raises(SceneError, match="lamp: leaves the boundary"):
        env.validate_target([[9, 1], [11, 1], [11, 2]], "lamp")


@pytest.mark.parametrize(
    ("boundary", "obstacles", "words"),
    [
        ([[0, 0], [1, 0]], [], ["boundary", "at least 3"]),
        (SQUARE, [[[1, 1], [2, NAN], [2, 2]]], ["obstacles[0]", "not finite"]),
        (SQUARE, [[[1, 1], [3, 2], [3, 1], [1, 2]]], ["obstacles[0]", "intersects itself"]),
        (SQUARE, [[[20, 1], [22, 1], [22, 2]]], ["obstacles[0]", "outside the boundary"]),
        (SQUARE, "desk", ["obstacles", "expected a list"]),
        (Point(0, 0), [], ["boundary", "expected a Polygon"]),
        (SQUARE, [box(1, 1, 3, 3).difference(box(1.5, 1.5, 2, 2))], ["obstacles[0]", "holes"]),
    ],
)
def test_environment_rejects(boundary: Any, obstacles: Any, words: list[str]) -> None:
    with pytest.raises(SceneError) as info:
        Environment(boundary, obstacles)
    for w in words:
        assert w in str(info.value)


def test_regions_and_poses_are_read_only_and_pickle() -> None:
    import pickle

    scene = load_scene("cornell_lab")
    with pytest.raises(TypeError):
        scene.regions["doorway"] = scene.region("beside-door")  # type: ignore[index]
    with pytest.raises(TypeError):
        scene.poses["tommy-west"] = (0.0, 0.0, 0.0)  # type: ignore[index]
    with pytest.raises(AttributeError):
        scene.regions.pop("doorway")  # type: ignore[attr-defined]
    # A dict handed to the constructor is copied: changing it later changes nothing.
    source = {"goal": scene.region("doorway")}
    made = dataclasses.replace(scene, regions=source)
    source["other"] = scene.region("beside-door")
    assert set(made.regions) == {"goal"}
    # The read-only mapping itself pickles (a MappingProxyType would not).
    from visplan.scene import ReadOnlyMapping

    restored = pickle.loads(pickle.dumps(ReadOnlyMapping(dict(scene.poses))))
    assert isinstance(restored, ReadOnlyMapping) and restored == scene.poses

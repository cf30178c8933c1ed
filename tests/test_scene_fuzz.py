"""Random garbage into the scene loader and the Environment constructor: only SceneError comes out.

The property: for any input, ``scene_from_dict``, ``load_scene`` and ``Environment`` either
return normally or raise SceneError; never another exception, never a hang. Garbage includes
values shared many times over (what YAML aliases build: small in memory, huge when walked),
hostile names (control characters, escape sequences, long strings) and YAML text with
anchors and aliases.
"""

from __future__ import annotations

import contextlib
import copy
import math
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from visplan import Environment, SceneError, load_scene, scene_from_dict

numbers = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1e308, -1e308, 1e-308, math.nan, 5, 2.5]),
)
leaves = st.one_of(numbers, st.text(max_size=8), st.booleans(), st.none())
garbage = st.recursive(
    leaves,
    lambda children: st.one_of(
        st.lists(children, max_size=6),
        st.dictionaries(st.one_of(st.text(max_size=8), st.integers()), children, max_size=5),
    ),
    max_leaves=30,
)
points = st.lists(st.tuples(numbers, numbers).map(list), max_size=7)

# Values shared many times over: `[child] * n` nested, as YAML aliases build them. Expanded,
# these reach far past visplan.scene.MAX_NODES.
shared = st.recursive(
    leaves,
    lambda children: st.builds(lambda c, n: [c] * n, children, st.integers(1, 40)),
    max_leaves=8,
)
hostile_names = st.one_of(
    st.text(alphabet=st.characters(codec="utf-8"), max_size=20),
    st.sampled_from(["\x1b[31m", "a\nb", "\x9b2J", "\x00", " ", "", "x" * 100_000]),
)

KEYS = [
    "name",
    "boundary",
    "wall_height",
    "doors",
    "obstacles",
    "regions",
    "poses",
    "description",
    "kind",
    "height",
    "polygon",
    "at",
]

VALID: dict[str, Any] = {
    "name": "fuzz",
    "boundary": [[0, 0], [10, 0], [10, 8], [0, 8]],
    "doors": [{"name": "door", "at": [[10, 3], [10, 4]]}],
    "obstacles": [
        {
            "name": "desk",
            "kind": "desk",
            "height": 0.75,
            "polygon": [[1, 1], [3, 1], [3, 2], [1, 2]],
        }
    ],
    "regions": {"goal": [[8, 3], [9, 3], [9, 4], [8, 4]]},
    "poses": {"start": [1, 6, 0.0]},
}


def _only_scene_error(fn: Any, *args: Any) -> None:
    with contextlib.suppress(SceneError):
        fn(*args)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(garbage)
def test_garbage_scene_dict(data: Any) -> None:
    _only_scene_error(scene_from_dict, data, "fuzz.yaml")


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(KEYS), garbage, max_size=8))
def test_garbage_under_real_keys(data: dict[str, Any]) -> None:
    _only_scene_error(scene_from_dict, data, "fuzz.yaml")


def _paths(d: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out += _paths(v, (*prefix, i))
    return out


VALID_PATHS = _paths(VALID)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(VALID_PATHS), garbage), min_size=1, max_size=3))
def test_one_entry_replaced_by_garbage(edits: list[tuple[tuple[Any, ...], Any]]) -> None:
    data = copy.deepcopy(VALID)
    for path, value in edits:
        target: Any = data
        try:
            for k in path[:-1]:
                target = target[k]
            target[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit removed this branch
    _only_scene_error(scene_from_dict, data, "fuzz.yaml")


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(points, garbage), st.lists(st.one_of(points, garbage), max_size=4))
def test_garbage_environment(boundary: Any, obstacles: Any) -> None:
    _only_scene_error(Environment, boundary, obstacles)


@settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(st.one_of(garbage, st.text(max_size=200), st.binary(max_size=200)))
def test_garbage_files(tmp_path: Path, content: Any) -> None:
    path = tmp_path / "fuzz.yaml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif isinstance(content, str):
        path.write_text(content)
    else:
        try:
            path.write_text(yaml.safe_dump(content))
        except (yaml.YAMLError, ValueError, OverflowError):
            return
    _only_scene_error(load_scene, path)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(VALID_PATHS), shared)
def test_shared_values_anywhere(path: tuple[Any, ...], value: Any) -> None:
    data = copy.deepcopy(VALID)
    target: Any = data
    for k in path[:-1]:
        target = target[k]
    target[path[-1]] = value
    _only_scene_error(scene_from_dict, data, "fuzz.yaml")


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(["scene", "obstacle", "door", "region", "pose"]),
    hostile_names,
)
def test_hostile_names(where: str, name: str) -> None:
    data = copy.deepcopy(VALID)
    if where == "scene":
        data["name"] = name
    elif where == "obstacle":
        data["obstacles"][0]["name"] = name
    elif where == "door":
        data["doors"][0]["name"] = name
    elif where == "region":
        data["regions"] = {name: data["regions"]["goal"]}
    else:
        data["poses"] = {name: data["poses"]["start"]}
    try:
        scene = scene_from_dict(data, "fuzz.yaml")
    except SceneError as exc:
        assert all(ch.isprintable() for ch in str(exc)) and len(str(exc)) < 1000
    else:  # an accepted name is printable and within the limit
        names = [scene.name, *(o.name for o in scene.obstacles), *(d.name for d in scene.doors),
                 *scene.regions, *scene.poses]  # fmt: skip
        assert all(n.isprintable() and 0 < len(n) <= 200 for n in names)


_ANCHORED = st.lists(
    st.sampled_from(["&a", "*a", "&b [*a, *a]", "*b", "[*b, *b, *b]", "<<: *a", "{", "}", "[",
                     "]", ",", ":", "- ", "\n", "  ", "name", "boundary", "0", "1.5"]),
    max_size=40,
).map(" ".join)  # fmt: skip


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(_ANCHORED)
def test_yaml_with_anchors_and_aliases(tmp_path: Path, text: str) -> None:
    path = tmp_path / "anchors.yaml"
    path.write_text(text)
    _only_scene_error(load_scene, path)


def test_deep_nesting_is_a_scene_error(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text("name: a\nboundary: " + "[" * 5000 + "]" * 5000 + "\n")
    try:
        load_scene(path)
    except SceneError as exc:
        assert "deep.yaml" in str(exc)
    else:  # pragma: no cover - the boundary is not a polygon
        raise AssertionError("a nested empty list is not a boundary")

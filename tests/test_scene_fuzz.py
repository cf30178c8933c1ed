"""Random garbage into the scene loader and the Environment constructor: only SceneError comes out.

The property: for any input, ``scene_from_dict``, ``load_scene`` and ``Environment`` either
return normally or raise SceneError; never another exception, never a hang.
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


def test_deep_nesting_is_a_scene_error(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text("name: a\nboundary: " + "[" * 5000 + "]" * 5000 + "\n")
    try:
        load_scene(path)
    except SceneError as exc:
        assert "deep.yaml" in str(exc)
    else:  # pragma: no cover - the boundary is not a polygon
        raise AssertionError("a nested empty list is not a boundary")

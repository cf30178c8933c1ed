"""docs/scene-format.md and the loader agree: every key, its default and its range, and every
limit, as the dataclasses and constants of visplan.scene declare them; the example loads."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from visplan import scene as scene_module
from visplan.scene import Door, Obstacle, Scene, _file_keys, scene_from_dict

DOC = Path(__file__).resolve().parents[1] / "docs" / "scene-format.md"
TEXT = DOC.read_text()


def _shown(value: object) -> str:
    """How the reference writes a default."""
    if value in ((), []):
        return "[]"
    if value == {}:
        return "{}"
    return '""' if value == "" else str(value)


def _table(heading: str) -> dict[str, list[str]]:
    """The rows of the first table under ``heading``, by the first cell's key."""
    part = TEXT.split(f"## {heading}", 1)[1]
    rows: dict[str, list[str]] = {}
    for line in part.splitlines()[1:]:
        if line.startswith("## "):
            break
        if line.startswith("| `"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            rows[cells[0].strip("`")] = cells
    return rows


@pytest.mark.parametrize(
    ("cls", "heading"),
    [(Scene, "Top-level keys"), (Obstacle, "Obstacles"), (Door, "Doors")],
)
def test_every_key_with_its_default_and_range(cls: type, heading: str) -> None:
    rows = _table(heading)
    keys = _file_keys(cls)
    assert set(rows) == set(keys), (heading, sorted(rows), sorted(keys))
    for key, f in keys.items():
        _, _type, unit, default, rules = rows[key]
        meta = f.metadata
        if meta["required"]:
            assert default == "required", key
        else:
            want = _shown(meta["default"])
            assert default.strip("`") == want.strip("`"), (key, default, want)
        if "range" in meta:
            low, high = meta["range"]
            assert f"({low:g}, {high:g}]" in rules, (key, rules)
        if meta["unit"]:
            assert unit == meta["unit"], (key, unit)


def test_every_obstacle_kind_is_listed() -> None:
    rules = _table("Obstacles")["kind"][-1]
    for kind in scene_module.OBSTACLE_KINDS:
        assert f"`{kind}`" in rules


@pytest.mark.parametrize(
    "constant",
    ["MAX_FILE_BYTES", "MAX_NODES", "MAX_DEPTH", "MAX_POLYGON_VERTICES", "MAX_SCENE_VERTICES",
     "MAX_NAME_LENGTH"],
)  # fmt: skip
def test_every_limit_is_stated_with_its_value(constant: str) -> None:
    rows = {
        cells[-1].strip("`"): cells
        for line in TEXT.split("## Limits", 1)[1].splitlines()
        if line.startswith("| ") and (cells := [c.strip() for c in line.strip("|").split("|")])
    }
    value = getattr(scene_module, constant)
    limit_text = rows[constant][1]
    numbers = [int(n.replace(",", "")) for n in re.findall(r"\d[\d,]*", limit_text)]
    assert value in numbers, (constant, limit_text, value)


def test_the_example_loads() -> None:
    example = TEXT.split("```yaml", 1)[1].split("```", 1)[0]
    scene = scene_from_dict(yaml.safe_load(example), "example")
    assert scene.name == "small-lab" and set(scene.regions) == {"doorway"}
    assert scene.pose("start") == (0.8, 3.2, 0.0)


def test_error_messages_point_to_the_reference() -> None:
    with pytest.raises(scene_module.SceneError, match=re.escape("docs/scene-format.md")):
        scene_from_dict({"name": "x", "boundary": [[0, 0], [1, 0], [1, 1]], "wall_hieght": 3})
    assert scene_module.FORMAT_REFERENCE == "docs/scene-format.md" and DOC.is_file()

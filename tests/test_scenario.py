"""Scenario files (visplan.scenario): loading, defaults and every kind of mistake.

Oracles: the shipped scene's own names and poses (hand-written map facts), hand-written YAML
with one mistake each and the words its message must contain (file, entry, reason).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from visplan import SceneError, load_scene
from visplan.scenario import (
    Expectation,
    LilySettings,
    Scenario,
    available_scenarios,
    load_scenario,
    scenario_from_dict,
)

SHIPPED = [
    "lab_decoys",
    "lab_east",
    "lab_no_lily",
    "lab_people",
    "lab_west",
    "office_side_room",
    "seminar_watch",
]

MINIMAL = """\
name: tiny
scene: cornell_lab
tommy: {start: tommy-west}
goal: doorway
"""


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_shipped_scenarios_are_listed_and_load():
    assert available_scenarios() == SHIPPED
    for name in SHIPPED:
        s = load_scenario(name)
        assert isinstance(s, Scenario)
        assert s.goal in s.scene.regions
        assert s.expect.outcome in ("detected", "not_detected")


def test_by_name_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    a = load_scenario("lab_west")
    c = load_scenario("lab_west.yaml")
    # A path with a folder must exist: it is never replaced by the shipped file of that name.
    with pytest.raises(SceneError, match="no such scenario file"):
        load_scenario("scenarios/lab_west.yaml")
    for s in (c,):
        assert (s.name, s.tommy_start, s.goal, s.lily, s.expect) == (
            a.name,
            a.tommy_start,
            a.goal,
            a.lily,
            a.expect,
        )
    assert a.source == "lab_west"
    assert a.tommy_start == load_scene("cornell_lab").pose("tommy-west")
    assert a.tommy_start_name == "tommy-west"


def test_minimal_file_gets_the_documented_defaults(tmp_path):
    s = load_scenario(_write(tmp_path, MINIMAL))
    assert s.seed == 0
    assert s.lily == LilySettings()  # LILY comes, start from the map
    assert s.lily is not None and s.lily.start is None and s.lily.enter is None
    assert s.people == ()
    assert s.vision.model_distance == 4.0  # the paper's calibration distance
    assert s.vision.camera.width == 320 and s.vision.camera.height == 240
    assert s.vision.camera.hfov == pytest.approx(math.radians(60))
    assert s.expect == Expectation()
    assert s.noise.position_uncertainty == 0.1


def test_pose_by_coordinates_and_lily_never_comes(tmp_path):
    text = MINIMAL.replace("{start: tommy-west}", "{start: [3.5, 6.2, 0.5]}") + (
        "lily: null\nexpect: {outcome: not_detected}\n"
    )
    s = load_scenario(_write(tmp_path, text))
    assert s.tommy_start == (3.5, 6.2, 0.5) and s.tommy_start_name is None
    assert s.lily is None


def test_people_kinds(tmp_path):
    text = MINIMAL + (
        "people:\n"
        "  - {name: a, kind: through-door, door: east-door, start_time: 2}\n"
        "  - {kind: stop-in-door, wait: 3}\n"
        "  - {kind: walk, path: [[1, 1], [2, 2]], speed: 0.8}\n"
    )
    s = load_scenario(_write(tmp_path, text))
    assert [p.kind for p in s.people] == ["through-door", "stop-in-door", "walk"]
    assert [p.name for p in s.people] == ["a", "person-1", "person-2"]
    assert s.people[0].door == "east-door" and s.people[0].start_time == 2.0
    assert s.people[1].wait == 3.0
    assert s.people[2].path == ((1.0, 1.0), (2.0, 2.0))


def test_scenario_is_frozen():
    s = load_scenario("lab_west")
    with pytest.raises(AttributeError):
        s.seed = 3  # type: ignore[misc]


# One mistake each: (replace this, by that) in MINIMAL plus extras, and words the message needs.
BAD = [
    ("goal: doorway\n", "goal: doorway\ncolour: red\n", ["top level", "unknown key 'colour'"]),
    ("goal: doorway\n", "", ["missing required key 'goal'"]),
    ("goal: doorway\n", "goal: door\n", ["goal", "unknown region 'door'", "doorway"]),
    ("{start: tommy-west}", "{start: tommy-north}", ["tommy", "unknown pose 'tommy-north'"]),
    ("{start: tommy-west}", "{start: [5.0, 3.4, 0]}", ["tommy", "not in free space"]),
    ("{start: tommy-west}", "{start: [1, 2]}", ["tommy", "start"]),
    ("{start: tommy-west}", "{start: tommy-west, speed: 2}", ["tommy", "unknown key 'speed'"]),
    ("goal: doorway\n", "goal: doorway\nseed: abc\n", ["seed", "expected an integer"]),
    ("goal: doorway\n", "goal: doorway\nseed: -1\n", ["seed", ">= 0"]),
    ("scene: cornell_lab", "scene: no_such_scene", ["scene", "no such scene file"]),
    (
        "goal: doorway\n",
        "goal: doorway\nlily: {speed: 3}\n",
        ["lily", "speed", "is not in"],
    ),
    ("goal: doorway\n", "goal: doorway\nlily: {start: [1, 2]}\n", ["lily", "start"]),
    ("goal: doorway\n", "goal: doorway\nlily: {wait: 1}\n", ["lily", "unknown key 'wait'"]),
    (
        "goal: doorway\n",
        "goal: doorway\npeople:\n  - {kind: dance}\n",
        ["people[0]", "kind 'dance' is not recognized"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\npeople:\n  - {name: x, kind: walk}\n",
        ["people[0] 'x'", "needs a path"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\npeople:\n  - {kind: stop-in-door, door: back-door}\n",
        ["people[0]", "unknown door 'back-door'", "east-door"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\npeople:\n  - {kind: walk, path: [[1, 1]], wait: 2}\n",
        ["people[0]", "'wait' does not apply to a walk"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\npeople:\n  - {name: a, kind: walk, path: [[1, 1]]}\n"
        "  - {name: a, kind: walk, path: [[2, 2]]}\n",
        ["people[1] 'a'", "duplicate person name"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nvision: {frame_period: 0}\n",
        ["vision", "frame_period"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nvision: {fraction: 1.5}\n",
        ["vision", "fraction", "is not in"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nvision: {camera: {width: 5000}}\n",
        ["vision", "1280"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nvision: {camera: {fov: 1.0}}\n",
        ["vision", "unknown key 'fov'"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nnoise: {odometry_slip: '0.1'}\n",
        ["noise", "odometry_slip", "expected a number, got str"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nnoise: {wheel_radius_error: 0.1}\n",
        ["noise", "wheel_radius_error"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nplanner: {use_ompl: yes please}\n",
        ["planner", "use_ompl", "true or false"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nplanner: {robot_radius: -0.2}\n",
        ["planner", "robot_radius"],
    ),
    ("goal: doorway\n", "goal: doorway\nlimits: {watch_s: .nan}\n", ["limits", "watch_s"]),
    (
        "goal: doorway\n",
        "goal: doorway\nexpect: {outcome: found}\n",
        ["expect", "outcome: 'found' is not recognized"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nexpect: {planner: astar}\n",
        ["expect", "planner: 'astar' is not recognized"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nlily: null\n",
        ["expect", "LILY never comes"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nlily: {start: [9.0, 6.0, 3.14]}\n",
        ["lily", "inside the room"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nlily: {start: [14.0, 6.0, 3.14]}\n",
        ["lily", "more than 2 m beyond every door"],
    ),
    (
        "goal: doorway\n",
        "goal: doorway\nlily: {start: [12.0, 6.0, 0.0]}\n",
        ["lily", "the goal 'doorway' is behind LILY"],
    ),
    ("goal: doorway\n", "goal: doorway\ngoal: doorway\n", ["duplicate key 'goal'"]),
    ("goal: doorway\n", "goal: [doorway\n", ["malformed YAML"]),
]


@pytest.mark.parametrize(("old", "new", "words"), BAD)
def test_mistakes_name_the_file_the_entry_and_the_reason(tmp_path, old, new, words):
    assert old in MINIMAL
    path = _write(tmp_path, MINIMAL.replace(old, new), "broken.yaml")
    with pytest.raises(SceneError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    for w in words:
        assert w in msg, (w, msg)


def test_not_a_mapping_and_missing_file(tmp_path):
    with pytest.raises(SceneError, match="expected a mapping"):
        load_scenario(_write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(SceneError, match=r"no such scenario file.*lab_west"):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(SceneError, match="expected a path"):
        load_scenario(3)  # type: ignore[arg-type]


def test_from_dict_names_its_source():
    with pytest.raises(SceneError, match=r"^<dict>: scenario: top level: missing required key"):
        scenario_from_dict({"name": "x"})

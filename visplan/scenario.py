"""Scenario files: one run of the paper's surveillance experiment, as data (paper section 6).

A scenario names a scene, TOMMY's start, the goal region LILY stops in, LILY's script, people
who walk through, decoys, the noise, the planner's and the vision loop's settings, the limits
of the run, and what the run is expected to show::

    name: lab-west
    scene: cornell_lab                  # a scene file or a shipped scene's name
    seed: 0
    tommy: {start: tommy-west}          # a pose named in the scene, or [x, y, theta]
    goal: doorway                       # a region named in the scene
    lily:                               # null: LILY never comes
      start: [12.0, 6.0, 3.14159]       # [m, m, rad]; omitted: 1 m beyond the door, facing in
      start_time: [0.0, 30.0]           # [s] a range: drawn from the run's seed
    people:
      - {kind: stop-in-door, start_time: 20.0, wait: 4.0, clothing: random}
    decoys:
      - {kind: lily, at: [12.2, 6.0]}   # a copy of LILY standing in the corridor
    noise: {odometry_slip: 0.002, position_uncertainty: 0.1, camera: {sigma: [0, 4]}}
    planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
    vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2}
    limits: {watch_s: 30.0, sim_s: 150.0, wall_s: 120.0}
    expect: {outcome: detected, planner: one-step, within_s: 5.0, false_matches: 0}

Every key, with its type, unit, default and range, is declared once, on the dataclass field it
fills (:func:`visplan.schema.key`); ``docs/scenario-format.md`` is generated from those
declarations. A number that a seed may vary can be written as ``[low, high]``
(:class:`visplan.schema.Span`): each run draws it from its seed (:mod:`visplan.conditions`),
so a sweep over seeds explores the conditions, not only the odometry noise.

:func:`load_scenario` validates everything (unknown keys, wrong types, ranges, unknown pose,
region or door names) and returns a frozen :class:`Scenario`; a mistake is a
:class:`~visplan.errors.SceneError` naming the file, the entry and the reason, as for scene
files (:mod:`visplan.scene`). This module is pure: the simulator reads the dataclasses, never
the YAML.

Units: metres, radians (angles in files are radians), simulated seconds; colours are
``[r, g, b]`` in 0-1 or a name of :data:`COLOURS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import LineString, Point

from visplan.errors import SceneError
from visplan.geometry import as_pose
from visplan.scenario_sections import (
    COLOURS,
    LILY_START_RANGE,
    OUTCOMES,
    PERSON_KINDS,
    CameraNoise,
    CameraSettings,
    DecoySettings,
    Expectation,
    Lighting,
    LilySettings,
    Limits,
    Noise,
    PersonSettings,
    PlannerSettings,
    Pose,
    TommySettings,
    VisionSettings,
)
from visplan.scene import (
    Scene,
    _entry,
    available_data_files,
    load_scene,
    read_yaml,
    resolve_data_file,
)
from visplan.schema import load_section, mapping, number
from visplan.text import brief

__all__ = [
    "COLOURS",
    "OUTCOMES",
    "PERSON_KINDS",
    "CameraNoise",
    "CameraSettings",
    "DecoySettings",
    "Expectation",
    "Lighting",
    "LilySettings",
    "Limits",
    "Noise",
    "PersonSettings",
    "PlannerSettings",
    "Scenario",
    "TommySettings",
    "VisionSettings",
    "available_scenarios",
    "load_scenario",
    "scenario_from_dict",
]


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario (see the module docstring for the file format).

    Attributes
    ----------
    name : str
    description : str
    scene : Scene
        The loaded scene.
    scene_file : str
        How the file named the scene.
    seed : int
        Seed of the run: the odometry noise, OMPL, and every range of the file.
    tommy_start : (x, y, theta)
        TOMMY's start pose [m, m, rad] (before the seed's spread).
    tommy_start_name : str or None
        The scene's name for it, if it was given by name.
    tommy : TommySettings
    goal : str
        The name of the goal region.
    lily : LilySettings or None
        None: LILY never comes.
    people : tuple of PersonSettings
    decoys : tuple of DecoySettings
    noise : Noise
    planner : PlannerSettings
    vision : VisionSettings
    limits : Limits
    expect : Expectation
    source : str
        Where the scenario came from (a path, or ``"<dict>"``).
    """

    name: str
    scene: Scene
    tommy_start: Pose
    goal: str
    description: str = ""
    scene_file: str = ""
    seed: int = 0
    tommy_start_name: str | None = None
    lily: LilySettings | None = field(default_factory=LilySettings)
    people: tuple[PersonSettings, ...] = ()
    noise: Noise = field(default_factory=Noise)
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    vision: VisionSettings = field(default_factory=VisionSettings)
    limits: Limits = field(default_factory=Limits)
    expect: Expectation = field(default_factory=Expectation)
    source: str = "<dict>"
    tommy: TommySettings = field(default_factory=TommySettings)
    decoys: tuple[DecoySettings, ...] = ()


# -- the top level -----------------------------------------------------------------------------

_TOP = {
    "name",
    "description",
    "scene",
    "seed",
    "tommy",
    "goal",
    "lily",
    "people",
    "decoys",
    "noise",
    "planner",
    "vision",
    "limits",
    "expect",
}

#: Keys of a person that only some kinds use.
_DOOR_KEYS = ("door", "inside", "outside", "pause", "wait", "depth")


def _plain_name(value: Any, what: str) -> str:
    """A name that is safe as a folder name and on a terminal."""
    if not isinstance(value, str) or not value.strip():
        raise SceneError(f"{what}: a name must be a non-empty string, got {brief(value)}")
    if len(value) > 100:
        raise SceneError(f"{what}: a name has at most 100 characters, got {len(value)}")
    if any(ord(c) < 32 or ord(c) == 127 for c in value):
        raise SceneError(f"{what}: a name may not hold control characters: {brief(value)}")
    if "/" in value or "\\" in value or value.strip() in (".", ".."):
        raise SceneError(f"{what}: a name may not be a path: {brief(value)}")
    return value


def _check_beyond_door(scene: Scene, x: float, y: float, what: str) -> None:
    """(x, y) lies outside the room, within :data:`LILY_START_RANGE` of a door."""
    p = Point(x, y)
    if (
        not scene.doors
        or min(LineString([d.a, d.b]).distance(p) for d in scene.doors) > LILY_START_RANGE
    ):
        raise SceneError(
            f"{what} ({x:g}, {y:g}) is more than {LILY_START_RANGE:g} m beyond every door"
        )


def _check_lily_start(scene: Scene, lily: LilySettings, goal: str) -> None:
    """LILY starts outside the room, beyond a door, with the goal ahead of her."""
    assert lily.start is not None
    x, y, th = lily.start
    if scene.environment.boundary.covers(Point(x, y)):
        raise SceneError(f"start ({x:g}, {y:g}) is inside the room: LILY comes from beyond a door")
    _check_beyond_door(scene, x, y, "start")
    c = scene.region(goal).centroid
    if lily.enter is None and (c.x - x) * math.cos(th) + (c.y - y) * math.sin(th) <= 0:
        raise SceneError(f"start: the goal {goal!r} is behind LILY (heading {th:g} rad)")


def _person(value: Any, index: int, scene: Scene) -> PersonSettings:
    if not isinstance(value, Mapping):
        raise SceneError(f"entry: expected a mapping, got {type(value).__name__}")
    if "kind" not in value:
        raise SceneError("entry: missing required key 'kind'")
    kind = value["kind"]
    if kind not in PERSON_KINDS:
        raise SceneError(
            f"kind {brief(kind)} is not recognized (valid kinds: {', '.join(PERSON_KINDS)})"
        )
    name = _plain_name(value.get("name", f"person-{index}"), "name")
    rest = {k: v for k, v in value.items() if k not in ("name", "kind")}
    if kind == "walk":
        if "path" not in rest:
            raise SceneError("a walk needs a path [[x, y], ...]")
        for k in _DOOR_KEYS:
            if k in rest:
                raise SceneError(f"{k!r} does not apply to a walk")
    else:
        if "path" in rest:
            raise SceneError(f"'path' does not apply to {kind!r} (only to a walk)")
        if not scene.doors:
            raise SceneError(f"scene {scene.name!r} has no doors for a {kind!r} walk")
    p = load_section(_PersonKeys, rest, "entry")
    if p.door is not None:
        known = [d.name for d in scene.doors]
        if p.door not in known:
            raise SceneError(f"door: unknown door {p.door!r} (known doors: {', '.join(known)})")
    return PersonSettings(name=name, kind=kind, **{k: getattr(p, k) for k in _PERSON_FIELDS})


_PERSON_FIELDS = (
    "start_time",
    "speed",
    "door",
    "inside",
    "outside",
    "pause",
    "wait",
    "depth",
    "path",
    "clothing",
    "height",
)


@dataclass(frozen=True)
class _PersonKeys(PersonSettings):
    """The keyed part of a person (name and kind are read first)."""

    name: str = ""
    kind: str = ""


def _decoy(value: Any, index: int, scene: Scene) -> DecoySettings:
    if not isinstance(value, Mapping):
        raise SceneError(f"entry: expected a mapping, got {type(value).__name__}")
    name = _plain_name(value.get("name", f"decoy-{index}"), "name")
    rest = {k: v for k, v in value.items() if k != "name"}
    d = load_section(_DecoyKeys, rest, "entry", required=("at",))
    x, y, _ = d.at
    if scene.environment.boundary.covers(Point(x, y)):
        if not scene.environment.is_free(x, y):
            raise SceneError(f"at ({x:g}, {y:g}) is not in free space")
    else:
        _check_beyond_door(scene, x, y, "at")
    return DecoySettings(name=name, kind=d.kind, at=d.at)


@dataclass(frozen=True)
class _DecoyKeys(DecoySettings):
    name: str = ""


def _entries(top: Mapping[str, Any], key_name: str, source: str, parse: Any, scene: Scene) -> list:
    with _entry(source, key_name):
        entries = top.get(key_name)
        if entries is None:
            entries = []
        if not isinstance(entries, list):
            raise SceneError(f"value: expected a list, got {type(entries).__name__}")
        if len(entries) > 1000:
            raise SceneError(f"at most 1000 entries, got {len(entries)}")
    out = []
    names: set[str] = set()
    for i, entry in enumerate(entries):
        label = f"{key_name}[{i}]"
        if isinstance(entry, Mapping) and isinstance(entry.get("name"), str):
            label += f" {brief(entry['name'])}"
        with _entry(source, label):
            item = parse(entry, i, scene)
            if item.name in names:
                kind = "person" if key_name == "people" else "decoy"
                raise SceneError(f"duplicate {kind} name {item.name!r}")
            names.add(item.name)
            out.append(item)
    return out


def scenario_from_dict(data: Any, source: str = "<dict>", *, base: Path | None = None) -> Scenario:
    """Build and validate a :class:`Scenario` from the parsed contents of a scenario file.

    Parameters
    ----------
    data
        The mapping a scenario YAML file parses to.
    source
        How error messages name the origin (the file's path).
    base
        Folder that a relative scene path is tried against first (the scenario file's folder);
        shipped scene names work from anywhere.

    Raises
    ------
    SceneError
        With ``source``, the entry and the reason.
    """
    with _entry(source, "scenario"):
        mapping(data, "top level", _TOP, {"name", "scene", "tommy", "goal"})
    top = data
    with _entry(source, "name"):
        name = _plain_name(top["name"], "name")
    description = top.get("description") or ""
    if not isinstance(description, str):
        raise SceneError(f"{source}: description: expected a string")
    scene, scene_file = _scene(top, source, base)
    seed = 0
    if "seed" in top:
        with _entry(source, "seed"):
            seed = int(number(top["seed"], "value", low=0, integer=True))
    start_name, start, tommy = _tommy(top["tommy"], source, scene)
    with _entry(source, "goal"):
        if not isinstance(top["goal"], str) or not top["goal"].strip():
            raise SceneError(f"name: a name must be a non-empty string, got {brief(top['goal'])}")
        goal = top["goal"]
        scene.region(goal)
    lily: LilySettings | None = None
    with _entry(source, "lily"):
        if "lily" not in top:
            lily = LilySettings()
        elif top["lily"] is not None:
            lily = load_section(LilySettings, top["lily"], "lily")
            if lily.start is None and not scene.doors:
                raise SceneError(f"scene {scene.name!r} has no door: give LILY's start pose")
            if lily.start is not None:
                _check_lily_start(scene, lily, goal)
    people = _entries(top, "people", source, _person, scene)
    decoys = _entries(top, "decoys", source, _decoy, scene)
    with _entry(source, "noise"):
        noise = load_section(Noise, top.get("noise"), "noise")
    with _entry(source, "planner"):
        planner = load_section(PlannerSettings, top.get("planner"), "planner")
    with _entry(source, "vision"):
        vision = load_section(VisionSettings, top.get("vision"), "vision")
        if vision.camera.width > 1280 or vision.camera.height > 960:
            raise SceneError("camera: at most 1280 x 960 pixels")
    with _entry(source, "limits"):
        limits = load_section(Limits, top.get("limits"), "limits")
    with _entry(source, "expect"):
        expect = load_section(Expectation, top.get("expect"), "expect")
        if expect.outcome == "detected" and lily is None:
            raise SceneError("outcome 'detected' expected, but LILY never comes (lily: null)")
    return Scenario(
        name=name,
        description=description,
        scene=scene,
        scene_file=scene_file,
        seed=seed,
        tommy_start=start,
        tommy_start_name=start_name,
        tommy=tommy,
        goal=goal,
        lily=lily,
        people=tuple(people),
        decoys=tuple(decoys),
        noise=noise,
        planner=planner,
        vision=vision,
        limits=limits,
        expect=expect,
        source=source,
    )


def _scene(top: Mapping[str, Any], source: str, base: Path | None) -> tuple[Scene, str]:
    with _entry(source, "scene"):
        scene_file = top["scene"]
        if not isinstance(scene_file, str) or not scene_file.strip():
            raise SceneError(f"name: a name must be a non-empty string, got {brief(scene_file)}")
        candidate = Path(scene_file)
        if base is not None and not candidate.is_absolute() and (base / candidate).is_file():
            candidate = base / candidate
    try:
        scene = load_scene(candidate)
    except SceneError as exc:
        raise SceneError(f"{source}: scene: {exc}") from None
    return scene, scene_file


def _tommy(value: Any, source: str, scene: Scene) -> tuple[str | None, Pose, TommySettings]:
    with _entry(source, "tommy"):
        if not isinstance(value, Mapping):
            raise SceneError(f"tommy: expected a mapping, got {type(value).__name__}")
        if "start" not in value:
            raise SceneError("tommy: missing required key 'start'")
        rest = {k: v for k, v in value.items() if k != "start"}
        settings = load_section(TommySettings, rest, "tommy")
        start_name: str | None = None
        if isinstance(value["start"], str):
            start_name = value["start"]
            start = scene.pose(start_name)
        else:
            start = as_pose(value["start"], "start")
            if not scene.environment.is_free(start[0], start[1]):
                raise SceneError(f"start ({start[0]:g}, {start[1]:g}) is not in free space")
    return start_name, start, settings


def available_scenarios() -> list[str]:
    """The names of the scenario files shipped with visplan (without ``.yaml``)."""
    return available_data_files("scenarios")


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file.

    Parameters
    ----------
    path
        A path to a YAML scenario file, or the name of a shipped scenario (``"lab_west"``),
        from any working directory.

    Returns
    -------
    Scenario

    Raises
    ------
    SceneError
        A missing or unreadable file, malformed YAML, or an invalid entry; the message names the
        file, the entry and the reason.

    Examples
    --------
    >>> s = load_scenario("lab_west")
    >>> s.scene.name, s.goal, s.expect.outcome
    ('cornell-robotics-lab', 'doorway', 'detected')
    """
    if not isinstance(path, (str, Path)):
        raise SceneError(f"load_scenario: expected a path, got {type(path).__name__}")
    file = resolve_data_file(path, "scenarios")
    source = str(path)
    data = read_yaml(file, source)
    return scenario_from_dict(data, source, base=file.parent)


# -- the format's reference ----------------------------------------------------------------

#: The sections of a scenario file, in the order the reference lists them.
_SECTIONS: tuple[tuple[str, Any, str], ...] = (
    (
        "tommy",
        TommySettings,
        "TOMMY's start (besides `start`: a pose named in the scene, or `[x, y, theta]`).",
    ),
    ("lily", LilySettings, "LILY's script; `lily: null` means she never comes."),
    (
        "people[]",
        _PersonKeys,
        "Each person: also `name` (default `person-<i>`) and `kind` "
        "(`through-door`, `stop-in-door` or `walk`).",
    ),
    ("decoys[]", _DecoyKeys, "Each decoy: also `name` (default `decoy-<i>`)."),
    ("noise", Noise, "The run's errors."),
    ("planner", PlannerSettings, "The viewpoint planner."),
    ("vision", VisionSettings, "The vision loop."),
    ("limits", Limits, "How long a run may take."),
    ("expect", Expectation, "What the run must show (`visplan run` exits 0 when it does)."),
)


def format_reference() -> str:
    """The scenario file format's reference (``docs/scenario-format.md``) in Markdown, made
    from the keys' declarations (:func:`visplan.schema.describe`)."""
    from visplan.schema import describe

    out = [
        "# The scenario file format",
        "",
        "Generated from the declarations in `visplan/scenario.py` "
        "(`python -m visplan.scenario > docs/scenario-format.md`); a test keeps it current.",
        "A scenario file is YAML. Units: metres, radians, simulated seconds. A key whose type "
        "is *number or [low, high]* takes a range, drawn uniformly by each run's seed "
        "(`visplan.conditions`). Every key not listed is an error; every key left out takes "
        "its default.",
        "",
        "## Top level",
        "",
        "| key | type | default | meaning |",
        "| --- | --- | --- | --- |",
        "| `name` | string, at most 100 characters, no `/` | required | the scenario's name "
        "(also its folder under a sweep's output) |",
        '| `description` | string | `""` | one line about it |',
        "| `scene` | string | required | a shipped scene's name, or a path (relative to the "
        "scenario file first) |",
        "| `seed` | integer >= 0 | 0 | the run's seed (`--seed` overrides it) |",
        "| `tommy.start` | pose name or [x, y, theta] | required | TOMMY's start [m, m, rad] |",
        "| `goal` | string | required | the region LILY stops in |",
        "",
    ]
    for name, cls, doc in _SECTIONS:
        out += [
            f"## `{name}`",
            "",
            doc,
            "",
            "| key | type | unit | default | range | meaning |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for r in describe(cls):
            out.append(
                f"| `{r['key']}` | {r['type']} | {r['unit']} | `{r['default']}` | "
                f"{r['range']} | {r['doc']} |"
            )
        out.append("")
    out += [
        "## Example",
        "",
        "```yaml",
        resolve_data_file("lab_west", "scenarios").read_text(encoding="utf-8").rstrip(),
        "```",
        "",
    ]
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    print(format_reference())

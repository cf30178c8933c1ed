"""Scenario files: one run of the paper's surveillance experiment, as data (paper section 6).

A scenario names a scene, TOMMY's start, the goal region LILY stops in, LILY's script, people
who walk through, the noise, the planner's and the vision loop's settings, the limits of the
run, and what the run is expected to show::

    name: lab-west
    scene: cornell_lab                  # a scene file or a shipped scene's name
    seed: 0
    tommy: {start: tommy-west}          # a pose named in the scene, or [x, y, theta]
    goal: doorway                       # a region named in the scene
    lily:                               # null: LILY never comes
      start: [12.0, 6.0, 3.14159]       # [m, m, rad]; omitted: 1 m beyond the door, facing in
      start_time: 0.0                   # [s] of simulated time after TOMMY sets off
    people:
      - {kind: stop-in-door, start_time: 20.0, wait: 4.0}
    noise: {odometry_slip: 0.002, position_uncertainty: 0.1}
    planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
    vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2}
    limits: {watch_s: 30.0, sim_s: 150.0, wall_s: 120.0}
    expect: {outcome: detected, planner: one-step, within_s: 5.0, false_matches: 0}

:func:`load_scenario` validates everything (unknown keys, wrong types, unknown pose, region
or door names) and returns a frozen :class:`Scenario`; a mistake is a
:class:`~visplan.errors.SceneError` naming the file, the entry and the reason, as for scene
files (:mod:`visplan.scene`). This module is pure: the simulator (:mod:`sim.runner`) reads the
dataclasses, never the YAML.

Units: metres, radians (angles in files may be written in radians only), simulated seconds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import LineString, Point

from visplan.errors import SceneError
from visplan.geometry import as_point, as_pose
from visplan.scene import (
    Scene,
    _entry,
    _list,
    _mapping,
    _name,
    available_data_files,
    load_scene,
    read_yaml,
    resolve_data_file,
)

__all__ = [
    "OUTCOMES",
    "PERSON_KINDS",
    "CameraSettings",
    "Expectation",
    "LilySettings",
    "Limits",
    "Noise",
    "PersonSettings",
    "PlannerSettings",
    "Scenario",
    "VisionSettings",
    "available_scenarios",
    "load_scenario",
    "scenario_from_dict",
]

#: The outcomes of a run (DESIGN.md, the run report).
OUTCOMES = ("detected", "not_detected", "unreachable", "error")

#: How a person's walk is given: through a door and back, into the doorway to stand there,
#: or any polyline (:mod:`sim.people`).
PERSON_KINDS = ("through-door", "stop-in-door", "walk")

Pose = tuple[float, float, float]


@dataclass(frozen=True)
class LilySettings:
    """LILY's script (paper 6.4): enter a fixed distance, wait for a bump, back off, turn, leave.

    Attributes
    ----------
    start : (x, y, theta) or None
        Her start pose [m, m, rad], in the corridor beyond a door; None: 1 m beyond the door
        nearest the goal, facing into the room (worked out by the simulator from the map).
    start_time : float
        Simulated time [s] at which she appears there and sets off (0: as TOMMY sets off).
    enter : float or None
        Distance she drives in [m]; None: from her start to the goal's centroid, along her
        heading (from the map).
    back, leave : float
        Distances reversed after the bump and driven after turning 180 degrees [m].
    speed : float
        Her driving speed [m/s].
    """

    start: Pose | None = None
    start_time: float = 0.0
    enter: float | None = None
    back: float = 0.5
    leave: float = 1.0
    speed: float = 0.25


@dataclass(frozen=True)
class PersonSettings:
    """A person walking through the scene (paper 6.5: people entering and leaving the doorway).

    Attributes
    ----------
    name : str
    kind : str
        One of :data:`PERSON_KINDS`.
    start_time : float
        When the walk starts [s]; the person stands at the first point before.
    speed : float
        Walking speed [m/s].
    door : str or None
        For ``through-door`` and ``stop-in-door``: the door (the scene's first by default).
    inside : float
        ``through-door``: how far into the room the person walks [m].
    outside : float
        Where the walk starts and ends beyond the door [m].
    pause : float
        ``through-door``: time spent inside [s].
    wait : float
        ``stop-in-door``: time standing in the doorway [s].
    depth : float
        ``stop-in-door``: where the person stands, along the door's outward normal [m]
        (negative: inside the room).
    path : tuple of (x, y)
        ``walk``: the polyline [m].
    """

    name: str
    kind: str
    start_time: float = 0.0
    speed: float = 1.0
    door: str | None = None
    inside: float = 1.5
    outside: float = 1.6
    pause: float = 1.0
    wait: float = 5.0
    depth: float = -0.5
    path: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Noise:
    """Errors of the run.

    Attributes
    ----------
    odometry_slip : float
        Standard deviation of TOMMY's random fractional wheel slip per odometry update.
    wheel_radius_error : (float, float)
        Systematic fractional errors of TOMMY's believed wheel radii (left, right).
    position_uncertainty : float
        The planner's worst-case placement error ``eps`` [m]: the visibility region is shrunk
        by it (paper 4 and 6.2).
    """

    odometry_slip: float = 0.0
    wheel_radius_error: tuple[float, float] = (0.0, 0.0)
    position_uncertainty: float = 0.1


@dataclass(frozen=True)
class PlannerSettings:
    """:func:`visplan.plan_viewpoint` settings: disc radius [m], candidate spacing [m], OMPL
    time limit [s] and whether OMPL may be used when no one-step motion exists."""

    robot_radius: float = 0.23
    spacing: float = 0.1
    time_limit: float = 5.0
    use_ompl: bool = True


@dataclass(frozen=True)
class CameraSettings:
    """TOMMY's camera: image size [px] and horizontal field of view [rad]."""

    width: int = 320
    height: int = 240
    hfov: float = math.radians(60.0)


@dataclass(frozen=True)
class VisionSettings:
    """The vision loop (paper 6.4).

    Attributes
    ----------
    model_distance : float
        Distance at which LILY's model is calibrated [m] (the paper: 4 m).
    fraction, threshold : float
        The partial Hausdorff match: at least ``fraction`` of the model's points within
        ``threshold`` [px] of an image edge.
    frame_period : float
        Simulated time between grabbed frames [s].
    crop_margin : float
        Pixels added around the projected goal (and half the model's size) when cropping:
        room for dead-reckoning errors [px].
    camera : CameraSettings
    """

    model_distance: float = 4.0
    fraction: float = 0.8
    threshold: float = 2.0
    frame_period: float = 0.2
    crop_margin: float = 10.0
    camera: CameraSettings = field(default_factory=CameraSettings)


@dataclass(frozen=True)
class Limits:
    """How long a run may take: watching without a match [s of simulated time], the whole run
    [s of simulated time] and the wall clock [s]."""

    watch_s: float = 30.0
    sim_s: float = 180.0
    wall_s: float = 120.0


@dataclass(frozen=True)
class Expectation:
    """What the run should show (``visplan run`` exits 0 when it does).

    Attributes
    ----------
    outcome : str
        One of :data:`OUTCOMES`.
    planner : str or None
        ``"one-step"`` or ``"ompl"``; None: either.
    within_s : float or None
        The detection comes at most this long after LILY is in the doorway and TOMMY is
        watching [s]; None: no bound.
    false_matches : int or None
        At most this many false matches; None: no bound.
    lily_leaves : bool
        LILY ends outside the room (after the detection, the bump and her exit).
    """

    outcome: str = "detected"
    planner: str | None = None
    within_s: float | None = None
    false_matches: int | None = 0
    lily_leaves: bool = False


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
        Seed of the run (odometry noise, OMPL).
    tommy_start : (x, y, theta)
        TOMMY's start pose [m, m, rad].
    tommy_start_name : str or None
        The scene's name for it, if it was given by name.
    goal : str
        The name of the goal region.
    lily : LilySettings or None
        None: LILY never comes.
    people : tuple of PersonSettings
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


# -- value checks (raise SceneError naming the key; the entry is added by _entry) -------------


def _number(
    value: Any, what: str, *, low: float = -math.inf, high: float = math.inf, open_low: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"{what}: expected a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise SceneError(f"{what}: expected a finite number, got {value!r}")
    if (x <= low if open_low else x < low) or x > high:
        lo = "(" if open_low else "["
        raise SceneError(f"{what}: {value!r} is not in {lo}{low:g}, {high:g}]")
    return x


def _optional_number(value: Any, what: str, **kw: Any) -> float | None:
    return None if value is None else _number(value, what, **kw)


def _bool(value: Any, what: str) -> bool:
    if not isinstance(value, bool):
        raise SceneError(f"{what}: expected true or false, got {value!r:.40}")
    return value


def _int(value: Any, what: str, low: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(f"{what}: expected an integer, got {value!r:.40}")
    if value < low:
        raise SceneError(f"{what}: expected an integer >= {low}, got {value}")
    return value


def _section(top: Mapping[str, Any], key: str, allowed: set[str]) -> Mapping[str, Any]:
    value = top.get(key)
    if value is None:
        return {}
    return _mapping(value, key, allowed, set())


_TOP = {
    "name",
    "description",
    "scene",
    "seed",
    "tommy",
    "goal",
    "lily",
    "people",
    "noise",
    "planner",
    "vision",
    "limits",
    "expect",
}
_TOMMY = {"start"}
_LILY = {"start", "start_time", "enter", "back", "leave", "speed"}
_PERSON = {
    "name",
    "kind",
    "start_time",
    "speed",
    "door",
    "inside",
    "outside",
    "pause",
    "wait",
    "depth",
    "path",
}
_NOISE = {"odometry_slip", "wheel_radius_error", "position_uncertainty"}
_PLANNER = {"robot_radius", "spacing", "time_limit", "use_ompl"}
_VISION = {"model_distance", "fraction", "threshold", "frame_period", "crop_margin", "camera"}
_CAMERA = {"width", "height", "hfov"}
_LIMITS = {"watch_s", "sim_s", "wall_s"}
_EXPECT = {"outcome", "planner", "within_s", "false_matches", "lily_leaves"}


def _lily(value: Any) -> LilySettings:
    m = _mapping(value, "lily", _LILY, set())
    d = LilySettings()
    start = None if m.get("start") is None else as_pose(m["start"], "start")
    return LilySettings(
        start=start,
        start_time=_number(m.get("start_time", d.start_time), "start_time", low=0.0, high=1e5),
        enter=_optional_number(m.get("enter"), "enter", low=0.0, high=100.0, open_low=True),
        back=_number(m.get("back", d.back), "back", low=0.0, high=100.0),
        leave=_number(m.get("leave", d.leave), "leave", low=0.0, high=100.0),
        speed=_number(m.get("speed", d.speed), "speed", low=0.0, high=0.6, open_low=True),
    )


#: How far beyond a door LILY may start [m]: the simulator's corridors are 2 m long.
LILY_START_RANGE = 2.0


def _check_lily_start(scene: Scene, lily: LilySettings, goal: str) -> None:
    """LILY starts outside the room, beyond a door, with the goal ahead of her."""
    assert lily.start is not None
    x, y, th = lily.start
    p = Point(x, y)
    if scene.environment.boundary.covers(p):
        raise SceneError(f"start ({x:g}, {y:g}) is inside the room: LILY comes from beyond a door")
    if (
        not scene.doors
        or min(LineString([d.a, d.b]).distance(p) for d in scene.doors) > LILY_START_RANGE
    ):
        raise SceneError(
            f"start ({x:g}, {y:g}) is more than {LILY_START_RANGE:g} m beyond every door"
        )
    c = scene.region(goal).centroid
    if lily.enter is None and (c.x - x) * math.cos(th) + (c.y - y) * math.sin(th) <= 0:
        raise SceneError(f"start: the goal {goal!r} is behind LILY (heading {th:g} rad)")


def _person(value: Any, index: int, scene: Scene) -> PersonSettings:
    m = _mapping(value, "entry", _PERSON, {"kind"})
    kind = m["kind"]
    if kind not in PERSON_KINDS:
        raise SceneError(
            f"kind {kind!r} is not recognized (valid kinds: {', '.join(PERSON_KINDS)})"
        )
    d = PersonSettings("", kind)
    name = _name(m.get("name", f"person-{index}"), "name")
    door = m.get("door")
    if kind == "walk":
        if "path" not in m:
            raise SceneError("a walk needs a path [[x, y], ...]")
        for key in ("door", "inside", "outside", "pause", "wait", "depth"):
            if key in m:
                raise SceneError(f"{key!r} does not apply to a walk")
        pts = _list(m["path"], "path")
        if not pts:
            raise SceneError("path: needs at least one point")
        path = tuple(as_point(p, f"path[{i}]") for i, p in enumerate(pts))
    else:
        if "path" in m:
            raise SceneError(f"'path' does not apply to {kind!r} (only to a walk)")
        if not scene.doors:
            raise SceneError(f"scene {scene.name!r} has no doors for a {kind!r} walk")
        if door is not None:
            door = _name(door, "door")
            known = [dd.name for dd in scene.doors]
            if door not in known:
                raise SceneError(f"door: unknown door {door!r} (known doors: {', '.join(known)})")
        path = ()
    return PersonSettings(
        name=name,
        kind=kind,
        start_time=_number(m.get("start_time", d.start_time), "start_time", low=0.0, high=1e5),
        speed=_number(m.get("speed", d.speed), "speed", low=0.0, high=5.0, open_low=True),
        door=door,
        inside=_number(m.get("inside", d.inside), "inside", low=0.0, high=100.0),
        outside=_number(m.get("outside", d.outside), "outside", low=0.0, high=100.0),
        pause=_number(m.get("pause", d.pause), "pause", low=0.0, high=1e5),
        wait=_number(m.get("wait", d.wait), "wait", low=0.0, high=1e5),
        depth=_number(m.get("depth", d.depth), "depth", low=-100.0, high=100.0),
        path=path,
    )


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
        top = _mapping(data, "top level", _TOP, {"name", "scene", "tommy", "goal"})
    with _entry(source, "name"):
        name = _name(top["name"], "name")
    description = top.get("description") or ""
    if not isinstance(description, str):
        raise SceneError(f"{source}: description: expected a string")
    with _entry(source, "scene"):
        scene_file = _name(top["scene"], "scene")
        candidate = Path(scene_file)
        if base is not None and not candidate.is_absolute() and (base / candidate).is_file():
            candidate = base / candidate
    try:
        scene = load_scene(candidate)
    except SceneError as exc:
        raise SceneError(f"{source}: scene: {exc}") from None
    seed = 0
    if "seed" in top:
        with _entry(source, "seed"):
            seed = _int(top["seed"], "value")
    start_name: str | None = None
    with _entry(source, "tommy"):
        tm = _mapping(top["tommy"], "tommy", _TOMMY, {"start"})
        if isinstance(tm["start"], str):
            start_name = tm["start"]
            start = scene.pose(start_name)
        else:
            start = as_pose(tm["start"], "start")
            if not scene.environment.is_free(start[0], start[1]):
                raise SceneError(f"start ({start[0]:g}, {start[1]:g}) is not in free space")
    with _entry(source, "goal"):
        goal = _name(top["goal"], "name")
        scene.region(goal)
    lily: LilySettings | None = None
    with _entry(source, "lily"):
        if "lily" not in top:
            lily = LilySettings()
        elif top["lily"] is not None:
            lily = _lily(top["lily"])
            if lily.start is None and not scene.doors:
                raise SceneError(f"scene {scene.name!r} has no door: give LILY's start pose")
            if lily.start is not None:
                _check_lily_start(scene, lily, goal)
    people: list[PersonSettings] = []
    with _entry(source, "people"):
        entries = _list(top.get("people"), "value")
    names: set[str] = set()
    for i, entry in enumerate(entries):
        label = f"people[{i}]"
        if isinstance(entry, Mapping) and isinstance(entry.get("name"), str):
            label += f" {entry['name']!r}"
        with _entry(source, label):
            person = _person(entry, i, scene)
            if person.name in names:
                raise SceneError(f"duplicate person name {person.name!r}")
            names.add(person.name)
            people.append(person)
    with _entry(source, "noise"):
        nm = _section(top, "noise", _NOISE)
        dn = Noise()
        wre = nm.get("wheel_radius_error", list(dn.wheel_radius_error))
        if not isinstance(wre, list) or len(wre) != 2:
            raise SceneError("wheel_radius_error: expected [left, right]")
        noise = Noise(
            odometry_slip=_number(
                nm.get("odometry_slip", dn.odometry_slip), "odometry_slip", low=0.0, high=0.5
            ),
            wheel_radius_error=(
                _number(wre[0], "wheel_radius_error[0]", low=-0.5, high=0.5),
                _number(wre[1], "wheel_radius_error[1]", low=-0.5, high=0.5),
            ),
            position_uncertainty=_number(
                nm.get("position_uncertainty", dn.position_uncertainty),
                "position_uncertainty",
                low=0.0,
                high=100.0,
            ),
        )
    with _entry(source, "planner"):
        pm = _section(top, "planner", _PLANNER)
        dp = PlannerSettings()
        planner = PlannerSettings(
            robot_radius=_number(
                pm.get("robot_radius", dp.robot_radius),
                "robot_radius",
                low=0.0,
                high=10.0,
                open_low=True,
            ),
            spacing=_number(
                pm.get("spacing", dp.spacing), "spacing", low=0.0, high=10.0, open_low=True
            ),
            time_limit=_number(
                pm.get("time_limit", dp.time_limit),
                "time_limit",
                low=0.0,
                high=600.0,
                open_low=True,
            ),
            use_ompl=_bool(pm.get("use_ompl", dp.use_ompl), "use_ompl"),
        )
    with _entry(source, "vision"):
        vm = _section(top, "vision", _VISION)
        dv = VisionSettings()
        cm = {} if vm.get("camera") is None else _mapping(vm["camera"], "camera", _CAMERA, set())
        dc = CameraSettings()
        vision = VisionSettings(
            model_distance=_number(
                vm.get("model_distance", dv.model_distance),
                "model_distance",
                low=0.5,
                high=20.0,
            ),
            fraction=_number(
                vm.get("fraction", dv.fraction), "fraction", low=0.0, high=1.0, open_low=True
            ),
            threshold=_number(vm.get("threshold", dv.threshold), "threshold", low=0.0, high=20.0),
            frame_period=_number(
                vm.get("frame_period", dv.frame_period),
                "frame_period",
                low=0.0,
                high=10.0,
                open_low=True,
            ),
            crop_margin=_number(
                vm.get("crop_margin", dv.crop_margin), "crop_margin", low=0.0, high=1000.0
            ),
            camera=CameraSettings(
                width=_int(cm.get("width", dc.width), "camera.width", low=16),
                height=_int(cm.get("height", dc.height), "camera.height", low=16),
                hfov=_number(
                    cm.get("hfov", dc.hfov), "camera.hfov", low=0.0, high=3.0, open_low=True
                ),
            ),
        )
        if vision.camera.width > 1280 or vision.camera.height > 960:
            raise SceneError("camera: at most 1280 x 960 pixels")
    with _entry(source, "limits"):
        lm = _section(top, "limits", _LIMITS)
        dl = Limits()
        limits = Limits(
            **{
                k: _number(lm.get(k, getattr(dl, k)), k, low=0.0, high=1e5, open_low=True)
                for k in ("watch_s", "sim_s", "wall_s")
            }
        )
    with _entry(source, "expect"):
        em = _section(top, "expect", _EXPECT)
        de = Expectation()
        outcome = em.get("outcome", de.outcome)
        if outcome not in OUTCOMES:
            raise SceneError(
                f"outcome: {outcome!r} is not recognized (valid: {', '.join(OUTCOMES)})"
            )
        exp_planner = em.get("planner")
        if exp_planner not in (None, "one-step", "ompl"):
            raise SceneError(f"planner: {exp_planner!r} is not recognized (one-step, ompl)")
        fm = em.get("false_matches", de.false_matches)
        expect = Expectation(
            outcome=outcome,
            planner=exp_planner,
            within_s=_optional_number(em.get("within_s"), "within_s", low=0.0, high=1e5),
            false_matches=None if fm is None else _int(fm, "false_matches"),
            lily_leaves=_bool(em.get("lily_leaves", de.lily_leaves), "lily_leaves"),
        )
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
        goal=goal,
        lily=lily,
        people=tuple(people),
        noise=noise,
        planner=planner,
        vision=vision,
        limits=limits,
        expect=expect,
        source=source,
    )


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

"""The sections of a scenario file: TOMMY, LILY, people, decoys, noise, planner, camera, vision,
limits and the expectation, each a frozen dataclass whose fields declare their keys (paper 6).

Every field's type, unit, default and range is declared once, with :func:`visplan.schema.key`;
:mod:`visplan.scenario` reads a file's sections into these classes and checks what needs the
whole file (names in the scene, LILY's start against the goal's door).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from visplan.errors import SceneError
from visplan.geometry import as_point, as_pose
from visplan.schema import Span, key, number
from visplan.text import brief

__all__ = [
    "COLOURS",
    "DECOY_KINDS",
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
    "TommySettings",
    "VisionSettings",
]

#: The outcomes of a run (docs/architecture.md, the run report).
OUTCOMES = ("detected", "not_detected", "unreachable", "error")

#: How a person's walk is given: through a door and back, into the doorway to stand there,
#: or any polyline (:mod:`sim.people`).
PERSON_KINDS = ("through-door", "stop-in-door", "walk")

#: What a decoy looks like: ``lily``, a motionless copy of LILY (her shape and colours);
#: ``block``, a yellow drum of her base's size with a red lid of her disc's size.
DECOY_KINDS = ("lily", "block")

#: Named colours [r, g, b] in 0-1; ``lily-red`` and ``lily-yellow`` are LILY's own.
COLOURS: dict[str, tuple[float, float, float]] = {
    "grey-green": (0.30, 0.42, 0.32),
    "lily-red": (0.80, 0.08, 0.08),
    "lily-yellow": (0.95, 0.78, 0.10),
    "navy": (0.10, 0.15, 0.35),
    "black": (0.08, 0.08, 0.08),
    "white": (0.92, 0.92, 0.92),
    "grey": (0.50, 0.50, 0.50),
    "khaki": (0.65, 0.58, 0.40),
    "brown": (0.40, 0.26, 0.15),
    "green": (0.20, 0.55, 0.25),
    "blue": (0.20, 0.40, 0.80),
    "orange": (0.95, 0.50, 0.10),
    "purple": (0.45, 0.20, 0.55),
    "pink": (0.95, 0.60, 0.70),
}

Pose = tuple[float, float, float]
RGB = tuple[float, float, float]

#: How far beyond a door LILY, a person or a decoy may stand [m]: the simulator's corridors
#: are 2 m long.
LILY_START_RANGE = 2.0


# -- value parsers for keys of their own shape -------------------------------------------------


def _pose_or_none(value: Any, what: str) -> Pose | None:
    return as_pose(value, what)


def _pair(value: Any, what: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise SceneError(f"{what}: expected [left, right], got {brief(value)}")
    return (
        number(value[0], f"{what}[0]", low=-0.5, high=0.5),
        number(value[1], f"{what}[1]", low=-0.5, high=0.5),
    )


def _colour(value: Any, what: str) -> RGB:
    if isinstance(value, str):
        if value not in COLOURS:
            raise SceneError(f"{what}: unknown colour {brief(value)} (known: {', '.join(COLOURS)})")
        return COLOURS[value]
    if not isinstance(value, list) or len(value) != 3:
        raise SceneError(f"{what}: a colour is [r, g, b] in 0-1 or a name, got {brief(value)}")
    r, g, b = (number(v, f"{what}[{i}]", low=0.0, high=1.0) for i, v in enumerate(value))
    return (r, g, b)


def _clothing(value: Any, what: str) -> str | tuple[RGB, RGB]:
    if value in ("default", "random", "lily"):
        return str(value)
    if not isinstance(value, list) or len(value) != 2:
        raise SceneError(
            f"{what}: expected default, random, lily or [shirt, trousers], got {brief(value)}"
        )
    return (_colour(value[0], f"{what}[0]"), _colour(value[1], f"{what}[1]"))


def _path(value: Any, what: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list):
        raise SceneError(f"{what}: expected a list of [x, y], got {type(value).__name__}")
    if not value:
        raise SceneError(f"{what}: needs at least one point")
    if len(value) > 10_000:
        raise SceneError(f"{what}: at most 10000 points, got {len(value)}")
    return tuple(as_point(p, f"{what}[{i}]") for i, p in enumerate(value))


def _decoy_at(value: Any, what: str) -> Pose:
    if isinstance(value, list) and len(value) == 2:
        x, y = as_point(value, what)
        return (x, y, 0.0)
    return as_pose(value, what)


# -- the sections ------------------------------------------------------------------------------


@dataclass(frozen=True)
class TommySettings:
    """Where TOMMY starts: the named pose, moved by the seed within a disc and a heading range.

    Attributes
    ----------
    start_spread : float
        Radius [m] of the disc about the given start from which each run's start is drawn
        (0: the start itself). A drawn point whose disc is not free is drawn again.
    heading_spread : float
        Each run's start heading is the given one plus an angle drawn from
        ``[-heading_spread, heading_spread]`` [rad].
    """

    start_spread: float = key(
        0.0, "radius of the disc the start is drawn from", unit="m", low=0.0, high=2.0
    )
    heading_spread: float = key(
        0.0, "half-range of the start heading", unit="rad", low=0.0, high=math.pi
    )


@dataclass(frozen=True)
class LilySettings:
    """LILY's script (paper 6.4): enter a fixed distance, wait for a bump, back off, turn, leave.

    Attributes
    ----------
    start : (x, y, theta) or None
        Her start pose [m, m, rad], in the corridor beyond a door; None: 1 m beyond the door
        nearest the goal, facing into the room (worked out by the simulator from the map).
    start_time : float or Span
        Simulated time [s] at which she appears there and sets off (0: as TOMMY sets off); a
        range is drawn from the run's seed.
    enter : float or None
        Distance she drives in [m]; None: from her start to the goal's centroid, along her
        heading (from the map).
    back, leave : float
        Distances reversed after the bump and driven after turning 180 degrees [m].
    speed : float or Span
        Her driving speed [m/s].
    stop_spread : float
        Her stop point moves along her path by a distance drawn from ``[-stop_spread,
        stop_spread]`` [m].
    lateral_spread : float
        Her start moves sideways (along the door) by a distance drawn from ``[-lateral_spread,
        lateral_spread]`` [m], so she enters off the door's centre line.
    """

    start: Pose | None = key(
        None,
        "start pose in the corridor",
        kind="custom",
        parse=_pose_or_none,
        optional=True,
        unit="m, m, rad",
        type_text="[x, y, theta]",
    )
    start_time: float | Span = key(
        0.0, "when she appears and sets off", kind="span", unit="s", low=0.0, high=1e5
    )
    enter: float | None = key(
        None,
        "distance driven in (null: to the goal's centroid)",
        unit="m",
        low=0.0,
        high=100.0,
        open_low=True,
        optional=True,
    )
    back: float = key(0.5, "distance reversed after the bump", unit="m", low=0.0, high=100.0)
    leave: float = key(1.0, "distance driven out after turning", unit="m", low=0.0, high=100.0)
    speed: float | Span = key(
        0.25, "driving speed", kind="span", unit="m/s", low=0.0, high=0.6, open_low=True
    )
    stop_spread: float = key(
        0.0, "half-range of the stop point along her path", unit="m", low=0.0, high=2.0
    )
    lateral_spread: float = key(
        0.0, "half-range of her start along the door", unit="m", low=0.0, high=2.0
    )


@dataclass(frozen=True)
class PersonSettings:
    """A person walking through the scene (paper 6.5: people entering and leaving the doorway).

    Attributes
    ----------
    name : str
    kind : str
        One of :data:`PERSON_KINDS`.
    start_time : float or Span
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
    clothing : str or (shirt, trousers)
        ``default`` (grey-green all over), ``random`` (shirt and trousers drawn from
        :data:`COLOURS` by the run's seed, LILY's red and yellow included), ``lily`` (a red
        shirt and yellow trousers: LILY's colours), or two colours.
    height : float or Span
        Height of the person [m].
    """

    name: str
    kind: str
    start_time: float | Span = key(
        0.0, "when the walk starts", kind="span", unit="s", low=0.0, high=1e5
    )
    speed: float = key(1.0, "walking speed", unit="m/s", low=0.0, high=5.0, open_low=True)
    door: str | None = key(None, "the door (through-door, stop-in-door)", kind="str", optional=True)
    inside: float = key(1.5, "through-door: how far into the room", unit="m", low=0.0, high=100.0)
    outside: float = key(
        1.6, "where the walk starts and ends beyond the door", unit="m", low=0.0, high=100.0
    )
    pause: float = key(1.0, "through-door: time spent inside", unit="s", low=0.0, high=1e5)
    wait: float = key(
        5.0, "stop-in-door: time standing in the doorway", unit="s", low=0.0, high=1e5
    )
    depth: float = key(
        -0.5,
        "stop-in-door: where to stand along the door's outward normal",
        unit="m",
        low=-100.0,
        high=100.0,
    )
    path: tuple[tuple[float, float], ...] = key(
        (), "walk: the polyline", kind="custom", parse=_path, unit="m", type_text="[[x, y], ...]"
    )
    clothing: str | tuple[RGB, RGB] = key(
        "default",
        "default, random, lily or [shirt, trousers]",
        kind="custom",
        parse=_clothing,
        type_text="choice or [colour, colour]",
    )
    height: float | Span = key(
        1.69, "height of the person", kind="span", unit="m", low=1.0, high=2.2
    )


@dataclass(frozen=True)
class DecoySettings:
    """Something that looks like LILY, standing still where it is put (never the target).

    Attributes
    ----------
    name : str
    kind : str
        One of :data:`DECOY_KINDS`.
    at : (x, y, theta)
        Where it stands [m, m, rad]: in free space, or beyond a door (in the corridor).
    """

    name: str
    kind: str = key("lily", "what it looks like", kind="choice", choices=DECOY_KINDS)
    at: Pose = key(
        (0.0, 0.0, 0.0),
        "where it stands",
        kind="custom",
        parse=_decoy_at,
        unit="m, m, rad",
        type_text="[x, y] or [x, y, theta]",
    )


@dataclass(frozen=True)
class CameraNoise:
    """The camera's imperfections, per run (drawn from the seed) and per frame.

    Attributes
    ----------
    sigma : float or Span
        Standard deviation of the sensor noise added to every pixel and channel [0-255].
    gain : float or Span
        Exposure: every pixel is multiplied by it.
    bias : float or Span
        Brightness offset added to every pixel [0-255].
    blur : float or Span
        Standard deviation of a Gaussian blur (focus) [px]; 0: none.
    flicker : float
        Standard deviation of a per-frame change of the gain (auto-exposure hunting).
    """

    sigma: float | Span = key(
        0.0, "sensor noise, standard deviation", kind="span", unit="grey levels", low=0.0, high=40.0
    )
    gain: float | Span = key(1.0, "exposure multiplier", kind="span", low=0.2, high=3.0)
    bias: float | Span = key(
        0.0, "brightness offset", kind="span", unit="grey levels", low=-100.0, high=100.0
    )
    blur: float | Span = key(
        0.0, "focus blur, standard deviation", kind="span", unit="px", low=0.0, high=5.0
    )
    flicker: float = key(0.0, "per-frame change of the gain, standard deviation", low=0.0, high=0.5)


@dataclass(frozen=True)
class Lighting:
    """The renderer's light, per run (drawn from the seed).

    Attributes
    ----------
    ambient, diffuse : float or Span
        Ambient and diffuse coefficients of the light.
    direction : float or Span
        Azimuth of the light's direction [rad] (its elevation stays fixed).
    """

    ambient: float | Span = key(0.6, "ambient light", kind="span", low=0.0, high=1.0)
    diffuse: float | Span = key(0.4, "diffuse light", kind="span", low=0.0, high=1.0)
    direction: float | Span = key(
        -0.6435, "azimuth of the light", kind="span", unit="rad", low=-math.pi, high=math.pi
    )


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
        by it (paper 4 and 6.2), and the vision loop allows TOMMY's believed position to be
        that far off.
    heading_uncertainty : float
        The worst-case error of TOMMY's believed heading at the viewpoint [rad]: the field of
        view keeps that margin, and the vision loop allows it.
    camera : CameraNoise
    lighting : Lighting
    """

    odometry_slip: float = key(
        0.0, "TOMMY's random wheel slip, standard deviation", low=0.0, high=0.5
    )
    wheel_radius_error: tuple[float, float] = key(
        (0.0, 0.0),
        "systematic wheel radius errors",
        kind="custom",
        parse=_pair,
        type_text="[left, right]",
    )
    position_uncertainty: float = key(
        0.1, "worst-case placement error eps", unit="m", low=0.0, high=100.0
    )
    heading_uncertainty: float = key(
        0.02, "worst-case heading error at the viewpoint", unit="rad", low=0.0, high=0.5
    )
    camera: CameraNoise = key(
        None, "the camera's imperfections", kind="section", factory=CameraNoise
    )
    lighting: Lighting = key(None, "the light", kind="section", factory=Lighting)


#: How the viewpoint planner uses the camera and the target's size (:mod:`visplan.sensing`).
SENSING_RULES = ("required", "fallback", "paper")


@dataclass(frozen=True)
class PlannerSettings:
    """:func:`visplan.plan_viewpoint` settings.

    Attributes
    ----------
    robot_radius : float
        TOMMY's disc [m] (raised to its collision radius, wheels included).
    spacing : float
        Distance between candidate viewpoints along the placement region's edges [m].
    time_limit : float
        Wall-clock safety cap of one OMPL planning call [s]; planning ends by ``iterations``
        first, so a seed gives the same plan on any machine. When the cap fires, the run
        reports it.
    iterations : int
        The deterministic budget of one OMPL call (validity checks of its planner loop).
    use_ompl : bool
        Whether OMPL may be used when no one-step motion exists.
    sensing : str
        ``required``: a viewpoint must also satisfy the field-of-view and recognition-range
        constraints (:mod:`visplan.sensing`), or the run is unreachable with the reason;
        ``fallback``: if none does, use the paper's rule (complete visibility only) and say so;
        ``paper``: the paper's rule only (complete visibility).
    """

    robot_radius: float = key(
        0.23, "TOMMY's disc radius", unit="m", low=0.0, high=10.0, open_low=True
    )
    spacing: float = key(
        0.1, "distance between candidate viewpoints", unit="m", low=0.005, high=10.0
    )
    time_limit: float = key(
        5.0, "wall-clock safety cap of one OMPL call", unit="s", low=0.0, high=600.0, open_low=True
    )
    iterations: int = key(
        20000,
        "deterministic budget of one OMPL call (validity checks)",
        kind="int",
        low=100,
        high=10_000_000,
    )
    use_ompl: bool = key(True, "OMPL may plan when no one-step motion exists", kind="bool")
    sensing: str = key(
        "required",
        "how the camera and target size shape the viewpoint",
        kind="choice",
        choices=SENSING_RULES,
    )


@dataclass(frozen=True)
class CameraSettings:
    """TOMMY's camera: image size [px] and horizontal field of view [rad]."""

    width: int = key(320, "image width", kind="int", unit="px", low=16, high=1280)
    height: int = key(240, "image height", kind="int", unit="px", low=16, high=960)
    hfov: float = key(
        math.radians(60.0), "horizontal field of view", unit="rad", low=0.0, high=3.0, open_low=True
    )


#: The vision loop's decision rules: ``footprint`` (a match must be the target standing in the
#: goal, :mod:`visplan.recognition`) or ``paper`` (the paper's translation-only match at the
#: planned distance, :func:`visplan.vision.locate`).
VISION_RULES = ("footprint", "paper")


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
        ``paper`` rule: pixels added around the projected goal (and half the model's size)
        when cropping [px].
    camera : CameraSettings
    rule : str
        One of :data:`VISION_RULES`.
    reverse_fraction : float
        ``footprint`` rule: at least this fraction of the edge pixels inside the model's box
        must lie within ``threshold`` of a model point.
    confirm_frames : int
        ``footprint`` rule: consecutive frames with an accepted sighting that make a detection.
    blur : float
        Gaussian smoothing before Canny [px] (0: none).
    """

    model_distance: float = key(
        4.0, "distance of LILY's calibration picture", unit="m", low=0.5, high=20.0
    )
    fraction: float = key(
        0.8, "fraction of model points that must fit", low=0.0, high=1.0, open_low=True
    )
    threshold: float = key(
        2.0, "largest distance of a fitting point to an edge", unit="px", low=0.0, high=20.0
    )
    frame_period: float = key(
        0.2, "time between frames", unit="s", low=0.0, high=10.0, open_low=True
    )
    crop_margin: float = key(
        10.0, "paper rule: pixels around the projected goal", unit="px", low=0.0, high=1000.0
    )
    camera: CameraSettings = key(None, "TOMMY's camera", kind="section", factory=CameraSettings)
    rule: str = key("footprint", "the decision rule", kind="choice", choices=VISION_RULES)
    reverse_fraction: float = key(
        0.5, "footprint rule: fraction of box edges the model explains", low=0.0, high=1.0
    )
    confirm_frames: int = key(
        2, "footprint rule: consecutive frames that confirm", kind="int", low=1, high=100
    )
    blur: float = key(0.0, "Gaussian smoothing before Canny", unit="px", low=0.0, high=5.0)


@dataclass(frozen=True)
class Limits:
    """How long a run may take: watching without a match [s of simulated time], the whole run
    [s of simulated time] and the wall clock [s] (a safety cap, reported when it fires)."""

    watch_s: float = key(
        30.0, "watching without a detection", unit="s", low=0.0, high=1e5, open_low=True
    )
    sim_s: float = key(
        180.0, "the whole run, simulated", unit="s", low=0.0, high=1e5, open_low=True
    )
    wall_s: float = key(
        120.0, "the whole run, wall clock (safety cap)", unit="s", low=0.0, high=1e5, open_low=True
    )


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

    outcome: str = key("detected", "the outcome", kind="choice", choices=OUTCOMES)
    planner: str | None = key(
        None,
        "one-step or ompl (null: either)",
        kind="choice",
        choices=("one-step", "ompl"),
        optional=True,
    )
    within_s: float | None = key(
        None,
        "detection after LILY is in position and watched",
        unit="s",
        low=0.0,
        high=1e5,
        optional=True,
    )
    false_matches: int | None = key(
        0, "at most this many false matches", kind="int", low=0, optional=True
    )
    lily_leaves: bool = key(False, "LILY ends outside the room", kind="bool")

"""Scene files: a map (boundary, furniture, doors) plus named regions and poses.

A scene file is YAML (every key: docs/scene-format.md)::

    name: cornell-robotics-lab
    boundary: [[0, 0], [11, 0], [11, 8], [0, 8]]     # [m], the room's walls
    wall_height: 2.4                                  # [m]
    doors:
      - {name: door, at: [[11, 5.4], [11, 6.4]]}      # a gap in the boundary wall
    obstacles:
      - {name: desk-1, kind: desk, height: 0.75, polygon: [[1, 1], [2.5, 1], [2.5, 1.8], [1, 1.8]]}
    regions:
      doorway: [[10.3, 5.6], [10.8, 5.6], [10.8, 6.2], [10.3, 6.2]]
    poses:
      tommy-west: [1.0, 4.0, 0.0]                     # x [m], y [m], theta [rad]

Every mistake is reported as a :class:`~visplan.errors.SceneError` whose message starts with the
file, then the entry, then the reason; a misspelled key is an error, never ignored.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Mapping
from dataclasses import MISSING, Field, dataclass, field, fields
from pathlib import Path
from typing import Any

import shapely
from shapely.geometry import Polygon

from visplan.data_files import (
    FORMAT_REFERENCE,
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_NODES,
    SUFFIXES,
    available_data_files,
    check_size,
    read_yaml,
    resolve_data_file,
)
from visplan.environment import Environment
from visplan.errors import SceneError
from visplan.geometry import as_point, as_polygon, as_pose
from visplan.text import brief, printable

__all__ = [
    "FORMAT_REFERENCE",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NAME_LENGTH",
    "MAX_NODES",
    "MAX_POLYGON_VERTICES",
    "MAX_SCENE_VERTICES",
    "OBSTACLE_KINDS",
    "SUFFIXES",
    "Door",
    "Obstacle",
    "ReadOnlyMapping",
    "Scene",
    "available_data_files",
    "available_scenes",
    "brief",
    "check_size",
    "load_scene",
    "read_yaml",
    "resolve_data_file",
    "scene_from_dict",
]

# -- limits (docs/scene-format.md; each is checked before the work it bounds) ---------------

#: The most vertices of one polygon (boundary, obstacle or region).
MAX_POLYGON_VERTICES = 10_000
#: The most vertices of a whole scene: boundary, obstacles and regions together.
MAX_SCENE_VERTICES = 100_000
#: The longest name [characters] of a scene, obstacle, door, region or pose.
MAX_NAME_LENGTH = 200

#: The kinds of furniture a scene may name; the simulator and the drawings colour by kind.
OBSTACLE_KINDS = (
    "desk",
    "table",
    "chair",
    "couch",
    "bookshelf",
    "cabinet",
    "shelf",
    "pallet",
    "column",
    "wall",
    "machine",
    "other",
)


def _key(
    key: str | None = None,
    *,
    required: bool = False,
    default: Any = MISSING,
    factory: Any = MISSING,
    shown: Any = None,
    low: float | None = None,
    high: float | None = None,
    unit: str = "",
) -> Any:
    """A dataclass field with its place in the file: key, required, default, range and unit.

    The loader's allowed keys, defaults and ranges are read from these (one home for each),
    and so is the check that ``docs/scene-format.md`` lists every key. ``default`` is the
    dataclass's default too; ``shown`` is the file's default where the field has none.
    """
    meta: dict[str, Any] = {
        "key": key,
        "required": required,
        "default": default if default is not MISSING else shown,
        "unit": unit,
    }
    if low is not None or high is not None:
        meta["range"] = (low, high)
    if default is not MISSING:
        return field(default=default, metadata=meta)
    if factory is not MISSING:
        return field(default_factory=factory, metadata=meta)
    return field(metadata=meta)


def _file_keys(cls: type) -> dict[str, Field[Any]]:
    """The file keys of a dataclass (fields without a key are not in the file)."""
    out: dict[str, Field[Any]] = {}
    for f in fields(cls):
        key = f.metadata.get("key")
        if key is not None and key not in out:
            out[key] = f
    return out


def _required(cls: type) -> set[str]:
    return {k for k, f in _file_keys(cls).items() if f.metadata["required"]}


class ReadOnlyMapping(Mapping[str, Any]):
    """A mapping that cannot be changed after it is made (a scene's regions and poses).

    Unlike :class:`types.MappingProxyType` it pickles (scenes travel to worker processes).

    Examples
    --------
    >>> m = ReadOnlyMapping({"a": 1})
    >>> m["a"], len(m), dict(m)
    (1, 1, {'a': 1})
    >>> m["b"] = 2
    Traceback (most recent call last):
    ...
    TypeError: 'ReadOnlyMapping' object does not support item assignment
    """

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, Any] | None = None) -> None:
        self._data = dict(data or {})

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"ReadOnlyMapping({self._data!r})"

    def __getstate__(self) -> dict[str, Any]:
        return self._data

    def __setstate__(self, state: dict[str, Any]) -> None:
        self._data = dict(state)


@dataclass(frozen=True)
class Obstacle:
    """One piece of furniture: a footprint polygon [m] extruded to ``height`` [m]."""

    name: str = _key("name", required=True)
    kind: str = _key("kind", shown="other")
    height: float = _key("height", shown=0.75, low=0.0, high=1e4, unit="m")
    polygon: Polygon = _key("polygon", required=True, unit="m")


@dataclass(frozen=True)
class Door:
    """A gap in the boundary wall between the points ``a`` and ``b`` [m] (for the simulator)."""

    name: str = _key("name", required=True)
    a: tuple[float, float] = _key("at", required=True, unit="m")
    b: tuple[float, float] = _key("at", required=True, unit="m")

    @property
    def width(self) -> float:
        """The gap's width [m]."""
        return math.dist(self.a, self.b)

    @property
    def midpoint(self) -> tuple[float, float]:
        """The centre of the gap [m]."""
        return ((self.a[0] + self.b[0]) / 2.0, (self.a[1] + self.b[1]) / 2.0)


@dataclass(frozen=True)
class Scene:
    """A loaded scene.

    Attributes
    ----------
    name : str
        The scene's name.
    environment : Environment
        Boundary and merged obstacles.
    regions : Mapping[str, Polygon]
        Named goal / failure regions [m], each in free space (read-only).
    poses : Mapping[str, tuple[float, float, float]]
        Named poses ``(x [m], y [m], theta [rad])``, each in free space (read-only).
    obstacles : tuple of Obstacle
        The furniture as written in the file (before merging), with kinds and heights.
    doors : tuple of Door
        Gaps in the boundary wall.
    wall_height : float
        Height of the walls [m].
    description : str
        Free text.
    source : str
        Where the scene came from (a path, or ``"<dict>"``).
    """

    name: str = _key("name", required=True)
    environment: Environment = _key("boundary", required=True, unit="m")
    regions: Mapping[str, Polygon] = _key("regions", factory=ReadOnlyMapping, shown={}, unit="m")
    poses: Mapping[str, tuple[float, float, float]] = _key(
        "poses", factory=ReadOnlyMapping, shown={}, unit="m, m, rad"
    )
    obstacles: tuple[Obstacle, ...] = _key("obstacles", default=())
    doors: tuple[Door, ...] = _key("doors", default=())
    wall_height: float = _key("wall_height", default=2.4, low=0.0, high=1e4, unit="m")
    description: str = _key("description", default="")
    source: str = "<dict>"

    def __post_init__(self) -> None:
        # Read-only views: a scene is shared (by plans, the simulator, worker processes) and
        # must not change under them.
        object.__setattr__(self, "regions", ReadOnlyMapping(self.regions))
        object.__setattr__(self, "poses", ReadOnlyMapping(self.poses))

    def region(self, name: str) -> Polygon:
        """The named region; an unknown name raises SceneError listing the known ones."""
        try:
            return self.regions[name]
        except (KeyError, TypeError):
            known = ", ".join(sorted(self.regions)) or "none"
            raise SceneError(
                f"{self.source}: unknown region {brief(name)} (known regions: {known})"
            ) from None

    def pose(self, name: str) -> tuple[float, float, float]:
        """The named pose; an unknown name raises SceneError listing the known ones."""
        try:
            return self.poses[name]
        except (KeyError, TypeError):
            known = ", ".join(sorted(self.poses)) or "none"
            raise SceneError(
                f"{self.source}: unknown pose {brief(name)} (known poses: {known})"
            ) from None


# -- validation ----------------------------------------------------------------------------


@contextlib.contextmanager
def _entry(source: str, what: str) -> Iterator[None]:
    """Prefix errors raised inside with the file and the entry; wrap anything unexpected."""
    try:
        yield
    except SceneError as exc:
        raise SceneError(f"{source}: {what}: {exc}") from None
    except (
        shapely.errors.ShapelyError,
        ValueError,
        TypeError,
        OverflowError,
        ArithmeticError,
        RecursionError,
    ) as exc:
        raise SceneError(
            f"{source}: {what}: invalid ({type(exc).__name__}: {str(exc)[:200]})"
        ) from None


def _mapping(value: Any, what: str, allowed: set[str], required: set[str]) -> Mapping[str, Any]:
    from visplan.schema import mapping

    return mapping(value, what, allowed, required)


def _name(value: Any, what: str, limit: int = MAX_NAME_LENGTH) -> str:
    """A name: a non-empty string of at most ``limit`` printable characters.

    Control characters (terminal escape sequences among them) are refused: names are printed
    and drawn.
    """
    if not isinstance(value, str):
        raise SceneError(f"{what}: a name must be a string, got {type(value).__name__}")
    if len(value) > limit:
        raise SceneError(
            f"{what}: a name of {len(value)} characters, more than the limit of {limit}"
        )
    if not value.strip():
        raise SceneError(f"{what}: a name must be a non-empty string, got {brief(value, 40)}")
    if not value.isprintable():
        bad = next(ch for ch in value if not ch.isprintable())
        raise SceneError(f"{what}: the name {brief(value, 40)} holds the control character {bad!r}")
    return value


def _ranged(value: Any, f: Field[Any], what: str) -> float:
    """A number within the range a dataclass field declares (see :func:`_key`)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"{what}: expected a number, got {type(value).__name__}")
    low, high = f.metadata["range"]
    x = float(value)
    if not math.isfinite(x) or x <= low or x > high:
        sign = "a positive number" if low == 0 else "a number"
        raise SceneError(
            f"{what}: expected {sign} in ({low:g}, {high:g}] {f.metadata['unit']}, "
            f"got {brief(value, 40)}"
        )
    return x


def _list(value: Any, what: str) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        raise SceneError(f"{what}: expected a list, got {type(value).__name__}")
    return value


def _polygon(value: Any, what: str) -> Polygon:
    """A polygon from a file, its vertex count checked before any work on it."""
    if isinstance(value, list) and len(value) > MAX_POLYGON_VERTICES:
        raise SceneError(
            f"{what}: {len(value)} vertices, more than the limit of {MAX_POLYGON_VERTICES} "
            f"(see {FORMAT_REFERENCE})"
        )
    return as_polygon(value, what)


def _label(kind: str, i: int, entry: Any) -> str:
    label = f"{kind}[{i}]"
    if isinstance(entry, Mapping) and isinstance(entry.get("name"), str):
        label += f" {brief(entry['name'], 40)}"
    return label


class _Budget:
    """The vertices a scene has used so far, against :data:`MAX_SCENE_VERTICES`."""

    def __init__(self) -> None:
        self.used = 0

    def take(self, poly: Polygon) -> Polygon:
        self.used += len(poly.exterior.coords) - 1
        if self.used > MAX_SCENE_VERTICES:
            raise SceneError(
                f"the scene has more than {MAX_SCENE_VERTICES} vertices (the limit; see "
                f"{FORMAT_REFERENCE})"
            )
        return poly


def _top(data: Any, source: str) -> tuple[Mapping[str, Any], str, str, float]:
    """Phase 1: the top-level mapping, the name, the description and the wall height."""
    keys = _file_keys(Scene)
    if isinstance(data, Mapping) and "boundary" not in data and set(data) - set(keys):
        # Not a scene with a typo but some other file (a path mistyped in a scenario's
        # ``scene:``): its keys are its contents, and are not quoted.
        raise SceneError(
            f"{source}: does not look like a scene file (no 'boundary' key; the format: "
            f"{FORMAT_REFERENCE})"
        )
    with _entry(source, "scene"):
        try:
            top = _mapping(data, "top level", set(keys), _required(Scene))
        except SceneError as exc:
            raise SceneError(f"{exc}; the format: {FORMAT_REFERENCE}") from None
    with _entry(source, "name"):
        name = _name(top["name"], "name")
    description = top.get("description", keys["description"].metadata["default"])
    if description is None:
        description = ""
    if not isinstance(description, str):
        raise SceneError(f"{source}: description: expected a string")
    wall_height = keys["wall_height"].metadata["default"]
    if "wall_height" in top:
        with _entry(source, "wall_height"):
            wall_height = _ranged(top["wall_height"], keys["wall_height"], "value")
    return top, name, description, wall_height


def _obstacles(
    top: Mapping[str, Any], boundary: Polygon, source: str, budget: _Budget
) -> list[Obstacle]:
    """Phase 2: the furniture, each a named polygon inside the boundary."""
    keys = _file_keys(Obstacle)
    obstacles: list[Obstacle] = []
    seen: set[str] = set()
    with _entry(source, "obstacles"):
        entries = _list(top.get("obstacles"), "value")
    for i, entry in enumerate(entries):
        with _entry(source, _label("obstacles", i, entry)):
            m = _mapping(entry, "entry", set(keys), _required(Obstacle))
            oname = _name(m["name"], "name")
            if oname in seen:
                raise SceneError(f"duplicate obstacle name {oname!r}")
            seen.add(oname)
            kind = m.get("kind", keys["kind"].metadata["default"])
            if kind not in OBSTACLE_KINDS:
                raise SceneError(
                    f"kind {brief(kind, 40)} is not recognized "
                    f"(valid kinds: {', '.join(OBSTACLE_KINDS)})"
                )
            height = _ranged(
                m.get("height", keys["height"].metadata["default"]), keys["height"], "height"
            )
            poly = budget.take(_polygon(m["polygon"], "polygon"))
            outside = poly.difference(boundary).area
            if outside > 1e-9 * max(poly.length, 1.0):
                raise SceneError(f"lies outside the boundary ({outside:.3g} m^2 outside)")
            obstacles.append(Obstacle(oname, kind, height, poly))
    return obstacles


def _doors(top: Mapping[str, Any], boundary: Polygon, env: Environment, source: str) -> list[Door]:
    """Phase 4: the doors, gaps whose ends and middle lie on the boundary wall."""
    keys = _file_keys(Door)
    doors: list[Door] = []
    names: set[str] = set()
    with _entry(source, "doors"):
        entries = _list(top.get("doors"), "value")
    for i, entry in enumerate(entries):
        with _entry(source, _label("doors", i, entry)):
            m = _mapping(entry, "entry", set(keys), _required(Door))
            dname = _name(m["name"], "name")
            if dname in names:
                raise SceneError(f"duplicate door name {dname!r}")
            names.add(dname)
            at = m["at"]
            if not isinstance(at, list) or len(at) != 2:
                raise SceneError("at: expected two points [[x, y], [x, y]]")
            a = as_point(at[0], "at[0]")
            b = as_point(at[1], "at[1]")
            if math.dist(a, b) <= env.tolerance:
                raise SceneError("at: the two ends of the door coincide")
            ring = boundary.exterior
            mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
            for p, what in ((a, "at[0]"), (b, "at[1]"), (mid, "the door's middle")):
                d = ring.distance(shapely.Point(p))
                if d > 1e-6 * env.scale:
                    raise SceneError(f"{what} is {d:.3g} m from the boundary wall")
            doors.append(Door(dname, a, b))
    return doors


def _named_map(top: Mapping[str, Any], key: str, source: str, shape: str) -> Mapping[Any, Any]:
    with _entry(source, key):
        value = top.get(key) or {}
        if not isinstance(value, Mapping):
            raise SceneError(f"expected a mapping of name: {shape}, got {type(value).__name__}")
    return value


def _regions(
    top: Mapping[str, Any], env: Environment, source: str, budget: _Budget
) -> dict[str, Polygon]:
    """Phase 5: the named regions, each a polygon in free space."""
    regions: dict[str, Polygon] = {}
    for rname, value in _named_map(top, "regions", source, "polygon").items():
        with _entry(source, f"regions {brief(rname, 40)}"):
            _name(rname, "name")
            poly = budget.take(_polygon(value, "polygon"))
            outside = poly.difference(env.free_space).area
            if outside > 1e-9 * max(poly.length, 1.0):
                raise SceneError(
                    f"lies outside free space ({outside:.3g} m^2 in obstacles or beyond the walls)"
                )
            regions[rname] = poly
    return regions


def _poses(
    top: Mapping[str, Any], env: Environment, regions: Mapping[str, Polygon], source: str
) -> dict[str, tuple[float, float, float]]:
    """Phase 6: the named poses, each in free space, none named like a region."""
    poses: dict[str, tuple[float, float, float]] = {}
    for pname, value in _named_map(top, "poses", source, "[x, y, theta]").items():
        with _entry(source, f"poses {brief(pname, 40)}"):
            _name(pname, "name")
            if pname in regions:
                raise SceneError(f"the name {pname!r} is used by a region too")
            pose = as_pose(value, "value")
            if not env.is_free(pose[0], pose[1]):
                raise SceneError(f"({pose[0]:g}, {pose[1]:g}) is not in free space")
            poses[pname] = pose
    return poses


def scene_from_dict(data: Any, source: str = "<dict>") -> Scene:
    """Build and validate a :class:`Scene` from the parsed contents of a scene file.

    The phases, in order: the size of the whole document (:func:`check_size`), the top level
    (name, description, wall height), the boundary, the obstacles, the environment (obstacles
    merged), the doors, the regions, the poses. Allowed keys, defaults and ranges come from the
    fields of :class:`Scene`, :class:`Obstacle` and :class:`Door`; the format is described in
    ``docs/scene-format.md``.

    Parameters
    ----------
    data
        The mapping a scene YAML file parses to.
    source
        How error messages name the origin (the file's path).

    Raises
    ------
    SceneError
        With ``source``, the entry and the reason.

    Examples
    --------
    >>> scene = scene_from_dict({"name": "box", "boundary": [[0, 0], [4, 0], [4, 3], [0, 3]],
    ...                          "regions": {"goal": [[1, 1], [2, 1], [2, 2], [1, 2]]}})
    >>> scene.wall_height, scene.region("goal").area
    (2.4, 1.0)
    >>> scene_from_dict({"name": "box", "boundary": [[0, 0], [4, 0], [4, 3], [0, 3]],
    ...                  "wall_hieght": 3})
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: <dict>: scene: top level: unknown key 'wall_hieght' (allowed: ...); \
the format: docs/scene-format.md
    """
    source = printable(source)
    check_size(data, source)
    top, name, description, wall_height = _top(data, source)
    budget = _Budget()
    with _entry(source, "boundary"):
        boundary = budget.take(_polygon(top["boundary"], "polygon"))
    obstacles = _obstacles(top, boundary, source, budget)
    with _entry(source, "environment"):
        env = Environment(
            boundary, [o.polygon for o in obstacles], names=[o.name for o in obstacles]
        )
    doors = _doors(top, boundary, env, source)
    regions = _regions(top, env, source, budget)
    poses = _poses(top, env, regions, source)
    return Scene(
        name=name,
        environment=env,
        regions=regions,
        poses=poses,
        obstacles=tuple(obstacles),
        doors=tuple(doors),
        wall_height=wall_height,
        description=description,
        source=source,
    )


def available_scenes() -> list[str]:
    """The names of the scene files shipped with visplan (without ``.yaml``)."""
    return available_data_files("scenes")


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scene file.

    Parameters
    ----------
    path
        A path to a YAML scene file (it must exist), or the bare name of a shipped scene
        (``"cornell_lab"``).

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        A missing, unreadable or oversized file, malformed YAML, or an invalid entry; the
        message names the file, the entry and the reason.

    Examples
    --------
    >>> scene = load_scene("cornell_lab")
    >>> scene.name, "doorway" in scene.regions
    ('cornell-robotics-lab', True)
    """
    if not isinstance(path, (str, Path)):
        raise SceneError(f"load_scene: expected a path, got {type(path).__name__}")
    file = resolve_data_file(path, "scenes")
    source = printable(str(path)[:300])
    return scene_from_dict(read_yaml(file, source), source)

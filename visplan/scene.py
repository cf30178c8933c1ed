"""Scene files: a map (boundary, furniture, doors) plus named regions and poses.

A scene file is YAML (see DESIGN.md)::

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
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import shapely
import yaml
from shapely.geometry import Polygon

from visplan.environment import Environment
from visplan.errors import SceneError
from visplan.geometry import as_point, as_polygon, as_pose

__all__ = [
    "OBSTACLE_KINDS",
    "Door",
    "Obstacle",
    "Scene",
    "available_data_files",
    "available_scenes",
    "load_scene",
    "read_yaml",
    "resolve_data_file",
    "scene_from_dict",
]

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

_TOP_KEYS = {
    "name",
    "description",
    "boundary",
    "wall_height",
    "doors",
    "obstacles",
    "regions",
    "poses",
}
_OBSTACLE_KEYS = {"name", "kind", "height", "polygon"}
_DOOR_KEYS = {"name", "at"}


@dataclass(frozen=True)
class Obstacle:
    """One piece of furniture: a footprint polygon [m] extruded to ``height`` [m]."""

    name: str
    kind: str
    height: float
    polygon: Polygon


@dataclass(frozen=True)
class Door:
    """A gap in the boundary wall between the points ``a`` and ``b`` [m] (for the simulator)."""

    name: str
    a: tuple[float, float]
    b: tuple[float, float]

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
        Named goal / failure regions [m], each in free space.
    poses : Mapping[str, tuple[float, float, float]]
        Named poses ``(x [m], y [m], theta [rad])``, each in free space.
    obstacles : tuple of Obstacle
        The furniture as written in the file (before merging), with kinds and heights.
    doors : tuple of Door
        Gaps in the boundary wall.
    wall_height : float
        Height of the walls [m].
    source : str
        Where the scene came from (a path, or ``"<dict>"``).
    """

    name: str
    environment: Environment
    regions: Mapping[str, Polygon] = field(default_factory=dict)
    poses: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    obstacles: tuple[Obstacle, ...] = ()
    doors: tuple[Door, ...] = ()
    wall_height: float = 2.4
    description: str = ""
    source: str = "<dict>"

    def region(self, name: str) -> Polygon:
        """The named region; an unknown name raises SceneError listing the known ones."""
        try:
            return self.regions[name]
        except (KeyError, TypeError):
            known = ", ".join(sorted(self.regions)) or "none"
            raise SceneError(
                f"{self.source}: unknown region {name!r} (known regions: {known})"
            ) from None

    def pose(self, name: str) -> tuple[float, float, float]:
        """The named pose; an unknown name raises SceneError listing the known ones."""
        try:
            return self.poses[name]
        except (KeyError, TypeError):
            known = ", ".join(sorted(self.poses)) or "none"
            raise SceneError(
                f"{self.source}: unknown pose {name!r} (known poses: {known})"
            ) from None


# -- YAML ----------------------------------------------------------------------------------


class _StrictLoader(yaml.SafeLoader):
    """A safe loader that rejects duplicate keys (PyYAML silently keeps the last one)."""


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    loader.flatten_mapping(node)
    seen: dict[Any, Any] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        with contextlib.suppress(TypeError):
            if key in seen:
                raise SceneError(f"line {key_node.start_mark.line + 1}: duplicate key {key!r}")
            seen[key] = True
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
    _construct_mapping,
)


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
        raise SceneError(f"{source}: {what}: invalid ({type(exc).__name__}: {exc})") from None


def _mapping(value: Any, what: str, allowed: set[str], required: set[str]) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise SceneError(f"{what}: expected a mapping, got {type(value).__name__}")
    for k in value:
        if not isinstance(k, str):
            raise SceneError(f"{what}: keys must be strings, got {k!r:.40}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise SceneError(
            f"{what}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})"
        )
    missing = sorted(required - set(value))
    if missing:
        raise SceneError(f"{what}: missing required key {missing[0]!r}")
    return value


def _name(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise SceneError(f"{what}: a name must be a non-empty string, got {value!r:.40}")
    return value


def _positive(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"{what}: expected a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x) or x <= 0.0 or x > 1e4:
        raise SceneError(f"{what}: expected a positive number of metres, got {value!r}")
    return x


def _list(value: Any, what: str) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        raise SceneError(f"{what}: expected a list, got {type(value).__name__}")
    return value


def scene_from_dict(data: Any, source: str = "<dict>") -> Scene:
    """Build and validate a :class:`Scene` from the parsed contents of a scene file.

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
    """
    with _entry(source, "scene"):
        top = _mapping(data, "top level", _TOP_KEYS, {"name", "boundary"})
    with _entry(source, "name"):
        name = _name(top["name"], "name")
    description = top.get("description") or ""
    if not isinstance(description, str):
        raise SceneError(f"{source}: description: expected a string")
    wall_height = 2.4
    if "wall_height" in top:
        with _entry(source, "wall_height"):
            wall_height = _positive(top["wall_height"], "value")
    with _entry(source, "boundary"):
        boundary = as_polygon(top["boundary"], "polygon")

    obstacles: list[Obstacle] = []
    seen: set[str] = set()
    with _entry(source, "obstacles"):
        entries = _list(top.get("obstacles"), "value")
    for i, entry in enumerate(entries):
        label = f"obstacles[{i}]"
        if isinstance(entry, Mapping) and isinstance(entry.get("name"), str):
            label += f" {entry['name']!r}"
        with _entry(source, label):
            m = _mapping(entry, "entry", _OBSTACLE_KEYS, {"name", "polygon"})
            oname = _name(m["name"], "name")
            if oname in seen:
                raise SceneError(f"duplicate obstacle name {oname!r}")
            seen.add(oname)
            kind = m.get("kind", "other")
            if kind not in OBSTACLE_KINDS:
                raise SceneError(
                    f"kind {kind!r} is not recognized (valid kinds: {', '.join(OBSTACLE_KINDS)})"
                )
            height = _positive(m.get("height", 0.75), "height")
            poly = as_polygon(m["polygon"], "polygon")
            outside = poly.difference(boundary).area
            if outside > 1e-9 * max(poly.length, 1.0):
                raise SceneError(f"lies outside the boundary ({outside:.3g} m^2 outside)")
            obstacles.append(Obstacle(oname, kind, height, poly))

    with _entry(source, "environment"):
        env = Environment(
            boundary, [o.polygon for o in obstacles], names=[o.name for o in obstacles]
        )
    tol = env.tolerance

    doors: list[Door] = []
    door_names: set[str] = set()
    with _entry(source, "doors"):
        door_entries = _list(top.get("doors"), "value")
    for i, entry in enumerate(door_entries):
        label = f"doors[{i}]"
        if isinstance(entry, Mapping) and isinstance(entry.get("name"), str):
            label += f" {entry['name']!r}"
        with _entry(source, label):
            m = _mapping(entry, "entry", _DOOR_KEYS, {"name", "at"})
            dname = _name(m["name"], "name")
            if dname in door_names:
                raise SceneError(f"duplicate door name {dname!r}")
            door_names.add(dname)
            at = m["at"]
            if not isinstance(at, list) or len(at) != 2:
                raise SceneError("at: expected two points [[x, y], [x, y]]")
            a = as_point(at[0], "at[0]")
            b = as_point(at[1], "at[1]")
            if math.dist(a, b) <= tol:
                raise SceneError("at: the two ends of the door coincide")
            ring = boundary.exterior
            mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
            for p, what in ((a, "at[0]"), (b, "at[1]"), (mid, "the door's middle")):
                d = ring.distance(shapely.Point(p))
                if d > 1e-6 * env.scale:
                    raise SceneError(f"{what} is {d:.3g} m from the boundary wall")
            doors.append(Door(dname, a, b))

    regions: dict[str, Polygon] = {}
    with _entry(source, "regions"):
        reg_map = top.get("regions") or {}
        if not isinstance(reg_map, Mapping):
            raise SceneError(f"expected a mapping of name: polygon, got {type(reg_map).__name__}")
    for rname, value in reg_map.items():
        with _entry(source, f"regions {rname!r}"):
            _name(rname, "name")
            poly = as_polygon(value, "polygon")
            outside = poly.difference(env.free_space).area
            if outside > 1e-9 * max(poly.length, 1.0):
                raise SceneError(
                    f"lies outside free space ({outside:.3g} m^2 in obstacles or beyond the walls)"
                )
            regions[rname] = poly

    poses: dict[str, tuple[float, float, float]] = {}
    with _entry(source, "poses"):
        pose_map = top.get("poses") or {}
        if not isinstance(pose_map, Mapping):
            raise SceneError(
                f"expected a mapping of name: [x, y, theta], got {type(pose_map).__name__}"
            )
    for pname, value in pose_map.items():
        with _entry(source, f"poses {pname!r}"):
            _name(pname, "name")
            if pname in regions:
                raise SceneError(f"the name {pname!r} is used by a region too")
            pose = as_pose(value, "value")
            if not env.is_free(pose[0], pose[1]):
                raise SceneError(f"({pose[0]:g}, {pose[1]:g}) is not in free space")
            poses[pname] = pose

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


# -- files ---------------------------------------------------------------------------------


def _packaged(kind: str) -> Path | None:
    """The folder of shipped scene or scenario files (inside the installed package)."""
    try:
        return Path(str(resources.files(f"visplan._{kind}")))
    except ModuleNotFoundError:
        # Running from a source checkout without installing: the folder sits beside visplan/.
        folder = Path(__file__).resolve().parent.parent / kind
        return folder if folder.is_dir() else None


def available_data_files(kind: str = "scenes") -> list[str]:
    """The names of the shipped files of a kind (``"scenes"`` or ``"scenarios"``), no suffix."""
    folder = _packaged(kind)
    if folder is None or not folder.is_dir():
        return []
    return sorted(p.stem for p in folder.glob("*.yaml"))


def available_scenes() -> list[str]:
    """The names of the scene files shipped with visplan (without ``.yaml``)."""
    return available_data_files("scenes")


def resolve_data_file(path: str | Path, kind: str = "scenes") -> Path:
    """Find a scene (or scenario) file by path, or by name among the shipped ones.

    ``"scenes/cornell_lab.yaml"`` resolves from any working directory: if no such file exists
    relative to the current directory, the file of that name shipped with visplan is used.
    ``"cornell_lab"`` and ``"lab"`` work too.
    """
    p = Path(path)
    if p.is_file():
        return p
    folder = _packaged(kind)
    if folder is not None:
        stem = p.name[:-5] if p.name.endswith(".yaml") else p.name
        for candidate in (folder / f"{stem}.yaml", folder / f"cornell_{stem}.yaml"):
            if candidate.is_file():
                return candidate
    known = ", ".join(available_data_files(kind)) or "none"
    raise SceneError(f"{path}: no such {kind[:-1]} file (shipped {kind}: {known})")


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scene file.

    Parameters
    ----------
    path
        A path to a YAML scene file, or the name of a shipped scene (``"cornell_lab"``).

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        A missing or unreadable file, malformed YAML, or an invalid entry; the message names the
        file, the entry and the reason.

    Examples
    --------
    >>> scene = load_scene("scenes/cornell_lab.yaml")
    >>> scene.name, "doorway" in scene.regions
    ('cornell-robotics-lab', True)
    """
    if not isinstance(path, (str, Path)):
        raise SceneError(f"load_scene: expected a path, got {type(path).__name__}")
    file = resolve_data_file(path, "scenes")
    return scene_from_dict(read_yaml(file, str(path)), str(path))


def read_yaml(file: Path, source: str) -> Any:
    """Parse a YAML data file strictly (duplicate keys are errors).

    Parameters
    ----------
    file
        The file to read.
    source
        How error messages name it (the path the user gave).

    Raises
    ------
    SceneError
        An unreadable file or malformed YAML, with ``source`` and the line.
    """
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{source}: cannot read the file ({exc})") from None
    try:
        data = yaml.load(text, Loader=_StrictLoader)
    except SceneError as exc:
        raise SceneError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise SceneError(f"{source}: {where}malformed YAML ({problem})") from None
    except RecursionError:
        raise SceneError(f"{source}: the YAML nests too deeply") from None
    return data

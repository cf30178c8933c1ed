"""Reading the project's YAML files safely, and finding them: scene and scenario files alike.

:func:`read_yaml` reads a file within the limits below (its size before parsing; aliases,
nesting and duplicate keys while constructing, with a strict safe loader), so a hostile file is
refused with a :class:`~visplan.errors.SceneError` naming it, never expanded.
:func:`resolve_data_file` turns a path or the bare name of a shipped file into the file to read.
The formats themselves are validated by :mod:`visplan.scene` and :mod:`visplan.scenario`.
"""

from __future__ import annotations

import contextlib
import re
import stat
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from visplan.errors import SceneError
from visplan.text import brief, printable

__all__ = [
    "FORMAT_REFERENCE",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "SUFFIXES",
    "available_data_files",
    "check_size",
    "read_yaml",
    "resolve_data_file",
]

#: Where the scene file format is described; error messages point there.
FORMAT_REFERENCE = "docs/scene-format.md"

#: The largest scene or scenario file read [bytes]. A 50 MB file took minutes to parse.
MAX_FILE_BYTES = 4 * 1024 * 1024
#: The most YAML nodes a file may hold once its aliases are expanded. A few hundred bytes of
#: nested aliases expand to billions of nodes; a 4 MiB file without aliases holds well under
#: a million.
MAX_NODES = 1_000_000
#: The deepest nesting of lists and mappings (a scene needs 4).
MAX_DEPTH = 32
#: The endings a scene or scenario file must have.
SUFFIXES = (".yaml", ".yml")


# -- YAML ----------------------------------------------------------------------------------

# libyaml's parser when pyyaml has it (it parses about ten times faster); the construction,
# and with it the checks below, is the same Python code either way.
_Base: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _StrictLoader(_Base):
    """A safe loader that rejects duplicate keys (PyYAML silently keeps the last one)."""


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue  # keys merged in with `<<:` may be overridden: only written keys count
        key = loader.construct_object(key_node, deep=deep)
        with contextlib.suppress(TypeError):
            if key in seen:
                raise SceneError(
                    f"line {key_node.start_mark.line + 1}: duplicate key {brief(key, 40)}"
                )
            seen.add(key)
    loader.flatten_mapping(node)
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
    _construct_mapping,
)


def check_size(data: Any, source: str = "<dict>") -> Any:
    """Refuse a parsed document too large or too deep once its shared parts are counted.

    YAML aliases (``&a`` / ``*a``) make one list appear in many places: pyyaml shares the
    object, so the document is small in memory but every walk over it (validation, ``repr``)
    sees the expanded size, which a few hundred bytes can make astronomical. This walk counts
    each appearance and stops at :data:`MAX_NODES`, so it costs at most that many steps;
    a structure that contains itself is refused too.

    Parameters
    ----------
    data
        What a YAML file parsed to (or a dict handed to :func:`scene_from_dict`).
    source
        How the message names the origin.

    Returns
    -------
    Any
        ``data``, unchanged.

    Raises
    ------
    SceneError
        More than :data:`MAX_NODES` values, nesting deeper than :data:`MAX_DEPTH`, or a cycle.

    Examples
    --------
    >>> row = [0.0] * 2000
    >>> check_size([row] * 1000, "bomb.yaml")       # 2 million values, 2,001 objects
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: bomb.yaml: more than 1000000 values once aliases are expanded \
(the limit; see docs/scene-format.md)
    """
    count = 0
    on_path: set[int] = set()
    # An explicit stack (no recursion): (value, depth, leaving?)
    stack: list[tuple[Any, int, bool]] = [(data, 0, False)]
    while stack:
        value, depth, leaving = stack.pop()
        if leaving:
            on_path.discard(id(value))
            continue
        count += 1
        if count > MAX_NODES:
            raise SceneError(
                f"{source}: more than {MAX_NODES} values once aliases are expanded "
                f"(the limit; see {FORMAT_REFERENCE})"
            )
        if isinstance(value, (list, tuple, dict)):
            if depth >= MAX_DEPTH:
                raise SceneError(
                    f"{source}: lists and mappings nested more than {MAX_DEPTH} deep "
                    f"(the limit; see {FORMAT_REFERENCE})"
                )
            if id(value) in on_path:
                raise SceneError(f"{source}: a list or mapping contains itself (a recursive alias)")
            on_path.add(id(value))
            stack.append((value, depth, True))
            items = [*value.keys(), *value.values()] if isinstance(value, dict) else value
            stack.extend((item, depth + 1, False) for item in items)
    return data


def read_yaml(file: Path, source: str) -> Any:
    """Parse a YAML data file strictly and within the limits.

    The file must be a regular file of at most :data:`MAX_FILE_BYTES` (checked before it is
    read), UTF-8, and hold at most :data:`MAX_NODES` values once its aliases are expanded
    (:func:`check_size`). Duplicate keys are errors. Only plain YAML is built: the safe
    loader makes no Python objects.

    Parameters
    ----------
    file
        The file to read.
    source
        How error messages name it (the path the user gave).

    Raises
    ------
    SceneError
        An unreadable, oversized or malformed file, with ``source`` and the line. The message
        quotes no line of the file (a mistyped path must not print another file's contents).
    """
    try:
        with open(file, "rb") as fh:
            info = _os_fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise SceneError(f"{source}: not a regular file")
            if info.st_size > MAX_FILE_BYTES:
                raise SceneError(_too_big(source, info.st_size))
            raw = fh.read(MAX_FILE_BYTES + 1)  # sizes of special files can lie
    except OSError as exc:
        raise SceneError(f"{source}: cannot read the file ({exc.strerror or exc})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise SceneError(_too_big(source, len(raw)))
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"{source}: not UTF-8 text (byte {exc.start})") from None
    try:
        data = yaml.load(text, Loader=_StrictLoader)
    except SceneError as exc:
        raise SceneError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        # pyyaml quotes the offending token ('found undefined alias 'x''): left out, so that a
        # mistyped path never prints a piece of another file; the line number remains.
        problem = re.sub(r"'[^']*'|\"[^\"]*\"", "'...'", str(problem))
        raise SceneError(f"{source}: {where}malformed YAML ({printable(problem)[:120]})") from None
    except RecursionError:
        raise SceneError(f"{source}: the YAML nests too deeply") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise SceneError(f"{source}: a value cannot be read ({str(exc)[:120]})") from None
    return check_size(data, source)


def _too_big(source: str, size: int) -> str:
    return (
        f"{source}: {size} bytes, more than the limit of {MAX_FILE_BYTES} bytes "
        f"(see {FORMAT_REFERENCE})"
    )


def _os_fstat(fd: int) -> Any:
    import os

    return os.fstat(fd)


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


def _is_bare_name(text: str) -> bool:
    """A file's name alone, without a folder (``cornell_lab``, ``lab``, ``office.yaml``)."""
    return bool(text) and "/" not in text and "\\" not in text and text not in (".", "..")


def resolve_data_file(path: str | Path, kind: str = "scenes") -> Path:
    """Find a scene (or scenario) file: an existing path, or a bare name of a shipped one.

    A path with a folder (``scenes/cornell_lab.yaml``, ``/home/me/office.yaml``) must exist:
    it is never replaced by a shipped file of the same name. A bare name, without a folder,
    is a file in the current folder if there is one, else a shipped file (``cornell_lab``,
    ``cornell_lab.yaml``, or ``lab`` for ``cornell_lab``). A file must end in ``.yaml`` or
    ``.yml``.

    Raises
    ------
    SceneError
        No such file, a folder, another ending, or an unknown shipped name; the message lists
        the shipped names.

    Examples
    --------
    >>> resolve_data_file("cornell_lab").name
    'cornell_lab.yaml'
    >>> resolve_data_file("/nonexistent/office.yaml")
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: /nonexistent/office.yaml: no such scene file \
(shipped scenes, by bare name: cornell_lab, office, seminar, warehouse)
    """
    text = str(path)
    shown = printable(text[:300])
    p = Path(path)
    known = ", ".join(available_data_files(kind)) or "none"
    what = kind[:-1]
    if p.exists() or not _is_bare_name(text):
        if p.is_dir():
            raise SceneError(f"{shown}: is a folder, not a {what} file")
        if not p.exists():
            raise SceneError(
                f"{shown}: no such {what} file (shipped {kind}, by bare name: {known})"
            )
        if p.suffix.lower() not in SUFFIXES:
            raise SceneError(
                f"{shown}: a {what} file must end in {' or '.join(SUFFIXES)} "
                f"(see {FORMAT_REFERENCE})"
            )
        return p
    folder = _packaged(kind)
    stem = text[: -len(p.suffix)] if p.suffix.lower() in SUFFIXES else text
    if folder is not None and stem == p.stem:
        for candidate in (folder / f"{stem}.yaml", folder / f"cornell_{stem}.yaml"):
            if candidate.is_file():
                return candidate
    raise SceneError(
        f"{shown}: no such {what} file here, nor a shipped {what} of that name "
        f"(shipped {kind}: {known})"
    )

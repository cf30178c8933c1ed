"""What the commands write: the allowed endings, the checks before the work, and the writing.

Every command that takes ``-o FILE`` checks the ending and the folder with
:func:`check_output` before it computes anything (a typo costs nothing), and writes through
:mod:`visplan.atomic` (a temporary file, then a rename), so a failed write leaves what was there
and is reported as a message that names the file and the reason, never a traceback.

Kept free of numpy and shapely at import time: the parser of every command imports this module.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from visplan.atomic import FIGURE_SUFFIXES, OutputError, write_text
from visplan.errors import SceneError

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

__all__ = [
    "DATA",
    "OUTPUTS",
    "PICTURES",
    "attempt",
    "check_output",
    "feature",
    "finish",
    "n_vertices",
    "write_json",
]

#: Picture endings (matplotlib's Agg back end).
PICTURES: tuple[str, ...] = FIGURE_SUFFIXES
#: Data endings: GeoJSON of the regions, or a JSON summary.
DATA: tuple[str, ...] = (".geojson", ".json")
#: Everything the region-like commands write.
OUTPUTS: tuple[str, ...] = (*PICTURES, *DATA)


def check_output(path: str | Path, allowed: tuple[str, ...] = OUTPUTS) -> Path:
    """Check an output path before any work: a known ending and an existing folder.

    Parameters
    ----------
    path
        The ``-o`` argument.
    allowed
        The endings this command writes (lower case, with the dot).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    SceneError
        An ending not in ``allowed`` (the message lists them); this is bad input, like any
        other malformed argument.
    OutputError
        The folder does not exist, or ``path`` is a folder.

    Examples
    --------
    >>> check_output("map.png").name
    'map.png'
    >>> check_output("noext")
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: cannot write noext: unknown output type (no ending) \
(allowed endings: .png, .svg, .pdf, .geojson, .json)
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in allowed:
        shown = repr(suffix) if suffix else "(no ending)"
        raise SceneError(
            f"cannot write {target}: unknown output type {shown} "
            f"(allowed endings: {', '.join(allowed)})"
        )
    if target.is_dir():
        raise OutputError(f"cannot write {target}: it is a folder")
    folder = target.parent
    if not folder.is_dir():
        raise OutputError(f"cannot write {target}: the folder {folder} does not exist")
    return target


def attempt(output: str | Path, write: Callable[[], object]) -> OutputError | None:
    """Run ``write``; return its failure instead of raising it.

    A command writes its file *before* printing its result (a reader that goes away, as in
    ``visplan plan ... | head``, must not cost the file) and raises a failed write only after
    printing (the computed result is never lost): see :func:`finish`.
    """
    try:
        write()
    except OutputError as exc:
        return exc
    except OSError as exc:
        return OutputError(f"cannot write {output}: {exc.strerror or exc}")
    return None


def finish(output: str | Path | None, failure: OutputError | None) -> None:
    """After the result is printed: raise the write's failure, or say where the file went."""
    from visplan.text import printable

    if failure is not None:
        raise failure
    if output is not None:
        print(printable(f"  -> {output}"))


def write_json(path: str | Path, doc: Any) -> Path:
    """Write ``doc`` as indented JSON, atomically (:func:`visplan.atomic.write_text`)."""
    return write_text(path, json.dumps(doc, indent=1) + "\n")


def feature(name: str, geom: BaseGeometry, **props: Any) -> dict[str, Any]:
    """A GeoJSON feature of a region [m] with its name and area [m^2] as properties."""
    from shapely.geometry import mapping

    return {
        "type": "Feature",
        "properties": {"name": name, "area_m2": float(geom.area), **props},
        "geometry": mapping(geom) if not geom.is_empty else None,
    }


def n_vertices(geom: BaseGeometry) -> int:
    """Distinct vertices of a polygonal region (closing points not counted)."""
    from visplan.geometry import polygons_of

    return sum(
        len(ring.coords) - 1 for p in polygons_of(geom) for ring in (p.exterior, *p.interiors)
    )

"""Command-line values: numbers with a documented range, poses and polygons.

The units rule of the command line: lengths in metres, times in seconds, **angles in degrees**
(people type and read degrees); files (scene, scenario, ``report.json``, the JSON outputs) and
the Python API use radians.

A number outside its range is refused by the parser itself, with the subcommand's usage, the
range and the reason; the ranges bound the work a command can be asked to do (a spacing of
1e-7 m would never finish). The Python API has its own, wider limits.

Kept free of numpy and shapely at import time: every command's parser imports this module.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from visplan.errors import SceneError

if TYPE_CHECKING:
    from shapely.geometry import Polygon

__all__ = ["number", "parse_polygon", "parse_pose"]


def number(
    low: float,
    high: float,
    unit: str,
    *,
    low_open: bool = False,
    integer: bool = False,
) -> Callable[[str], float]:
    """An argparse ``type`` accepting a finite number in ``[low, high]`` (or ``(low, high]``).

    Parameters
    ----------
    low, high
        The range, in ``unit``.
    unit
        How the message names the unit (``"m"``, ``"s"``, ``"deg"``).
    low_open
        Exclude ``low`` itself.
    integer
        Accept whole numbers only (written in ASCII digits).

    Examples
    --------
    >>> spacing = number(0.01, 10.0, "m")
    >>> spacing("0.5")
    0.5
    >>> spacing("1e-7")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a number in [0.01, 10] m, got '1e-7'
    """
    opening = "(" if low_open else "["
    lo, hi = (f"{int(low)}", f"{int(high)}") if integer else (f"{low:g}", f"{high:g}")
    span = f"{opening}{lo}, {hi}] {unit}".rstrip()

    def parse(text: str) -> float:
        word = "an integer" if integer else "a number"
        problem = argparse.ArgumentTypeError(f"expected {word} in {span}, got {text[:40]!r}")
        if not text.isascii():
            raise problem
        try:
            value = float(int(text)) if integer else float(text)
        except ValueError:
            raise problem from None
        if not math.isfinite(value) or value > high or value < low or (low_open and value == low):
            raise problem
        return int(value) if integer else value

    parse.__name__ = "number"  # argparse names the type in some messages
    return parse


def parse_pose(text: str, option: str = "--start") -> tuple[float, float, float]:
    """``"x,y,theta"`` (metres, metres, **degrees**) as a pose ``(x [m], y [m], theta [rad])``.

    Raises
    ------
    SceneError
        Not three finite ASCII numbers.

    Examples
    --------
    >>> x, y, t = parse_pose("1.8, 4.2, 90")
    >>> (x, y, round(t, 6))
    (1.8, 4.2, 1.570796)
    """
    parts = [p.strip() for p in str(text).split(",")]
    shown = repr(str(text)[:60])
    if len(parts) != 3 or not str(text).isascii():
        raise SceneError(f"{option}: expected x,y,theta (3 numbers: m, m, deg), got {shown}")
    try:
        x, y, t = (float(p) for p in parts)
    except ValueError:
        raise SceneError(
            f"{option}: expected x,y,theta (3 numbers: m, m, deg), got {shown}"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, t)):
        raise SceneError(f"{option}: coordinates must be finite, got {shown}")
    return x, y, math.radians(t)


def parse_polygon(text: str, what: str = "--target-polygon") -> Polygon:
    """A polygon from ``"x,y x,y ..."`` [m]; malformed text raises SceneError naming ``what``.

    At most :data:`visplan.scene.MAX_POLYGON_VERTICES` vertices, checked before parsing.

    Examples
    --------
    >>> parse_polygon("0,0 1,0 1,1").area
    0.5
    """
    from visplan.geometry import as_polygon
    from visplan.scene import MAX_POLYGON_VERTICES

    tokens = text.replace(";", " ").split()
    if len(tokens) > MAX_POLYGON_VERTICES:
        raise SceneError(
            f"{what}: {len(tokens)} vertices, more than the limit of {MAX_POLYGON_VERTICES}"
        )
    vertices = []
    for i, token in enumerate(tokens):
        parts = token.split(",")
        shown = repr(token[:40])
        if len(parts) != 2:
            raise SceneError(f"{what}: vertex {i} {shown} is not of the form x,y")
        try:
            if not token.isascii():
                raise ValueError(token)
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            raise SceneError(f"{what}: vertex {i} {shown} is not a pair of numbers") from None
        vertices.append((x, y))
    return as_polygon(vertices, what)

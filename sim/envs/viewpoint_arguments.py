"""Checking the arguments of :class:`sim.envs.viewpoint.ViewpointEnv` at the edge.

Every argument is checked before anything is built; a bad one raises
:class:`visplan.errors.SceneError` naming the argument, the valid range (with units) and a
short repr of what was given (never the whole repr of a huge value): :func:`_number` for the
numeric arguments, :func:`check_image_size` for the camera's ``image_size`` (at most
:data:`MAX_IMAGE_SIDE` px a side and :data:`MAX_IMAGE_PIXELS` px in all), :func:`_short` and
:func:`_describe` for the messages.
"""

from __future__ import annotations

import math
import reprlib
from typing import Any

import numpy as np

from visplan.errors import SceneError

__all__ = ["MAX_IMAGE_PIXELS", "MAX_IMAGE_SIDE", "check_image_size"]

#: The largest camera image side [px] and pixel count: a larger ``image_size`` is refused
#: before anything is allocated (the observation space alone holds two arrays of that size).
MAX_IMAGE_SIDE = 2048
MAX_IMAGE_PIXELS = 2048 * 1536


def _number(value: Any, what: str, *, low: float, low_open: bool = True) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise SceneError(f"ViewpointEnv: {what} must be a number, got {type(value).__name__}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond float range
        v = math.inf
    bad = not math.isfinite(v) or (v <= low if low_open else v < low)
    if bad:
        sign = ">" if low_open else ">="
        raise SceneError(
            f"ViewpointEnv: {what} = {_short(value)} must be finite and {sign} {low:g}"
        )
    return v


_SHORT = reprlib.Repr()  # bounded reprs (keyword arguments need Python 3.12)
_SHORT.maxstring = _SHORT.maxother = 40
_SHORT.maxlist = _SHORT.maxtuple = 6
_SHORT.maxlevel = 2


def _short(value: Any) -> str:
    """The repr of a rejected value, cut short (never the whole repr of a huge one)."""
    try:
        return _SHORT.repr(value)
    except Exception:  # a repr that fails (an int of more than 4300 digits, a broken object)
        return f"<{type(value).__name__}>"


def _describe(value: Any) -> str:
    """A short description of a rejected value: its type and a cut repr."""
    if isinstance(value, np.ndarray):
        return f"an array of dtype {value.dtype} and shape {value.shape}"
    return f"{type(value).__name__} {_short(value)}"


def check_image_size(image_size: Any) -> tuple[int, int]:
    """``(width, height)`` [px] of a valid ``image_size``; SceneError for anything else."""
    ok = (
        isinstance(image_size, (tuple, list))
        and len(image_size) == 2
        and all(
            isinstance(n, (int, np.integer)) and not isinstance(n, (bool, np.bool_)) and n > 0
            for n in image_size
        )
    )
    if not ok:
        raise SceneError(
            "ViewpointEnv: image_size must be (width, height), two integers > 0 [px], "
            f"got {_describe(image_size)}"
        )
    w, h = int(image_size[0]), int(image_size[1])
    if max(w, h) > MAX_IMAGE_SIDE or w * h > MAX_IMAGE_PIXELS:
        raise SceneError(
            f"ViewpointEnv: image_size {w} x {h} px is too large: at most {MAX_IMAGE_SIDE} px "
            f"a side and {MAX_IMAGE_PIXELS:,} px in all (80 x 60 is the default)"
        )
    return w, h

"""The error root of visplan.

Every problem with user input (a scene file, a polygon handed to a public function, an unknown
region name) is reported as a :class:`SceneError`; its message names the object and the reason.
"""

from __future__ import annotations

__all__ = ["PlanningError", "SceneError", "VisionError", "VisplanError"]


class VisplanError(Exception):
    """Base class of every error visplan raises on purpose."""


class SceneError(VisplanError, ValueError):
    """Invalid geometry or an invalid scene: the message names the file, the entry and the reason.

    Examples
    --------
    >>> import visplan
    >>> visplan.Environment([[0, 0], [1, 0]], [])
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: boundary: a polygon needs at least 3 distinct vertices, got 2
    """


class PlanningError(VisplanError, ValueError):
    """A planning request that is malformed (not one that merely has no solution)."""


class VisionError(VisplanError, ValueError):
    """Invalid input to the vision loop (an image of the wrong dtype or shape, a bad model,
    threshold or box): the message names the argument and the reason."""

"""An Agg canvas whose renderers share the measured sizes of plain text.

A map is laid out twice: once to find the crop (:func:`visplan.drawing.scene.tight_box`) and
once when it is drawn at the cropped size. Matplotlib keeps the width, height and descent of
each string it has measured, but per renderer, and the cropped picture needs a renderer of
its own size: every label, tick and legend entry would be measured again with FreeType. The
size of a string is pure: it depends on the string, its font properties, the dpi and the
``font.*`` and ``text.*`` settings, not on the picture it is drawn in. :class:`TextCanvas`
renders with :class:`_Renderer`, which keeps those sizes in one table for the process (the
second measurement of a string is a look-up, in this figure and the next); mathtext and TeX
strings are measured as before. The pixels are unchanged (tests/test_drawing_canvas.py: the
same PNG bytes as a plain Agg canvas).

Imported lazily by :mod:`visplan.drawing.scene` (matplotlib is never imported by the geometry).
"""

from __future__ import annotations

from typing import Any

from matplotlib import rcParams
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg

__all__ = ["TextCanvas"]

#: Text sizes ``(width, height, descent)`` [px] by (string, font properties, dpi, settings).
_SIZES: dict[tuple[Any, ...], tuple[float, float, float]] = {}
#: Beyond this many strings the table starts again (a long sweep's titles all differ).
_MAX_SIZES = 20_000


#: The settings a string's size may depend on: every ``font.*`` and ``text.*`` entry (the
#: families and their fallbacks, hinting, kerning, TeX). Matplotlib's set of keys is fixed.
_KEYS = tuple(sorted(k for k in rcParams if k.startswith(("font.", "text."))))


def _settings() -> tuple[Any, ...]:
    """The current values of :data:`_KEYS`, hashable."""
    return tuple(tuple(v) if isinstance(v, list) else v for v in map(rcParams.__getitem__, _KEYS))


class _Renderer(RendererAgg):
    """:class:`RendererAgg` with the sizes of plain text looked up in :data:`_SIZES`."""

    def __init__(self, width: int, height: int, dpi: float) -> None:
        super().__init__(width, height, dpi)
        self._settings = _settings()  # the settings cannot change while one picture draws

    def get_text_width_height_descent(self, s: str, prop: Any, ismath: Any) -> Any:
        if ismath is not False:  # mathtext, TeX: measured by matplotlib as before
            return super().get_text_width_height_descent(s, prop, ismath)
        # A copy: FontProperties is mutable and hashed by its current state.
        key = (s, prop.copy(), self.dpi, self._settings)
        size = _SIZES.get(key)
        if size is None:
            if len(_SIZES) >= _MAX_SIZES:
                _SIZES.clear()
            size = _SIZES[key] = super().get_text_width_height_descent(s, prop, ismath)
        return size


class TextCanvas(FigureCanvasAgg):
    """:class:`FigureCanvasAgg` drawing with :class:`_Renderer` (the same pixels)."""

    def get_renderer(self) -> RendererAgg:
        # FigureCanvasAgg.get_renderer with the renderer class swapped: one renderer per
        # picture size and dpi, reused while they stay the same.
        w, h = self.get_width_height(physical=True)
        key = w, h, self.figure.dpi
        if getattr(self, "_lastKey", None) != key:  # private in matplotlib: tolerate its absence
            self.renderer = _Renderer(w, h, self.figure.dpi)
            self._lastKey = key
        return self.renderer

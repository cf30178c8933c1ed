"""The depth levels of a footprint search: the target's model scaled to each depth, on demand.

A :class:`visplan.footprint_search.FootprintSearch` lays its hypotheses out in depth levels;
each level holds the edge model scaled to its depth by the pinhole rule
(:func:`visplan.edge_model.scale_model`), the model's points and ground-contact points in its
box, and the pixels within the matching threshold of a model point (for the reverse test of
the partial Hausdorff match, paper 6.4). A level is built the first time a frame tests it
(:class:`_Levels`); a level built late is the same as one built at once.

Units: image pixels (u, v), depths [m] along the optical axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import overload

import cv2
import numpy as np

from visplan.edge_model import EdgeModel, scale_model
from visplan.target_model import TargetModel

__all__: list[str] = []


@dataclass(frozen=True)
class _Level:
    depth: float
    model: EdgeModel
    py: np.ndarray  # (n,) rows of the model's points in its box
    px: np.ndarray  # (n,) columns
    contact: np.ndarray  # (n,) bool: the ground-contact points
    ry: np.ndarray  # rows of the pixels within threshold of a model point (its box only)
    rx: np.ndarray  # their columns
    top: int  # frame row of the model box's top
    tu0: int  # first frame column of the model box searched
    tu1: int  # one past the last


class _Levels(Sequence[_Level]):
    """The depth levels of a search, each built on first use (``levels[k]``).

    A frame tests every few levels and grows from those that fit
    (:meth:`FootprintSearch.score`), so a watch that ends after a few frames builds a fraction
    of the scaled models; a level built late is the same as one built at once
    (:func:`_build_level` is pure).
    """

    def __init__(
        self,
        target: TargetModel,
        layout: list[tuple[float, int, int, int]],
        disc: np.ndarray,
    ) -> None:
        self._target = target
        self._layout = layout  # (depth [m], top row, first column, one past the last) per level
        self._disc = disc
        self._contact = target.contact_mask()
        self._built: list[_Level | None] = [None] * len(layout)

    def __len__(self) -> int:
        return len(self._layout)

    @overload
    def __getitem__(self, k: int) -> _Level: ...

    @overload
    def __getitem__(self, k: slice) -> list[_Level]: ...

    def __getitem__(self, k: int | slice) -> _Level | list[_Level]:
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        i = range(len(self._layout))[k]  # negative indices; IndexError past the end
        lv = self._built[i]
        if lv is None:
            lv = self._built[i] = _build_level(
                self._target, self._contact, self._disc, *self._layout[i]
            )
        return lv

    @property
    def built(self) -> int:
        """How many levels have been built so far."""
        return sum(lv is not None for lv in self._built)


def _build_level(
    target: TargetModel,
    contact_mask: np.ndarray,
    disc: np.ndarray,
    d: float,
    top: int,
    tu0: int,
    tu1: int,
) -> _Level:
    """One depth level: the model scaled to depth ``d`` [m], its points, its ground-contact
    points, and the pixels within the threshold (``disc``) of a model point in its box."""
    m = scale_model(target.edges, d)
    tmpl = m.mask().astype(np.uint8)
    # Pixels within threshold of a model point (inside the model's box): the reverse test
    # counts the image edges there.
    reach = cv2.dilate(tmpl, disc, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    contact = _scaled_subset(target.edges, contact_mask, m)
    ry, rx = np.nonzero(reach)
    py, px = m.points[:, 1].astype(np.intp), m.points[:, 0].astype(np.intp)
    return _Level(
        depth=d,
        model=m,
        py=py,
        px=px,
        contact=contact[py, px],
        ry=ry.astype(np.intp),
        rx=rx.astype(np.intp),
        top=top,
        tu0=tu0,
        tu1=tu1,
    )


def _disc(radius: float) -> np.ndarray:
    """A binary disc kernel: pixels whose centre is within ``radius`` of the centre pixel's."""
    r = max(0, math.floor(radius + 1e-9))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return ((xx * xx + yy * yy) <= math.floor(radius * radius + 1e-9)).astype(np.uint8)


def _scaled_subset(model: EdgeModel, keep: np.ndarray, scaled: EdgeModel) -> np.ndarray:
    """The mask, in ``scaled``'s box, of the points of ``model`` where ``keep`` is True,
    scaled exactly as :func:`visplan.vision.scale_model` scaled the whole model."""
    sub = EdgeModel(model.points[keep], model.distance, model.size, model.anchor)
    part = scale_model(sub, scaled.distance)
    assert part.size == scaled.size
    return part.mask()

"""Recognizing the target *in the goal*: matches tied to a footprint on the floor (paper 6.4).

The paper's matcher is translation-only, with the model scaled once to the distance the
planner expects (:func:`visplan.vision.locate`). From far away that cannot tell LILY in the
doorway from LILY one metre behind it, nor from an edge pattern that happens to fit a tiny model
(a chair corner). Here the same fractional Hausdorff test is run on hypotheses that the camera
model ties together: *the target standing on the floor at a point q*. Each q fixes where the
model's anchor lands in the image and how large the model is (image size is inversely
proportional to depth, as in the paper), so translation and scale are no longer free.

The hypotheses are laid out as a grid of (depth level ``k``, image column ``c``): at level
``k`` the target's reference point is ``d_k`` ahead of the camera (depth along the optical axis),
which fixes the anchor's row and the model's scale; the column fixes the lateral offset. Levels
are spaced so that no model point moves by more than half a pixel from one level to the next.
Every cell is scored by the partial Hausdorff test (fraction of model points within
``threshold`` of an image edge, and the reverse fraction of edge pixels in the model's box that
the model explains); the cells that pass form the *matching set* M.

**The decision rule** (:func:`decide`). Let A be the set of floor positions of the target's
reference point for which it counts as *in the goal* (its footprint reaches the goal region: the
goal grown by the footprint radius), and let ``m`` be the bound on how far the camera's believed
pose can misplace a floor point (position uncertainty plus range times heading uncertainty).
A connected component C of M is accepted only if

1. C is *bounded*: it touches neither the edge of the hypothesis grid nor a cell outside the
   search zone (so the whole of it was seen), and
2. every cell of C, as a piece of floor, grown by ``m``, lies inside A.

Why nothing that is not the target in the goal can pass: if the target stands at ``q*`` and its
model fits it there (the model is a picture of it, taken the same way), the cell of ``q*`` is in M,
so ``q*`` lies in the floor area of its component, up to ``m``. Accepting that component therefore
means ``q*`` is in A. The target in the corridor, one metre behind the doorway, has a component
around the corridor position (or one that reaches it): rejected by rule 2, however alike the two
views look, because the scale *and* the ground-contact row must agree with one floor point. A
decoy of the target's shape and colours outside the goal is rejected the same way. Something of
another shape (a person, whose outline is a tall column with no disc and no base edge at the
target's heights; a chair corner) must fit a fraction of the model's points at the scale its
floor point dictates, and leave few unexplained edges in the model's box (the reverse test); the
viewpoint planner (:mod:`visplan.sensing`) keeps the model large enough (many points, a range
resolution finer than the goal's margin) that such coincidences are rare, and a detection must
persist over consecutive frames (:class:`Recognizer`). What the rule cannot do: tell the target
from an exact copy of it standing in the goal.

Frames and units: world (x, y, z) [m], image pixels (u, v) as in :mod:`visplan.camera`, depths
[m] along the optical axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import shapely

from visplan.errors import VisionError
from visplan.footprint_search import FootprintSearch, Scores
from visplan.geometry import Region
from visplan.target_model import TargetModel

__all__ = [
    "FootprintSearch",
    "Recognizer",
    "Sighting",
    "TargetModel",
    "accept_zone",
    "decide",
]

Pose = tuple[float, float, float]


def accept_zone(goal: Region, footprint_radius: float, pose_error: float) -> Region:
    """The floor positions of the target's reference point that may be accepted: those whose
    footprint disc reaches the goal (the goal grown by ``footprint_radius``), shrunk by the
    bound ``pose_error`` [m] on how far the camera's believed pose misplaces a floor point.
    Polygonal arcs are taken from inside, so the zone is never too large."""
    from visplan.uncertainty import shrink

    grown = goal.buffer(float(footprint_radius), quad_segs=16)
    # A buffer's chords lie inside the true rounded region: it is already conservative.
    return shrink(grown, float(pose_error)) if pose_error > 0 else grown


@dataclass
class Sighting:
    """One connected component of the matching set, and the verdict on it.

    Attributes
    ----------
    accepted : bool
        Whether the decision rule accepts it as the target in the goal.
    reason : str
        Why not (empty when accepted).
    position : (x, y)
        Floor position [m] of the best cell (most points within threshold, then most
        ground-contact points, then best reverse fraction), from the believed pose.
    depth : float
        Its depth [m]; the model's scale there is ``model.distance / depth``.
    pixel : (u, v)
        Where its anchor lands in the frame [px].
    fraction, contact, reverse : float
        Its forward fraction over all model points, over the ground-contact points, and its
        reverse fraction.
    cells : int
        Number of matching cells.
    components : int
        Connected components of the matching set judged together as this one sighting (those
        whose model boxes cover mostly the same pixels).
    depth_range : (float, float)
        Nearest and farthest depth in the component [m].
    extent : float
        Largest distance [m] of the component's floor area (its cells and their neighbours)
        from ``position``.
    box : (x0, y0, x1, y1)
        The best cell's model box in the frame [px].
    scale : float
        The model's scale at the best cell.
    """

    accepted: bool
    reason: str
    position: tuple[float, float]
    depth: float
    pixel: tuple[float, float]
    fraction: float
    contact: float
    reverse: float
    cells: int
    components: int
    depth_range: tuple[float, float]
    extent: float
    box: tuple[int, int, int, int]
    scale: float


def decide(search: FootprintSearch, scores: Scores, accept: Region) -> list[Sighting]:
    """Apply the decision rule (module docstring) to one frame's scores.

    Parameters
    ----------
    search : FootprintSearch
    scores : Scores
        From :meth:`FootprintSearch.score`.
    accept : Polygon or MultiPolygon
        The floor positions that count as the target in the goal, already shrunk by the pose
        error (:func:`accept_zone`).

    Returns
    -------
    list of Sighting
        Every component of the matching set, accepted ones first, then best first.
    """
    m = search.matching(scores)
    if not m.any():
        return []
    n, labels = cv2.connectedComponents(m.astype(np.uint8), connectivity=8)
    frac = scores.fraction
    cont = scores.contact
    rev = np.nan_to_num(scores.reverse, nan=0.0)
    spread = np.nan_to_num(scores.distance, nan=np.inf)
    # Each component's best cell and the model box it puts in the frame.
    best_cells = []
    boxes = []
    for lab in range(1, n):
        ks, cs = np.nonzero(labels == lab)
        i = np.lexsort((-rev[ks, cs], spread[ks, cs], -cont[ks, cs], -frac[ks, cs]))[0]
        best_cells.append((int(ks[i]), int(cs[i])))
        boxes.append(search.box(int(ks[i]), int(cs[i])))
    # Components whose boxes cover mostly the same pixels explain the same edges: they are one
    # object seen at several floor points (a target's outline also fits, a little worse, a
    # step nearer or farther, where its base edge lands on another horizontal edge). They are
    # judged together, so such a side lobe can never stand in for a target outside the goal.
    group = list(range(n - 1))

    def root(i: int) -> int:
        while group[i] != i:
            group[i] = group[group[i]]
            i = group[i]
        return i

    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            if _overlap(boxes[i], boxes[j]) >= 0.5:
                group[root(i)] = root(j)
    members: dict[int, list[int]] = {}
    for i in range(len(boxes)):
        members.setdefault(root(i), []).append(i)

    valid = search.evaluated(scores)
    shapely.prepare(accept)
    ring = np.ones((3, 3), np.uint8)
    out: list[Sighting] = []
    for parts in members.values():
        own = np.isin(labels, [p + 1 for p in parts])
        ks, cs = np.nonzero(own)
        bk, bc = max(
            (best_cells[p] for p in parts),
            key=lambda kc: (frac[kc], cont[kc], -spread[kc], rev[kc]),
        )
        # The target's own cell may be the neighbour of a matching one (levels and columns are
        # sampled): the floor area of a component is that of its cells and their neighbours,
        # and all of those must have been looked at.
        grown = cv2.dilate(own.astype(np.uint8), ring, borderType=cv2.BORDER_CONSTANT) != 0
        at_edge = ks.min() == 0 or ks.max() == len(search.levels) - 1
        at_edge = at_edge or cs.min() == 0 or cs.max() == search.width - 1
        nk, nc = np.nonzero(grown)
        corners = search.cell_corners[nk, nc].reshape(-1, 2)
        pos = search.cell_floor[bk, bc]
        extent = float(np.max(np.hypot(corners[:, 0] - pos[0], corners[:, 1] - pos[1])))
        reason = ""
        if at_edge or not valid[nk, nc].all():
            reason = "the hypotheses that fit run to the edge of the search zone or the frame"
        else:
            inside = shapely.covers(accept, shapely.points(corners))
            if not inside.all():
                worst = float(shapely.distance(accept, shapely.points(corners[~inside])).max())
                reason = (
                    "the floor positions that fit reach outside the goal "
                    f"(up to {worst:.2f} m beyond the accept zone)"
                )
        d = float(search.depths[bk])
        x0, y0, x1, y1 = search.box(bk, bc)
        anchor = search.levels[bk].model.anchor
        out.append(
            Sighting(
                accepted=not reason,
                reason=reason,
                position=(float(pos[0]), float(pos[1])),
                depth=d,
                pixel=(x0 + anchor[0], y0 + anchor[1]),
                fraction=float(frac[bk, bc]),
                contact=float(cont[bk, bc]),
                reverse=float(rev[bk, bc]),
                cells=len(ks),
                components=len(parts),
                depth_range=(float(search.depths[ks.min()]), float(search.depths[ks.max()])),
                extent=extent,
                box=(x0, y0, x1, y1),
                scale=search.target.edges.distance / d,
            )
        )
    out.sort(key=lambda s: (not s.accepted, -s.fraction, -s.contact, -s.reverse))
    return out


def _overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    """Area of the intersection of two boxes over the area of the smaller one."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if w <= 0 or h <= 0:
        return 0.0
    small = min((a[2] - a[0]) * (a[3] - a[1]), (b[2] - b[0]) * (b[3] - b[1]))
    return w * h / small


class Recognizer:
    """The vision loop's verdict over frames: a sighting accepted by :func:`decide` in
    ``confirm`` consecutive frames, each within ``jitter`` [m] of the previous one.

    Parameters
    ----------
    search : FootprintSearch
    accept : Region
        :func:`accept_zone` of the goal.
    confirm : int
        Consecutive frames with an accepted sighting that make a detection (>= 1).
    jitter : float
        How far [m] the accepted position may move from one frame to the next and still be
        the same sighting (the target may still be driving in).
    """

    def __init__(
        self,
        search: FootprintSearch,
        accept: Region,
        *,
        confirm: int = 2,
        jitter: float = 0.3,
    ) -> None:
        if confirm < 1:
            raise VisionError(f"Recognizer: confirm must be >= 1, got {confirm}")
        self.search = search
        self.accept = accept
        self.confirm = int(confirm)
        self.jitter = float(jitter)
        self.streak: list[Sighting] = []
        self.last: list[Sighting] = []

    def update(self, frame: np.ndarray) -> Sighting | None:
        """Score one frame; the confirmed sighting once there is one, else None."""
        edges = self.search.edges(frame)
        scores = self.search.score(edges, frame.shape[:2])
        sightings = decide(self.search, scores, self.accept)
        self.last = sightings
        best = next((s for s in sightings if s.accepted), None)
        if best is None:
            self.streak = []
            return None
        if self.streak and math.dist(self.streak[-1].position, best.position) > self.jitter:
            self.streak = []
        self.streak.append(best)
        return best if len(self.streak) >= self.confirm else None

"""The static world as bodies: floor, walls, corridors and furniture (paper section 6: the lab).

:class:`sim.world.World` builds, from a scene alone:

- a plain grey floor (no checker texture: it floods Canny edge images); cameras paint it into
  their images rather than have the renderer draw it (pixel-identical and faster, see
  :class:`sim.sensors.FloorPaint`): :func:`measure_floor` renders a few pixels of it once;
- the walls (:mod:`sim.walls`): one rectangle ``wall_thickness`` deep outside each boundary
  edge, extruded to ``scene.wall_height`` and split at every door (``scene.doors``);
- a corridor beyond every door, ``corridor_length`` long and as wide as the door, walled on
  both sides and closed at its far end, so that a robot can wait outside;
- every obstacle (``scene.obstacles``, unmerged) extruded to its height and coloured by kind
  (:data:`visplan.drawing.scene.KIND_COLOURS`); non-convex footprints are split into convex
  pieces (:func:`sim.obstacle_pieces.convex_pieces`: rectangles for rectilinear footprints
  such as an L-shaped desk, otherwise constrained Delaunay triangles merged while convex), one
  static body each, named ``"<obstacle>"`` or ``"<obstacle>#<i>"``. Rectangles become boxes,
  other pieces convex meshes (PyBullet keeps some memory of every mesh after its client is
  gone; boxes none).

:func:`static_pieces` lists those bodies as ``(name, pieces, height, rgba)``;
:func:`build_static` adds the floor and them to a :class:`sim.bullet.BulletClient`. World frame,
metres; colours ``(r, g, b, a)`` in [0, 1].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from shapely.geometry import Polygon

from sim.bodies import Shape
from sim.obstacle_pieces import _as_box, convex_pieces
from sim.sensors import Camera, CameraSpec, FloorPaint
from visplan.drawing.scene import KIND_COLOURS
from visplan.scene import Scene

if TYPE_CHECKING:
    from sim.bullet import BulletClient

__all__ = ["FLOOR_RGBA", "build_static", "measure_floor", "static_pieces"]

FLOOR_RGBA = (0.78, 0.78, 0.76, 1.0)

#: One static body: its name, its convex pieces [m], its height [m] and its colour.
Piece = tuple[str, list[Polygon], float, tuple[float, ...]]


def static_pieces(scene: Scene, wall_rects: list[Polygon]) -> list[Piece]:
    """The walls (``wall_rects``, :func:`sim.walls.wall_rectangles`) and every obstacle."""
    out: list[Piece] = []
    out.append(
        (
            "wall",
            wall_rects,
            scene.wall_height,
            (*KIND_COLOURS["wall"], 1.0),
        )
    )
    for ob in scene.obstacles:
        rgba = (*KIND_COLOURS.get(ob.kind, KIND_COLOURS["other"]), 1.0)
        out.append((ob.name, convex_pieces(ob.polygon), ob.height, rgba))
    return out


def build_static(
    b: BulletClient,
    scene: Scene,
    pieces: list[Piece],
    floor_bounds: tuple[float, float, float, float],
    render: Callable[..., Any],
    paint_floor: bool,
) -> FloorPaint | None:
    """Add the floor and the static bodies to ``b``; the floor's paint if ``paint_floor``.

    Parameters
    ----------
    b : BulletClient
        The client, empty or just reset.
    scene : visplan.Scene
        The map (its free space is where the floor is measured).
    pieces : list of (name, pieces, height, rgba)
        :func:`static_pieces`.
    floor_bounds : (xmin, ymin, xmax, ymax)
        The floor [m].
    render : callable
        The world's renderer (its light), for :func:`measure_floor`.
    paint_floor : bool
        Measure the floor's colour and make it invisible to the renderer (cameras paint it).

    Returns
    -------
    FloorPaint or None
        None unless ``paint_floor``.
    """
    # Boxes wherever a piece is a rectangle: PyBullet keeps memory of every mesh shape
    # after the client is gone (about 0.4 MB a lab built from meshes; boxes: none).
    x0, y0, x1, y1 = floor_bounds
    b.add_compound(
        "floor",
        [Shape("box", ((x1 - x0) / 2, (y1 - y0) / 2, 0.05), rgba=FLOOR_RGBA)],
        position=((x0 + x1) / 2, (y0 + y1) / 2, -0.05),
        lateral_friction=1.0,
    )
    for name, parts, height, rgba in pieces:
        for i, piece in enumerate(parts):
            label = name if len(parts) == 1 else f"{name}#{i}"
            as_box = _as_box(piece)
            if as_box is not None:
                cx, cy, hl, hw, yaw = as_box
                b.add_compound(
                    label,
                    [Shape("box", (hl, hw, height / 2), rgba=rgba)],  # type: ignore[arg-type]
                    position=(cx, cy, height / 2),
                    yaw=yaw,
                    lateral_friction=0.5,
                )
                continue
            coords = [(float(x), float(y)) for x, y in list(piece.exterior.coords)[:-1]]
            b.add_static_prism(label, coords, 0.0, height, rgba)  # type: ignore[arg-type]
    if not paint_floor:
        return None
    paint = measure_floor(scene, floor_bounds, render)
    b.set_colour("floor", (*FLOOR_RGBA[:3], 0.0))  # alpha 0: the renderer skips it
    return paint


def measure_floor(
    scene: Scene, floor_bounds: tuple[float, float, float, float], render: Callable[..., Any]
) -> FloorPaint:
    """Render a few pixels of the lit floor, looking straight down at free space."""
    p = scene.environment.free_space.representative_point()
    spec = CameraSpec(4, 4, math.radians(2.0), forward=0.0, mount_height=0.3, pitch=math.pi / 2)
    probe = Camera(spec, lambda: ((p.x, p.y, 0.0), (0.0, 0.0, 0.0, 1.0)), 0.0, render)
    image = probe.capture()
    rgb = np.median(image.reshape(-1, 3), axis=0).astype(int)
    return FloorPaint((int(rgb[0]), int(rgb[1]), int(rgb[2])), floor_bounds, 0.0)

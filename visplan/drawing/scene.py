"""Drawing a scene: boundary, furniture by kind, doors, named regions and poses, a scale bar.

Matplotlib is imported lazily and always with the Agg backend, so drawing works without a screen
and the geometry modules never import plotting.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from visplan.geometry import polygons_of

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from visplan.scene import Scene

__all__ = [
    "KIND_COLOURS",
    "MAX_LABEL",
    "MAX_TITLE",
    "draw_polygon",
    "draw_pose",
    "draw_scene",
    "frame",
    "new_figure",
    "outline",
    "save_figure",
    "side_legend",
    "text_label",
    "tight_box",
    "title",
]

#: Fill colours of furniture by kind (also used by the simulator, as RGB in [0, 1]).
KIND_COLOURS: dict[str, tuple[float, float, float]] = {
    "desk": (0.55, 0.40, 0.26),
    "table": (0.65, 0.50, 0.33),
    "chair": (0.25, 0.35, 0.55),
    "couch": (0.55, 0.22, 0.25),
    "bookshelf": (0.40, 0.28, 0.18),
    "cabinet": (0.45, 0.47, 0.50),
    "shelf": (0.50, 0.45, 0.30),
    "pallet": (0.70, 0.58, 0.35),
    "column": (0.55, 0.55, 0.55),
    "wall": (0.35, 0.35, 0.35),
    "machine": (0.30, 0.30, 0.33),
    "other": (0.45, 0.45, 0.45),
}

_REGION_COLOURS = ("#d62728", "#9467bd", "#ff7f0e", "#17becf", "#bcbd22")

#: Longest name drawn on a map and longest title [characters]; longer ones are cut with an
#: ellipsis (matplotlib lays text out glyph by glyph: a 100k-character name took 40 s).
MAX_LABEL = 40
MAX_TITLE = 160


def _cut(text: str, limit: int) -> str:
    from visplan.text import printable

    text = printable(text if len(text) <= 4 * limit else text[: 4 * limit])
    return text if len(text) <= limit else text[: limit - 1] + "\u2026"


def text_label(name: str) -> str:
    """A name as drawn on a map: control characters escaped, at most :data:`MAX_LABEL` long."""
    return _cut(name, MAX_LABEL)


def title(text: str) -> str:
    """A title as drawn: control characters escaped, at most :data:`MAX_TITLE` characters.

    Examples
    --------
    >>> len(title("x" * 10_000)) == MAX_TITLE
    True
    """
    return _cut(text, MAX_TITLE)


def _halo() -> list[Any]:
    """A thin white outline around dark text: legible on furniture and on the floor alike."""
    from matplotlib import patheffects

    return [patheffects.withStroke(linewidth=2.2, foreground="white")]


def _span(ax: Axes) -> float:
    """The size of what is drawn so far [m] (the boundary is drawn first)."""
    lim = ax.dataLim
    span = max(lim.width, lim.height)
    return float(span) if math.isfinite(span) and span > 0 else 1.0


def new_figure(
    scene_bounds: tuple[float, float, float, float], width_in: float = 9.0
) -> tuple[Figure, Axes]:
    """A figure sized to the scene's aspect ratio, drawn with the Agg backend.

    The figure is made without pyplot (no global figure manager to import, register and close):
    a plain :class:`matplotlib.figure.Figure` on an Agg canvas, freed with its last reference;
    the canvas (:class:`visplan.drawing.canvas.TextCanvas`) measures each string once for the
    layout pass and the drawing.
    """
    from matplotlib.figure import Figure

    from visplan.drawing.canvas import TextCanvas

    x0, y0, x1, y1 = scene_bounds
    # Sizes relative to the scene, so a room of 1e-6 m or of 100 km draws like one of 10 m;
    # the height is capped for rooms much taller than wide.
    aspect = (y1 - y0) / (x1 - x0) if x1 > x0 else 1.0
    height = min(max(3.0, width_in * aspect * 0.95 + 0.8), 4.0 * width_in)
    fig = Figure(figsize=(width_in, height))
    TextCanvas(fig)
    ax = fig.add_subplot()
    return fig, ax


def save_figure(fig: Figure, path: str | Path, dpi: float = 110) -> None:
    """Save and close a figure (PNG, SVG or PDF by the file's ending), atomically, cropped to
    what is drawn (matplotlib's ``bbox_inches="tight"``).

    Raises
    ------
    visplan.atomic.OutputError
        An unknown ending (the message lists the allowed ones) or a file that cannot be
        written; what was at ``path`` is left as it was.
    """
    from visplan import atomic

    # For a PNG the crop is found first with one layout pass at the output's dpi (the text
    # laid out then is reused by the drawing): the same box, so the same bytes, that
    # bbox_inches="tight" gives by drawing the whole figure twice. Vector formats measure
    # text with their own renderer, so matplotlib finds their box itself.
    box: Any = tight_box(fig, dpi) if Path(path).suffix.lower() == ".png" else "tight"
    atomic.save_figure(fig, path, dpi=dpi, bbox_inches=box)


def tight_box(fig: Figure, dpi: float) -> Any:
    """The box [in] that ``savefig(..., dpi=dpi, bbox_inches="tight")`` crops a raster
    figure to: the tight box of its artists laid out at ``dpi``, padded by
    ``rcParams["savefig.pad_inches"]``."""
    import matplotlib

    dpi0 = fig.dpi
    fig.dpi = dpi
    try:
        box = fig.get_tightbbox(fig.canvas.get_renderer())  # type: ignore[attr-defined]
    finally:
        fig.dpi = dpi0
    return box.padded(matplotlib.rcParams["savefig.pad_inches"])


def side_legend(ax: Axes, handles: list[Any] | None = None) -> None:
    """The legend outside the map on the right: the furniture kinds drawn, then ``handles``."""
    drawn, _ = ax.get_legend_handles_labels()
    ax.legend(
        handles=[*drawn, *(handles or [])],
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=7,
        frameon=False,
    )


def draw_polygon(ax: Axes, geom: BaseGeometry, **style: Any) -> None:
    """Fill a polygon or multipolygon (holes drawn as holes) on ``ax``."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    for i, poly in enumerate(polygons_of(geom)):
        verts: list[tuple[float, float]] = []
        codes: list[Any] = []
        for ring in (poly.exterior, *poly.interiors):
            coords = list(ring.coords)
            verts.extend(coords)
            codes.extend([Path.MOVETO] + [Path.LINETO] * (len(coords) - 2) + [Path.CLOSEPOLY])
        part = style if i == 0 else {k: v for k, v in style.items() if k != "label"}
        ax.add_patch(PathPatch(Path(verts, codes), **part))  # one legend entry for all parts


def _scale_bar(ax: Axes, bounds: tuple[float, float, float, float]) -> None:
    x0, y0, x1, y1 = bounds
    span = x1 - x0
    if not span > 0:
        return
    length = 10 ** math.floor(math.log10(span / 4.0))
    for m in (5, 2):
        if length * m <= span / 4.0:
            length *= m
            break
    bx, by = x0 + 0.03 * span, y0 - 0.06 * (y1 - y0)
    ax.plot([bx, bx + length], [by, by], color="black", linewidth=3, solid_capstyle="butt")
    ax.text(
        bx + length / 2,
        by + 0.015 * (y1 - y0),
        f"{length:g} m",
        ha="center",
        va="bottom",
        fontsize=8,
    )


def draw_scene(
    ax: Axes, scene: Scene, *, labels: bool = True, poses: bool = True, regions: bool = True
) -> None:
    """Draw ``scene`` on ``ax``: walls, doors, furniture coloured by kind, regions and poses."""
    env = scene.environment
    draw_polygon(ax, env.boundary, facecolor="#f7f7f2", edgecolor="black", linewidth=2.0, zorder=0)
    for door in scene.doors:
        ax.plot(
            [door.a[0], door.b[0]], [door.a[1], door.b[1]], color="#f7f7f2", linewidth=4, zorder=1
        )
        ax.plot(
            [door.a[0], door.b[0]],
            [door.a[1], door.b[1]],
            color="#2ca02c",
            linewidth=1.5,
            linestyle="--",
            zorder=1,
        )
    seen_kinds: set[str] = set()
    for ob in scene.obstacles:
        colour = KIND_COLOURS.get(ob.kind, KIND_COLOURS["other"])
        draw_polygon(
            ax,
            ob.polygon,
            facecolor=colour,
            edgecolor="black",
            linewidth=0.6,
            zorder=3,
            label=ob.kind if ob.kind not in seen_kinds else None,
        )
        seen_kinds.add(ob.kind)
        if labels and ob.polygon.area > 0.02 * env.boundary.area / max(len(scene.obstacles), 1):
            # Dark text with a white halo: a name wider than its piece of furniture stays
            # legible where it runs onto the floor (white text there was lost: "abinet-north").
            c = ob.polygon.representative_point()
            ax.text(
                c.x,
                c.y,
                text_label(ob.name),
                fontsize=5.5,
                ha="center",
                va="center",
                color="black",
                zorder=4,
                path_effects=_halo(),
                clip_on=True,
            )
    if regions:
        for i, (name, region) in enumerate(scene.regions.items()):
            rcolour = _REGION_COLOURS[i % len(_REGION_COLOURS)]
            draw_polygon(
                ax,
                region,
                facecolor=rcolour,
                alpha=0.35,
                edgecolor=rcolour,
                linewidth=1.2,
                zorder=5,
            )
            c = region.centroid
            if labels:
                ax.text(
                    c.x,
                    c.y,
                    text_label(name),
                    fontsize=7,
                    ha="center",
                    va="center",
                    color=rcolour,
                    zorder=6,
                    fontweight="bold",
                    clip_on=True,
                )
    if poses:
        for pose_name, pose in scene.poses.items():
            draw_pose(ax, pose, colour="#1f77b4", label=pose_name if labels else None)
    frame(ax, env.bounds)


def draw_pose(
    ax: Axes,
    pose: tuple[float, float, float],
    *,
    colour: str = "#1f77b4",
    label: str | None = None,
    size: float = 0.35,
    zorder: int = 8,
) -> None:
    """A pose as a dot with a heading arrow of ``size`` [m] (at most 8 % of the map's size)."""
    x, y, t = pose
    size = min(size, 0.08 * _span(ax))
    ax.plot([x], [y], "o", color=colour, markersize=5, zorder=zorder)
    ax.annotate(
        "",
        xy=(x + size * math.cos(t), y + size * math.sin(t)),
        xytext=(x, y),
        arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5},
        zorder=zorder,
        annotation_clip=True,
    )
    if label:
        ax.text(
            x + 0.35 * size,
            y - 0.7 * size,
            text_label(label),
            fontsize=7,
            color=colour,
            zorder=zorder,
            clip_on=True,
        )


def frame(ax: Axes, bounds: tuple[float, float, float, float]) -> None:
    """Equal axes in metres around ``bounds`` with a scale bar."""
    x0, y0, x1, y1 = bounds
    pad = 0.04 * max(x1 - x0, y1 - y0)
    if not pad > 0:  # pragma: no cover - an Environment has positive area
        pad = 1.0
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - 2.2 * pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    _scale_bar(ax, bounds)


def outline(ax: Axes, geom: BaseGeometry | Polygon, **style: Any) -> None:
    """Draw the boundary lines of a polygonal geometry."""
    for poly in polygons_of(geom):
        for ring in (poly.exterior, *poly.interiors):
            xs, ys = ring.xy
            ax.plot(xs, ys, **style)

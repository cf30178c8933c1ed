"""``visplan show SCENE``: draw a scene file."""

from __future__ import annotations

import argparse
from typing import Any

from visplan.commands.outputs import PICTURES

__all__ = ["register", "run"]


def register(sub: Any) -> None:
    """Add the ``show`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "show",
        help="draw a scene: furniture by kind, named regions and poses, in metres",
        description=(
            "Draw a scene file (a path, or the name of a shipped scene such as cornell_lab) "
            "with its obstacles coloured by kind, doors, named regions and poses, a scale bar "
            "and axes in metres. Needs no screen. The file format: docs/scene-format.md."
        ),
    )
    p.add_argument("scene", help="scene file (scenes/cornell_lab.yaml) or shipped scene name")
    p.add_argument(
        "-o",
        "--output",
        default="map.png",
        metavar="FILE",
        help=f"picture to write ({', '.join(PICTURES)}; default: map.png)",
    )
    p.add_argument("--no-labels", action="store_true", help="leave out the names")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the scene, draw it, write the picture and print a one-line summary."""
    from visplan.commands.outputs import check_output
    from visplan.drawing.scene import draw_scene, new_figure, save_figure, side_legend, title
    from visplan.scene import load_scene
    from visplan.text import printable

    check_output(args.output, PICTURES)
    scene = load_scene(args.scene)
    env = scene.environment
    fig, ax = new_figure(env.bounds)
    draw_scene(ax, scene, labels=not args.no_labels)
    ax.set_title(
        title(f"{scene.name}: {len(scene.obstacles)} obstacles, {env.n_vertices} vertices")
    )
    side_legend(ax)
    save_figure(fig, args.output)
    x0, y0, x1, y1 = env.bounds
    print(
        printable(
            f"{scene.name}: {x1 - x0:g} x {y1 - y0:g} m, {len(scene.obstacles)} obstacles "
            f"({len(env.obstacles)} after merging), {env.n_vertices} vertices, "
            f"{len(scene.regions)} regions, {len(scene.poses)} poses -> {args.output}"
        )
    )
    return 0

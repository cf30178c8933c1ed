"""``visplan list``: the shipped scenes and scenarios, and the registered gymnasium ids.

One line each: a scene's name with its size and what it holds, a scenario's name with its scene,
goal and expectation, a gym id with its scene, goal and episode length. The gym ids come from
``sim.envs``'s registration, imported only here and only when asked for; without the simulator
(pybullet, gymnasium) the line says so and how to install it.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Iterator
from typing import Any

__all__ = ["gym_lines", "register", "run", "scenario_lines", "scene_lines"]

_WHAT = ("scenes", "scenarios", "gym")


def _what(text: str) -> str:
    if text not in _WHAT:
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(_WHAT)}, got {text[:40]!r}")
    return text


def register(sub: Any) -> None:
    """Add the ``list`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "list",
        help="list the shipped scenes and scenarios and the gymnasium environment ids",
        description=(
            "Print the scenes and scenarios shipped with visplan (usable by their bare name, "
            "e.g. 'visplan show cornell_lab') and the gymnasium ids registered by sim.envs, one "
            "line each. Loading the gym ids imports the simulator."
        ),
    )
    p.add_argument(
        "what",
        nargs="*",
        type=_what,
        metavar="WHAT",
        help="any of: scenes, scenarios, gym (default: all three)",
    )
    p.set_defaults(func=run)


def scene_lines() -> list[str]:
    """One line per shipped scene: name, title, size [m], obstacles, regions and poses."""
    from visplan.scene import available_scenes, load_scene
    from visplan.text import printable

    lines = []
    for name in available_scenes():
        scene = load_scene(name)
        x0, y0, x1, y1 = scene.environment.bounds
        lines.append(
            printable(
                f"{name:<20} {scene.name}: {x1 - x0:g} x {y1 - y0:g} m, "
                f"{len(scene.obstacles)} obstacles, regions {', '.join(scene.regions) or '-'}; "
                f"poses {', '.join(scene.poses) or '-'}"
            )
        )
    return lines


def scenario_lines() -> list[str]:
    """One line per shipped scenario: name, scene, goal, TOMMY's start, the expected outcome."""
    from visplan.scenario import available_scenarios, load_scenario
    from visplan.text import printable

    lines = []
    for name in available_scenarios():
        sc = load_scenario(name)
        start = sc.tommy_start_name or "given pose"
        lily = "LILY comes" if sc.lily is not None else "no LILY"
        lines.append(
            printable(
                f"{name:<20} {sc.name}: scene {sc.scene.name}, goal {sc.goal}, TOMMY from "
                f"{start}, {lily}, {len(sc.people)} people; expects {sc.expect.outcome}"
            )
        )
    return lines


@contextlib.contextmanager
def _c_output_silenced() -> Iterator[None]:
    """pybullet prints its build time at C level when imported (to stderr, measured with
    pybullet 3.2.7): keep it off the listing. Python-level streams are left alone."""
    saved: list[tuple[int, int]] = []
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for stream in (sys.stdout, sys.stderr):
            try:
                fd = stream.fileno()
            except (AttributeError, OSError, ValueError):  # captured or replaced: nothing to do
                continue
            stream.flush()
            saved.append((fd, os.dup(fd)))
            os.dup2(devnull, fd)
        yield
    finally:
        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL(None).fflush(None)  # C streams are block-buffered when not a terminal
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def gym_lines() -> list[str]:
    """One line per gymnasium id registered by ``sim.envs``, or one line saying why none."""
    try:
        with _c_output_silenced():
            import gymnasium

            import sim.envs
    except ImportError as exc:
        return [
            f"(the gymnasium ids need the simulator, which cannot be loaded: {exc}; "
            "install it with: pip install pybullet gymnasium)"
        ]
    lines = []
    for env_id, kwargs in sim.envs.ENV_IDS.items():
        spec = gymnasium.registry.get(env_id)
        steps = getattr(spec, "max_episode_steps", None) or kwargs.get("max_steps")
        start = kwargs.get("start") or "random free poses"
        tail = f", episodes of at most {steps} steps" if steps else ""
        lines.append(
            f"{env_id:<34} scene {kwargs.get('scene')}, goal {kwargs.get('goal')}, "
            f"start {start}{tail}"
        )
    return lines


def run(args: argparse.Namespace) -> int:
    """Print the lists asked for (all three by default)."""
    wanted = list(dict.fromkeys(args.what)) or list(_WHAT)
    makers = {"scenes": scene_lines, "scenarios": scenario_lines, "gym": gym_lines}
    titles = {"scenes": "scenes", "scenarios": "scenarios", "gym": "gymnasium ids"}
    for i, what in enumerate(wanted):
        if i:
            print()
        print(f"{titles[what]}:")
        for line in makers[what]():
            print(f"  {line}")
    return 0

"""The pictures of the exact regions: written atomically, a real PNG, bad endings refused."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon, box

import visplan
from visplan.aim_cone import aim_cone_details
from visplan.atomic import OutputError
from visplan.drawing.exact import aim_cone_figure, edr_rotating_figure, swept_exact_figure
from visplan.edr_rotating import rotating_edr_placements
from visplan.scene import scene_from_dict
from visplan.swept_exact import swept_partial_visibility_details

SCENE = scene_from_dict(
    {
        "name": "small",
        "boundary": [[0, 0], [6, 0], [6, 4], [0, 4]],
        "obstacles": [{"name": "box", "polygon": [[2.5, 1.5], [3.0, 1.5], [3.0, 2.5], [2.5, 2.5]]}],
    }
)
BODY = Polygon([[-0.15, -0.1], [0.15, -0.1], [0.15, 0.1], [-0.15, 0.1]])


def _is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_three_pictures(tmp_path: Path) -> None:
    env = SCENE.environment
    goal = box(4.5, 1.0, 5.0, 3.0)
    ex = swept_partial_visibility_details(env, BODY, goal)
    bounds = visplan.partial_visibility_bounds_details(env, BODY, goal, resolution=0.5)
    swept_exact_figure(SCENE, str(tmp_path / "a.png"), "swept", ex, goal, bounds)
    target = box(4.5, 1.0, 5.0, 1.5)
    ac = aim_cone_details(env, target, math.radians(5))
    paper = visplan.partial_visibility(env, target, aim_uncertainty=math.radians(5))
    aim_cone_figure(SCENE, str(tmp_path / "b.png"), "aim", ac, paper, target, probe=(1.0, 1.0))
    res = rotating_edr_placements(env, BODY, (4.0, 1.0), (4.2, 1.0), (-0.2, 0.2), (-0.2, 0.2))
    edr_rotating_figure(
        SCENE,
        str(tmp_path / "c.png"),
        "edr",
        res,
        BODY,
        (4.0, 1.0),
        (4.2, 1.0),
        (-0.2, 0.2),
        (-0.2, 0.2),
    )
    for name in "abc":
        assert _is_png(tmp_path / f"{name}.png")
    # Nothing but the three pictures was left behind (no temporary files).
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.png", "c.png"]
    assert np.isfinite(ex.region.area)


def test_unknown_ending_is_refused(tmp_path: Path) -> None:
    env = SCENE.environment
    target = box(4.5, 1.0, 5.0, 1.5)
    ac = aim_cone_details(env, target, math.radians(5))
    with pytest.raises(OutputError, match="unknown picture ending"):
        aim_cone_figure(SCENE, str(tmp_path / "x.bmp"), "aim", ac, ac.frame, target)
    assert not any(tmp_path.iterdir())

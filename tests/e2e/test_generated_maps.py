"""Maps nobody shipped: random rooms with a door, furniture and a goal just inside the door.

For each, LILY arrives while TOMMY watches (the hard case), with a noisy camera, and a copy of
her stands in the corridor. Judged by ground truth: never a false match; LILY detected in the
goal whenever the planner found a viewpoint and she came to rest there.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import yaml
from shapely.geometry import Point, box

from sim.runner import run_scenario
from visplan.scenario import load_scenario

pytestmark = pytest.mark.slow


def _room(seed: int) -> tuple[dict, dict]:
    """A random scene (as a dict) and the scenario for it."""
    rng = np.random.default_rng(seed)
    w, d = float(rng.uniform(7.5, 11.0)), float(rng.uniform(6.0, 8.5))
    wall = int(rng.integers(4))  # 0 east, 1 north, 2 west, 3 south
    along = float(rng.uniform(1.5, (d if wall in (0, 2) else w) - 1.5))
    half = 0.5
    if wall == 0:
        door = [[w, along - half], [w, along + half]]
        inward, goal_c = (-1.0, 0.0), (w - 0.5, along)
    elif wall == 1:
        door = [[along - half, d], [along + half, d]]
        inward, goal_c = (0.0, -1.0), (along, d - 0.5)
    elif wall == 2:
        door = [[0.0, along - half], [0.0, along + half]]
        inward, goal_c = (1.0, 0.0), (0.5, along)
    else:
        door = [[along - half, 0.0], [along + half, 0.0]]
        inward, goal_c = (0.0, 1.0), (along, 0.5)
    gx, gy = goal_c
    goal = (
        box(gx - 0.25, gy - 0.3, gx + 0.25, gy + 0.3)
        if wall in (0, 2)
        else box(gx - 0.3, gy - 0.25, gx + 0.3, gy + 0.25)
    )
    keep_clear = goal.buffer(1.4)
    # TOMMY starts far from the door.
    for _ in range(200):
        sx, sy = float(rng.uniform(0.6, w - 0.6)), float(rng.uniform(0.6, d - 0.6))
        if math.dist((sx, sy), goal_c) > 4.0:
            break
    start = Point(sx, sy).buffer(0.8)
    obstacles: list[dict] = []
    placed: list = []
    kinds = ["desk", "table", "chair", "cabinet", "bookshelf"]
    for i in range(int(rng.integers(4, 9))):
        for _ in range(50):
            bw, bd = float(rng.uniform(0.4, 2.0)), float(rng.uniform(0.4, 1.0))
            if rng.random() < 0.5:
                bw, bd = bd, bw
            x0, y0 = float(rng.uniform(0.3, w - 0.3 - bw)), float(rng.uniform(0.3, d - 0.3 - bd))
            b = box(x0, y0, x0 + bw, y0 + bd)
            if b.intersects(keep_clear) or b.intersects(start):
                continue
            if any(b.buffer(0.5).intersects(p) for p in placed):
                continue
            placed.append(b)
            kind = kinds[int(rng.integers(len(kinds)))]
            obstacles.append(
                {
                    "name": f"{kind}-{i}",
                    "kind": kind,
                    "height": float(rng.uniform(0.7, 1.9)),
                    "polygon": [[round(x, 3), round(y, 3)] for x, y in b.exterior.coords[:-1]],
                }
            )
            break
    scene = {
        "name": f"generated-{seed}",
        "boundary": [[0, 0], [round(w, 3), 0], [round(w, 3), round(d, 3)], [0, round(d, 3)]],
        "doors": [{"name": "door", "at": [[round(v, 3) for v in p] for p in door]}],
        "obstacles": obstacles,
        "regions": {"goal": [[round(x, 3), round(y, 3)] for x, y in goal.exterior.coords[:-1]]},
        "poses": {"start": [round(sx, 3), round(sy, 3), 0.0]},
    }
    mx, my = (door[0][0] + door[1][0]) / 2, (door[0][1] + door[1][1]) / 2
    out = (-inward[0], -inward[1])
    twin = [
        mx + 1.6 * out[0] + 0.25 * inward[1],
        my + 1.6 * out[1] + 0.25 * inward[0],
        math.atan2(inward[1], inward[0]),
    ]
    scenario = {
        "name": f"generated-{seed}",
        "scene": "scene.yaml",
        "tommy": {"start": "start"},
        "goal": "goal",
        "lily": {"start_time": 55.0, "speed": [0.18, 0.3]},
        "decoys": [{"name": "twin", "kind": "lily", "at": [round(v, 3) for v in twin]}],
        "noise": {
            "odometry_slip": 0.002,
            "camera": {"sigma": [1.0, 3.0], "gain": [0.85, 1.15], "blur": [0.0, 0.6]},
        },
        "limits": {"watch_s": 80.0, "sim_s": 240.0, "wall_s": 400.0},
    }
    return scene, scenario


@pytest.mark.parametrize("seed", range(6))
def test_a_generated_room_never_gives_a_false_match(tmp_path, seed):
    scene, scenario = _room(seed)
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(scene))
    (tmp_path / "scenario.yaml").write_text(yaml.safe_dump(scenario))
    sc = load_scenario(tmp_path / "scenario.yaml")
    report = run_scenario(sc, tmp_path / "out", seed=seed, until="detection")
    doc = report.to_dict()
    assert doc["detection"]["false_matches"] == 0, doc["reason"]
    if doc["outcome"] == "detected":
        region = sc.scene.region("goal")
        lp = doc["truth"]["at_detection"]["lily_pose"]
        assert region.distance(shapely.Point(lp[0], lp[1])) <= 0.17
    elif doc["truth"].get("lily_in_position") is not None and doc["outcome"] != "unreachable":
        pytest.fail(f"LILY stood in the goal and was not seen: {doc['reason']}")
    else:
        # Unreachable is allowed only with its reason (a room with no viewpoint in range).
        assert doc["outcome"] in ("unreachable", "error") and doc["reason"]

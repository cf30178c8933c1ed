"""Drawing never imports pyplot or switches the backend: a run's map, its film's map canvas, a
sweep's summary and the gym env's top-down map.

Each draws on a plain :class:`matplotlib.figure.Figure` with an Agg canvas: no pyplot module to
import (its figure manager, its backend switch), nothing left registered in a global manager.
Checked in a fresh interpreter, where nothing else could have imported it first.
"""

from __future__ import annotations

import subprocess
import sys

_CODE = """
import sys, tempfile, pathlib
from visplan import load_scene
from visplan.drawing.run import run_figure
from sim.film import _MapCanvas

scene = load_scene("cornell_lab")
with tempfile.TemporaryDirectory() as tmp:
    path = pathlib.Path(tmp) / "map.png"
    run_figure(scene, None, tommy_track=[(3.0, 6.0), (4.0, 6.5)], title="t", path=str(path))
    assert path.stat().st_size > 1000
canvas = _MapCanvas(scene, None, 240)
assert canvas.background.shape[0] == 240
print(sorted(m for m in sys.modules if m.startswith("matplotlib.pyplot")))
"""


def test_no_pyplot_in_the_map_or_the_film():
    out = subprocess.run(
        [sys.executable, "-c", _CODE], capture_output=True, text=True, check=True, timeout=300
    )
    assert out.stdout.strip() == "[]", out.stdout


_SUMMARY_AND_ENV_MAP = """
import sys, tempfile, pathlib
import matplotlib
matplotlib.use("svg")  # the caller's choice, which drawing must leave alone
from visplan import load_scene
from sim.sweep_summary import _draw, prepare_drawing
from sim.envs.viewpoint_map import render_map

prepare_drawing()
with tempfile.TemporaryDirectory() as tmp:
    path = pathlib.Path(tmp) / "summary.png"
    _draw({"lab_east": {"detected": 3, "error": 1, "met": 3}}, {"lab_east": [0.2, 0.4, 0.9]}, path)
    assert path.stat().st_size > 1000
scene = load_scene("cornell_lab")
goal = scene.region("doorway")
image = render_map(scene, goal.buffer(1.0), goal, (3.0, 6.0, 0.5))
assert image.ndim == 3 and image.shape[2] == 3
print(dict.__getitem__(matplotlib.rcParams, "backend"))
print(sorted(m for m in sys.modules if m.startswith("matplotlib.pyplot")))
"""


def test_sweep_summary_and_env_map_leave_pyplot_and_the_backend_alone():
    out = subprocess.run(
        [sys.executable, "-c", _SUMMARY_AND_ENV_MAP],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    backend, modules = out.stdout.strip().splitlines()
    assert backend == "svg", out.stdout
    assert modules == "[]", out.stdout

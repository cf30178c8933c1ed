"""Drawing a run's map and its film's map canvas never imports pyplot.

Both draw on a plain :class:`matplotlib.figure.Figure` with an Agg canvas: no pyplot module to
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

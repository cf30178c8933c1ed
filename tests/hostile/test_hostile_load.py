"""A seed gives the same run on a busy machine: nothing inside a run depends on the wall clock.

The same scenario and seed are run twice in fresh processes: once as they come, once pinned to
one core beside two busy loops on that core (so it gets a third of a core). The reports must be
equal but for their wall-clock timings.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow

RUN = (
    "import sys; from visplan.scenario import load_scenario; from sim.runner import run_scenario;"
    " run_scenario(load_scenario('lab_west'), sys.argv[1], seed=4, until='detection')"
)


def _report(path) -> dict:
    doc = json.loads((path / "report.json").read_text())
    doc.pop("timing")
    for e in doc.get("events", []):
        e.pop("wall_s", None)
    return doc


def test_the_same_seed_gives_the_same_report_under_load(tmp_path):
    assert shutil.which("taskset"), "taskset (util-linux) pins the loaded run to one core"
    calm = tmp_path / "calm"
    busy = tmp_path / "busy"
    subprocess.run([sys.executable, "-c", RUN, str(calm)], check=True, timeout=900)
    burners = [
        subprocess.Popen(["taskset", "-c", "0", sys.executable, "-c", "while True: pass"])
        for _ in range(2)
    ]
    try:
        subprocess.run(
            ["taskset", "-c", "0", sys.executable, "-c", RUN, str(busy)], check=True, timeout=2400
        )
    finally:
        for b in burners:
            b.kill()
            b.wait()
    a, b = _report(calm), _report(busy)
    assert a["outcome"] == "detected"
    assert a == b

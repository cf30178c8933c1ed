"""``visplan region``: output formats, the partial hand-over, and errors without tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from shapely.geometry import Point, shape

import visplan
from visplan.cli import main

ROBOT = "0.2,0 0.14,0.14 0,0.2 -0.14,0.14 -0.2,0 -0.14,-0.14 0,-0.2 0.14,-0.14"


def test_prints_area_vertices_and_time(capsys):
    assert main(["region", "cornell_lab", "--target", "doorway"]) == 0
    out = capsys.readouterr().out
    scene = visplan.load_scene("cornell_lab")
    area = visplan.complete_visibility(scene.environment, scene.region("doorway")).area
    assert f"{area:.3f} m^2" in out
    assert "vertices" in out and " ms" in out


def test_writes_a_picture(tmp_path, capsys):
    out = tmp_path / "region.png"
    code = main(["region", "cornell_lab", "--target", "doorway", "--shrink", "0.1", "-o", str(out)])
    assert code == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "shrunk by 0.1 m" in capsys.readouterr().out


def test_geojson_holds_the_region_and_the_shrunk_region(tmp_path):
    out = tmp_path / "region.geojson"
    argv = ["region", "cornell_lab", "--target-polygon", ROBOT, "--goal", "doorway"]
    assert main([*argv, "--shrink", "0.05", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["type"] == "FeatureCollection"
    by_name = {f["properties"]["name"]: f for f in doc["features"]}
    region = shape(by_name["region"]["geometry"])
    shrunk = shape(by_name["shrunk"]["geometry"])
    scene = visplan.load_scene("cornell_lab")
    robot = [tuple(map(float, v.split(","))) for v in ROBOT.split()]
    want = visplan.complete_visibility(scene.environment, robot, scene.region("doorway"))
    assert region.symmetric_difference(want).area < 1e-9
    assert shrunk.difference(region).area < 1e-12 and shrunk.area < region.area
    x, y, _ = scene.pose("tommy-east")
    assert not region.contains(Point(x, y))


def test_json_summary(tmp_path):
    out = tmp_path / "summary.json"
    argv = ["region", "cornell_lab", "--target-polygon", ROBOT, "--goal", "doorway", "--rotating"]
    assert main([*argv, "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["model"] == "complete" and doc["area_m2"] > 1.0 and doc["n_vertices"] > 3
    assert "rotating" in doc["target"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--target", "nowhere"], "unknown region 'nowhere'"),
        (["--target-polygon", "1,2 3"], "--target-polygon: vertex 1"),
        (["--target-polygon", "1,2 3,x 4,4"], "not a pair of numbers"),
        (["--target-polygon", "1,1 2,2"], "at least 3 distinct vertices"),
        (["--target", "doorway", "--goal", "doorway"], "body-frame polygon"),
        (["--target", "doorway", "--rotating"], "rotating"),
        (["--target", "doorway", "--aim-uncertainty", "5"], "--model partial only"),
        (["--target", "doorway", "-o", "out.txt"], "allowed endings: .png, .svg, .pdf"),
        (["--target", "doorway", "--shrink", "-1"], "position_uncertainty"),
        (["--target-polygon", "4.6,3.2 5.2,3.2 5.2,3.6 4.6,3.6"], "overlaps an obstacle"),
        (["--target", "doorway", "-o", "/nonexistent-dir/x.png"], "cannot write"),
    ],
)
def test_errors_exit_2_with_a_message(argv, message, capsys):
    assert main(["region", "cornell_lab", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_unknown_scene_is_an_error(capsys):
    assert main(["region", "no-such-scene", "--target", "doorway"]) == 2
    assert "no-such-scene" in capsys.readouterr().err


def test_partial_model_is_handed_over(monkeypatch):
    import types

    calls = []
    fake = types.ModuleType("visplan.commands.region_partial")

    def run_partial(args, scene, target, goal):
        calls.append((args.model, scene.name, target.area, goal))
        return 0

    fake.run_partial = run_partial  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "visplan.commands.region_partial", fake)
    assert main(["region", "cornell_lab", "--target", "doorway", "--model", "partial"]) == 0
    assert calls == [("partial", "cornell-robotics-lab", pytest.approx(0.3), None)]


def test_console_script_runs_without_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "visplan.cli", "region", "cornell_lab", "--target", "nowhere"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "unknown region" in proc.stderr and "Traceback" not in proc.stderr


def test_polygon_starting_with_a_negative_coordinate(capsys):
    square = "-0.2,-0.2 0.2,-0.2 0.2,0.2 -0.2,0.2"
    assert main(["region", "cornell_lab", "--target-polygon", square, "--goal", "doorway"]) == 0
    assert "translating through 'doorway'" in capsys.readouterr().out


def test_partial_model_does_not_import_the_region_command() -> None:
    """No import cycle: the partial model's module stands on the shared helpers only."""
    code = (
        "import sys, visplan.commands.region_partial\n"
        "print('visplan.commands.region' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"

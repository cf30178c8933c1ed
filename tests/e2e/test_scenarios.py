"""Every shipped scenario, end to end in the simulator (sim.runner, ``visplan run``; paper 6).

Each run must meet its own ``expect:``; on top of that, checks made here from the simulator's
ground truth and oracles written independently of the runner:

- LILY was in the doorway when TOMMY reported the match: her true track (recorded by the
  simulator, interpolated here) at the detection time reaches the scene's goal polygon;
- the detection pixel is where a pinhole camera written out here (focal length from the field
  of view, TOMMY's true pose, the camera's mounting) projects LILY's true position;
- TOMMY watched from a pose that sees the goal completely (the brute-force oracle of
  tests/oracles.py), within the shrink distance of the planned viewpoint, and every point
  within that distance of the viewpoint sees it too (what "inside the shrunk region" means);
- LILY ends outside the room's boundary polygon;
- the people of lab_people really stood in the doorway while TOMMY watched (their scripted
  paths evaluated here), and nothing was matched before LILY came;
- report.json has every field DESIGN.md lists, map.png and the frames exist;
- the same seed gives the same report (timings aside); failures still write a report.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from oracles import sees_completely

from visplan.scenario import load_scenario

pytest.importorskip("pybullet")
from sim.robots import LILY, TOMMY
from sim.runner import run_scenario

PIXEL_TOL = 3.0  # [px]

_RUNS: dict[str, tuple[object, dict, Path]] = {}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    def _run(name: str):
        if name not in _RUNS:
            out = tmp_path_factory.mktemp(name)
            report = run_scenario(load_scenario(name), out)
            doc = json.loads((out / "report.json").read_text())
            _RUNS[name] = (report, doc, out)
        return _RUNS[name]

    return _run


def _at(track: list[list[float]], t: float) -> tuple[float, float]:
    """Position on a ``[t, x, y, theta]`` track at time ``t`` (linear interpolation)."""
    ts = np.array([p[0] for p in track])
    xs = np.array([p[1] for p in track])
    ys = np.array([p[2] for p in track])
    assert ts[0] <= t <= ts[-1] + 0.1
    return float(np.interp(t, ts, xs)), float(np.interp(t, ts, ys))


HFOV = math.radians(60.0)  # [rad] the shipped scenarios' camera


def _pinhole(pose, point, *, width=320, hfov=HFOV):
    """(u, v) of a world point seen by TOMMY's level camera at robot pose ``pose``."""
    cam = TOMMY.camera
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    ex, ey, ez = x + cam.forward * c, y + cam.forward * s, cam.mount_height
    dx, dy, dz = point[0] - ex, point[1] - ey, point[2] - ez
    depth = dx * c + dy * s
    right = dx * s - dy * c
    f = 0.5 * width / math.tan(0.5 * hfov)
    return 0.5 * width + f * right / depth, 0.5 * (width * 3 // 4) - f * dz / depth


@pytest.mark.parametrize("name", ["lab_west", "lab_east", "office_side_room"])
def test_scenario_detects_lily_in_the_doorway(run, name):
    _report, doc, _out = run(name)
    scenario = load_scenario(name)
    assert doc["expectation"]["met"], doc["expectation"]
    _check_detection(scenario, doc)


@pytest.mark.slow
def test_lab_people_no_false_match_while_people_stand_in_the_doorway(run):
    _report, doc, _out = run("lab_people")
    scenario = load_scenario("lab_people")
    assert doc["expectation"]["met"], doc["expectation"]
    _check_detection(scenario, doc)
    # The people's scripted walks, evaluated here: someone stood in the doorway while TOMMY
    # watched, before LILY came; no match was reported then.
    from sim.runner import _person_path

    region = scenario.scene.region(scenario.goal)
    t0, t_det = doc["detection"]["watch_start"], doc["detection"]["time"]
    occupied = [
        t
        for t in np.arange(t0, t_det, 0.1)
        for p in scenario.people
        if region.contains(shapely.Point(_person_path(scenario.scene, p).pose_at(t)[:2]))
    ]
    assert len(occupied) >= 20  # at least 2 s of a person in the doorway while watched
    assert max(occupied) < scenario.lily.start_time
    assert doc["detection"]["false_matches"] == 0
    assert [e for e in doc["events"] if e["kind"] == "match"] == [
        e for e in doc["events"] if e["kind"] == "match" and e["t"] >= scenario.lily.start_time
    ]


def _check_detection(scenario, doc) -> None:
    env = scenario.scene.environment
    region = scenario.scene.region(scenario.goal)
    det, truth = doc["detection"], doc["truth"]
    assert doc["outcome"] == "detected"
    assert det["false_matches"] == 0
    # LILY in the doorway at the detection, from her true track.
    t = det["time"]
    lx, ly = _at(truth["tracks"]["lily"], t)
    assert region.distance(shapely.Point(lx, ly)) <= LILY.radius + 0.02
    # The detection pixel against an independent pinhole projection of her true position.
    tommy_pose = truth["at_detection"]["tommy_pose"]
    lily_pose = truth["at_detection"]["lily_pose"]
    assert math.dist(lily_pose[:2], (lx, ly)) < 0.03
    u, v = _pinhole(tommy_pose, (lily_pose[0], lily_pose[1], 0.5 * LILY.height))
    du, dv = det["pixel"][0] - u, det["pixel"][1] - v
    assert math.hypot(du, dv) <= PIXEL_TOL, (det["pixel"], (u, v))
    # TOMMY watched from inside the shrunk visibility region.
    eps = scenario.noise.position_uncertainty
    p = doc["placement"]
    assert math.dist((p["x"], p["y"]), tommy_pose[:2]) <= eps
    ring = [
        (p["x"] + eps * math.cos(a), p["y"] + eps * math.sin(a))
        for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)
    ]
    assert sees_completely(env, region, np.array([tommy_pose[:2], *ring])).all()
    assert p["distance_to_goal"] == pytest.approx(
        math.dist((p["x"], p["y"]), (region.centroid.x, region.centroid.y))
    )
    # LILY, bumped, left the room.
    kinds = [(e["robot"], e["kind"]) for e in doc["events"]]
    assert ("lily", "bumped") in kinds and ("lily", "left") in kinds
    assert kinds.index(("tommy", "match")) < kinds.index(("lily", "bumped"))
    lf = truth["lily_final"]
    assert not env.boundary.covers(shapely.Point(lf[0], lf[1]))


def test_planner_kinds(run):
    assert run("lab_west")[1]["motion"]["planner"] == "one-step"
    office = run("office_side_room")[1]
    assert office["motion"]["planner"] == "ompl"
    assert len(office["motion"]["path"]) >= 3  # round a corner: more than one straight move


def test_lab_no_lily_watches_until_the_limit_without_a_match(run):
    _report, doc, out = run("lab_no_lily")
    scenario = load_scenario("lab_no_lily")
    assert doc["outcome"] == "not_detected" and doc["expectation"]["met"]
    assert doc["detection"]["false_matches"] == 0 and doc["detection"]["time"] is None
    period, watch = scenario.vision.frame_period, scenario.limits.watch_s
    assert abs(doc["detection"]["frames"] - watch / period) <= 1
    assert not [e for e in doc["events"] if e["kind"] == "match"]
    assert "lily" not in doc["truth"]["tracks"]
    assert (out / "frame-last.png").is_file()


def test_report_has_every_field(run):
    report, doc, out = run("lab_west")
    for key in ("scenario", "seed", "outcome", "placement", "motion", "detection", "events"):
        assert key in doc
    assert doc["scenario"] == "lab-west" and doc["seed"] == 0
    assert set(doc["placement"]) >= {"x", "y", "theta", "distance_to_goal"}
    assert set(doc["motion"]) >= {"planner", "path", "length"}
    assert set(doc["detection"]) >= {"time", "latency", "false_matches"}
    assert set(doc["timing"]) >= {"wall_s", "sim_s", "real_time_factor"}
    assert all(set(e) >= {"t", "robot", "kind"} for e in doc["events"])
    ts = [e["t"] for e in doc["events"]]
    assert ts == sorted(ts)
    # The latency is the detection time minus LILY's arrival (her centre in the goal), here
    # from her true track.
    region = load_scenario("lab_west").scene.region("doorway")
    arrival = next(
        p[0] for p in doc["truth"]["tracks"]["lily"] if region.contains(shapely.Point(p[1], p[2]))
    )
    assert doc["detection"]["latency"] == pytest.approx(
        doc["detection"]["time"] - arrival, abs=1e-3
    )
    assert doc["timing"]["real_time_factor"] == pytest.approx(
        doc["timing"]["sim_s"] / doc["timing"]["wall_s"]
    )
    assert (out / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["files"]["map"] == "map.png"
    assert "frame-detection.png" in doc["files"]["frames"]
    for f in doc["files"]["frames"]:
        assert (out / f).read_bytes()[:4] == b"\x89PNG"
    assert report.to_dict() == {k: v for k, v in doc.items() if k != "error_detail"}


@pytest.mark.slow
def test_same_seed_same_report(tmp_path):
    scenario = load_scenario("lab_east")
    a = run_scenario(scenario, tmp_path / "a", seed=3).to_dict()
    b = run_scenario(scenario, tmp_path / "b", seed=3).to_dict()
    a.pop("timing")
    b.pop("timing")
    assert a == b
    assert a["seed"] == 3


def _variant(tmp_path: Path, name: str, old: str, new: str) -> Path:
    text = (Path(__file__).resolve().parents[2] / "scenarios" / f"{name}.yaml").read_text()
    assert old in text
    p = tmp_path / f"{name}-variant.yaml"
    p.write_text(text.replace(old, new))
    return p


def test_unreachable_still_writes_a_report(tmp_path):
    path = _variant(
        tmp_path,
        "lab_no_lily",
        "position_uncertainty: 0.1",
        "position_uncertainty: 3.0",
    )
    report = run_scenario(load_scenario(path), tmp_path / "out")
    doc = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report.outcome == doc["outcome"] == "unreachable"
    assert "region-empty" in doc["reason"]
    assert doc["placement"] is None and doc["expectation"]["met"] is False
    assert (tmp_path / "out" / "map.png").is_file()


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("wall_s: 90.0", "wall_s: 0.05", "wall-time limit"),
        ("sim_s: 90.0", "sim_s: 5.0", "simulated-time limit"),
    ],
)
def test_limits_end_a_run_with_a_reason(tmp_path, old, new, words):
    path = _variant(tmp_path, "lab_no_lily", old, new)
    report = run_scenario(load_scenario(path), tmp_path / "out")
    assert report.outcome == "error" and words in report.reason
    doc = json.loads((tmp_path / "out" / "report.json").read_text())
    assert doc["outcome"] == "error" and words in doc["reason"]


def test_cli_exit_codes(tmp_path, capsys):
    from visplan.cli import main

    assert main(["run", "lab_no_lily", "-o", str(tmp_path / "a"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("outcome    not_detected") and "as expected" in out
    wrong = _variant(tmp_path, "lab_no_lily", "planner: one-step", "planner: ompl")
    assert main(["run", str(wrong), "-o", str(tmp_path / "b")]) == 1
    out = capsys.readouterr().out
    assert "NOT as expected" in out and "planner 'one-step', expected 'ompl'" in out
    assert "watching" in out  # the timeline
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nscene: cornell_lab\ntommy: {start: nowhere}\ngoal: doorway\n")
    assert main(["run", str(bad), "-o", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "unknown pose 'nowhere'" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


def test_stop_on_bump_ends_a_drive_into_a_wall():
    """TOMMY's approach drive fails at the first bump (here: a path straight into the wall)."""
    from sim.motion import FollowPath, Status
    from sim.runner import StopOnBump
    from sim.world import World
    from visplan import load_scene

    lab = load_scene("cornell_lab")
    with World(lab, seed=0) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, math.pi / 2))
        drive = StopOnBump(tommy, FollowPath(tommy, [(3.5, 9.0)], speed=0.3))
        r = w.run(drive, timeout_s=30.0)
        assert r.status is Status.FAILED and drive.reason.startswith("bumped wall")
        # It stopped at the wall (y = 8) and stays there: no pushing on.
        y_stop = tommy.true_pose()[1]
        assert 8.0 - 0.35 < y_stop < 8.0
        w.step(240)
        assert abs(tommy.true_pose()[1] - y_stop) < 0.01


def test_lily_seen_in_the_corridor_is_a_false_match(tmp_path):
    """The false-match count is made from ground truth: from lab_west's far viewpoint, head on,
    LILY still in the corridor (13 % smaller than in the doorway) matches; that is counted as a
    false match and fails the expectation (the reason lab_west has her in position first)."""
    path = _variant(tmp_path, "lab_west", "start_time: 0.0 ", "start_time: 16.0 ")
    report = run_scenario(load_scenario(path), tmp_path / "out")
    doc = report.to_dict()
    assert doc["outcome"] == "detected"
    t = doc["detection"]["time"]
    assert t < doc["detection"]["lily_arrival"]
    lx, ly = _at(doc["truth"]["tracks"]["lily"], t)
    region = load_scenario("lab_west").scene.region("doorway")
    assert region.distance(shapely.Point(lx, ly)) > 1.0  # in the corridor, beyond the door
    assert doc["detection"]["false_matches"] == 1
    assert not doc["expectation"]["met"]
    assert "1 false match(es)" in doc["expectation"]["failures"][0]
    # It is LILY that was matched, where the camera sees her.
    u, v = _pinhole(doc["truth"]["at_detection"]["tommy_pose"], (lx, ly, 0.5 * LILY.height))
    assert math.dist(doc["detection"]["pixel"], (u, v)) <= PIXEL_TOL


def test_a_fault_in_a_behaviour_is_reported_not_raised(tmp_path, monkeypatch):
    from sim import runner

    def broken(self, now):  # the vision loop breaks on its first frame
        raise RuntimeError("camera unplugged")

    monkeypatch.setattr(runner.WatchDoorway, "on_tick", broken)
    report = run_scenario(load_scenario("lab_no_lily"), tmp_path / "out")
    assert report.outcome == "error"
    assert report.reason == "RuntimeError: camera unplugged"
    doc = json.loads((tmp_path / "out" / "report.json").read_text())
    assert doc["reason"] == report.reason and "camera unplugged" in doc["error_detail"]
    assert doc["motion"]["execution"]["status"] == "arrived"  # what happened before is kept
    assert (tmp_path / "out" / "map.png").is_file()

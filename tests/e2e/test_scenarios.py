"""Every shipped scenario, end to end in the simulator (sim.runner, ``visplan run``; paper 6).

Each run must meet its own ``expect:``; on top of that, checks made here from the simulator's
ground truth and oracles written independently of the runner:

- LILY was in the doorway when TOMMY reported the match: her true track (recorded by the
  simulator, interpolated here) at the detection time reaches the scene's goal polygon;
- the rule's promise: her true position lies within the accepted floor area's extent (grown by
  the pose error) of where the vision loop put her;
- the detection pixel is where a pinhole camera written out here (focal length from the field
  of view, TOMMY's true pose, the camera's mounting) projects LILY's true position;
- TOMMY watched from a pose that sees the goal completely (the brute-force oracle of
  tests/oracles.py), within the shrink distance of the planned viewpoint, and from where it
  really stood the whole goal (grown by LILY's disc) projects inside the frame;
- LILY ends outside the room's boundary polygon;
- people really stood in (or beside) the doorway while TOMMY watched (their recorded true
  tracks), copies of LILY stood where she must not be seen, and nothing was matched while LILY
  was not in the goal;
- report.json has every field docs/architecture.md lists, map.png and the frames exist;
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

from sim.robots import LILY, TOMMY
from sim.runner import run_scenario
from visplan.scenario import load_scenario

pytestmark = pytest.mark.slow

PIXEL_TOL = 3.0  # [px]

_RUNS: dict[tuple[str, int], tuple[object, dict, Path]] = {}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    def _run(name: str, seed: int | None = None):
        key = (name, -1 if seed is None else seed)
        if key not in _RUNS:
            out = tmp_path_factory.mktemp(name)
            report = run_scenario(load_scenario(name), out, seed=seed)
            doc = json.loads((out / "report.json").read_text())
            _RUNS[key] = (report, doc, out)
        return _RUNS[key]

    return _run


def _at(track: list[list[float]], t: float) -> tuple[float, float]:
    """Position on a ``[t, x, y, theta]`` track at time ``t`` (linear interpolation)."""
    ts = np.array([p[0] for p in track])
    xs = np.array([p[1] for p in track])
    ys = np.array([p[2] for p in track])
    assert ts[0] <= t <= ts[-1] + 0.1
    return float(np.interp(t, ts, xs)), float(np.interp(t, ts, ys))


def _pinhole(pose, point, *, width, height, hfov):
    """(u, v) of a world point seen by TOMMY's level camera at robot pose ``pose``."""
    cam = TOMMY.camera
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    ex, ey, ez = x + cam.forward * c, y + cam.forward * s, cam.mount_height
    dx, dy, dz = point[0] - ex, point[1] - ey, point[2] - ez
    depth = dx * c + dy * s
    right = dx * s - dy * c
    f = 0.5 * width / math.tan(0.5 * hfov)
    return 0.5 * width + f * right / depth, 0.5 * height - f * dz / depth


def _cam(scenario):
    c = scenario.vision.camera
    return {"width": c.width, "height": c.height, "hfov": c.hfov}


DETECTING = ["lab_west", "lab_east", "lab_people", "lab_decoys", "office_side_room"]


@pytest.mark.parametrize("name", DETECTING)
def test_scenario_detects_lily_in_the_goal(run, name):
    _report, doc, _out = run(name)
    scenario = load_scenario(name)
    assert doc["expectation"]["met"], doc["expectation"]
    _check_detection(scenario, doc)


def _check_detection(scenario, doc) -> None:
    env = scenario.scene.environment
    region = scenario.scene.region(scenario.goal)
    det, truth = doc["detection"], doc["truth"]
    assert doc["outcome"] == "detected"
    assert det["false_matches"] == 0
    # LILY in the goal at the detection, from her true track.
    t = det["time"]
    lx, ly = _at(truth["tracks"]["lily"], t)
    assert region.distance(shapely.Point(lx, ly)) <= LILY.radius + 0.02
    # The rule's promise: she is within the accepted floor area (grown by the pose error).
    acc = det["accepted"]
    bound = acc["extent_m"] + det["pose_error_m"] + 0.05  # she moves 5 cm in a frame at most
    assert math.dist(acc["position"], (lx, ly)) <= bound
    # The detection pixel against an independent pinhole projection of her true position.
    tommy_pose = truth["at_detection"]["tommy_pose"]
    lily_pose = truth["at_detection"]["lily_pose"]
    assert math.dist(lily_pose[:2], (lx, ly)) < 0.03
    cam = _cam(scenario)
    u, v = _pinhole(tommy_pose, (lily_pose[0], lily_pose[1], 0.5 * LILY.height), **cam)
    assert math.hypot(det["pixel"][0] - u, det["pixel"][1] - v) <= PIXEL_TOL, (det["pixel"], u, v)
    # TOMMY watched from inside the shrunk visibility region.
    eps = scenario.noise.position_uncertainty
    p = doc["placement"]
    assert math.dist((p["x"], p["y"]), tommy_pose[:2]) <= eps
    ring = [
        (p["x"] + eps * math.cos(a), p["y"] + eps * math.sin(a))
        for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)
    ]
    assert sees_completely(env, region, np.array([tommy_pose[:2], *ring])).all()
    # ... and from where it stood the whole goal, grown by LILY's disc, was in the frame.
    grown = region.buffer(0.21)
    for gx, gy in list(grown.exterior.coords):
        for z in (0.0, LILY.height):
            gu, gv = _pinhole(tommy_pose, (gx, gy, z), **cam)
            assert 0 <= gu <= cam["width"] and 0 <= gv <= cam["height"], (gu, gv)
    assert p["distance_to_goal"] == pytest.approx(
        math.dist((p["x"], p["y"]), (region.centroid.x, region.centroid.y))
    )
    # LILY, bumped, left the room; the bump was TOMMY's.
    kinds = [(e["robot"], e["kind"]) for e in doc["events"]]
    assert ("lily", "bumped") in kinds and ("lily", "left") in kinds
    assert kinds.index(("tommy", "match")) < kinds.index(("lily", "bumped"))
    lily_bumps = [b for b in truth["bumps"] if b["robot"] == "lily"]
    assert lily_bumps and lily_bumps[0]["by"] == "tommy"
    lf = truth["lily_final"]
    assert not env.boundary.covers(shapely.Point(lf[0], lf[1]))


def test_people_stood_in_and_beside_the_doorway_without_a_false_match(run):
    _report, doc, _out = run("lab_people")
    scenario = load_scenario("lab_people")
    region = scenario.scene.region(scenario.goal)
    tracks = doc["truth"]["tracks"]
    t0, t_det = doc["detection"]["watch_start"], doc["detection"]["time"]
    in_door = {
        name: [p[0] for p in track if t0 <= p[0] < t_det and region.contains(shapely.Point(p[1:3]))]
        for name, track in tracks.items()
        if name.startswith("person:")
    }
    # Someone stood in the doorway while TOMMY watched, for at least 2 s, before LILY came.
    assert sum(len(v) for v in in_door.values()) >= 20
    # The bystander was beside the doorway (within a metre of it) when LILY was seen.
    bx, by = _at(tracks["person:bystander"], t_det)
    assert 0.0 < region.distance(shapely.Point(bx, by)) < 1.0
    # The fan wore LILY's colours.
    fan = next(p for p in doc["conditions"]["people"] if p["name"] == "fan")
    assert fan["shirt"] == [0.8, 0.08, 0.08] and fan["trousers"] == [0.95, 0.78, 0.1]
    matches = [e for e in doc["events"] if e["kind"] == "match"]
    assert len(matches) == 1 and doc["detection"]["false_matches"] == 0


def test_copies_of_lily_are_never_taken_for_her(run):
    _report, doc, _out = run("lab_decoys")
    scenario = load_scenario("lab_decoys")
    est = doc["detection"]["accepted"]["position"]
    for decoy in scenario.decoys:
        assert math.dist(est, decoy.at[:2]) > 0.4, decoy.name
    assert doc["detection"]["false_matches"] == 0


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
    # People in the doorway while watched, one of them in LILY's colours.
    region = scenario.scene.region(scenario.goal)
    t0 = doc["detection"]["watch_start"]
    fan = doc["truth"]["tracks"]["person:fan"]
    assert any(p[0] >= t0 and region.contains(shapely.Point(p[1:3])) for p in fan)


def test_planner_kinds(run):
    west = run("lab_west")[1]
    assert west["motion"]["planner"] == "ompl"  # the bookshelf is in the way of a straight move
    office = run("office_side_room")[1]
    assert office["motion"]["planner"] == "ompl"
    assert len(office["motion"]["path"]) >= 3  # round a corner: more than one straight move


def test_report_has_every_field(run):
    report, doc, out = run("lab_east")
    for key in ("scenario", "seed", "outcome", "placement", "motion", "detection", "events"):
        assert key in doc
    assert doc["scenario"] == "lab-east" and doc["seed"] == 0
    assert set(doc["placement"]) >= {"x", "y", "theta", "distance_to_goal", "constraints"}
    names = [c["name"] for c in doc["placement"]["constraints"]]
    assert names[:4] == [
        "complete visibility",
        "field of view",
        "near enough to recognize",
        "far enough to frame",
    ]
    assert set(doc["motion"]) >= {"planner", "path", "length"}
    assert set(doc["detection"]) >= {"time", "latency", "false_matches", "accepted"}
    assert set(doc["timing"]) >= {"wall_s", "sim_s", "real_time_factor"}
    assert all(set(e) >= {"t", "robot", "kind"} for e in doc["events"])
    ts = [e["t"] for e in doc["events"]]
    assert ts == sorted(ts)
    # The latency: the detection time minus the later of TOMMY starting to watch and LILY
    # coming to rest in the goal (here from her script's event and her true track).
    region = load_scenario("lab_east").scene.region("doorway")
    rest = next(e["t"] for e in doc["events"] if e["kind"] == "in-doorway")
    x, y = _at(doc["truth"]["tracks"]["lily"], rest)
    assert region.distance(shapely.Point(x, y)) <= LILY.radius
    start = doc["detection"]["watch_start"]
    assert doc["detection"]["latency"] == pytest.approx(
        doc["detection"]["time"] - max(rest, start), abs=2e-3
    )
    assert doc["conditions"]["seed"] == 0 and doc["conditions"]["lily_start_time"] >= 0
    assert doc["timing"]["real_time_factor"] == pytest.approx(
        doc["timing"]["sim_s"] / doc["timing"]["wall_s"]
    )
    assert (out / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["files"]["map"] == "map.png"
    assert "frame-detection.png" in doc["files"]["frames"]
    for f in doc["files"]["frames"]:
        assert (out / f).read_bytes()[:4] == b"\x89PNG"
    assert report.to_dict() == {k: v for k, v in doc.items() if k != "error_detail"}


def test_same_seed_same_report_and_seeds_change_the_conditions(tmp_path):
    scenario = load_scenario("lab_east")
    a = run_scenario(scenario, tmp_path / "a", seed=3).to_dict()
    b = run_scenario(scenario, tmp_path / "b", seed=3).to_dict()
    a.pop("timing")
    b.pop("timing")
    assert a == b
    assert a["seed"] == 3
    c = run_scenario(scenario, tmp_path / "c", seed=4).to_dict()
    assert c["conditions"]["lily_start_time"] != a["conditions"]["lily_start_time"]
    assert c["conditions"]["tommy_start"] != a["conditions"]["tommy_start"]
    assert c["conditions"]["camera"] != a["conditions"]["camera"]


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
        ("wall_s: 120.0", "wall_s: 0.05", "wall-clock safety cap"),
        ("sim_s: 120.0", "sim_s: 5.0", "simulated-time limit"),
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
    # The same folder again: refused (two runs' frames would mix), unless --overwrite.
    (tmp_path / "a" / "frame-before-9.png").write_bytes(b"stale")
    assert main(["run", "lab_no_lily", "-o", str(tmp_path / "a"), "--quiet"]) == 2
    assert "earlier run" in capsys.readouterr().err
    assert main(["run", "lab_no_lily", "-o", str(tmp_path / "a"), "--quiet", "--overwrite"]) == 0
    capsys.readouterr()
    assert not (tmp_path / "a" / "frame-before-9.png").exists()
    wrong = _variant(tmp_path, "lab_no_lily", "outcome: not_detected", "outcome: detected")
    wrong.write_text(wrong.read_text().replace("lily: null\n", "lily: {start_time: 500}\n"))
    assert main(["run", str(wrong), "-o", str(tmp_path / "b")]) == 1
    out = capsys.readouterr().out
    assert "NOT as expected" in out and "expected 'detected'" in out
    assert "watching" in out  # the timeline
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nscene: cornell_lab\ntommy: {start: nowhere}\ngoal: doorway\n")
    assert main(["run", str(bad), "-o", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "unknown pose 'nowhere'" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


def test_the_papers_rule_takes_lily_in_the_corridor_for_lily_in_the_doorway(tmp_path):
    """The weakness the footprint rule removes, shown with the paper's own rule: from the far
    west viewpoint of the paper's plan (no sensing constraints), LILY arriving while TOMMY
    watches is matched in the corridor; the ground-truth count calls it a false match."""
    path = _variant(tmp_path, "lab_west", "vision: {", "vision: {rule: paper, ")
    text = path.read_text().replace(
        "planner: {robot_radius: 0.23,", "planner: {sensing: paper, robot_radius: 0.23,"
    )
    text = text.replace("start_time: [0.0, 50.0]", "start_time: 45.0").replace(
        "start_spread: 0.15", "start_spread: 0.0"
    )
    path.write_text(text)
    report = run_scenario(load_scenario(path), tmp_path / "out", seed=0)
    doc = report.to_dict()
    assert doc["outcome"] == "detected" and doc["placement"]["distance_to_goal"] > 6.0
    t = doc["detection"]["time"]
    lx, ly = _at(doc["truth"]["tracks"]["lily"], t)
    region = load_scenario("lab_west").scene.region("doorway")
    assert region.distance(shapely.Point(lx, ly)) > LILY.radius  # not in the doorway yet
    assert doc["detection"]["false_matches"] == 1
    assert not doc["expectation"]["met"]


@pytest.mark.parametrize("start_time", [38.0, 45.0])
def test_lily_arriving_during_the_watch_is_seen_in_the_doorway_never_in_the_corridor(
    tmp_path, start_time
):
    path = _variant(tmp_path, "lab_west", "start_time: [0.0, 50.0]", f"start_time: {start_time}")
    report = run_scenario(load_scenario(path), tmp_path / "out", seed=0)
    doc = report.to_dict()
    assert doc["outcome"] == "detected" and doc["detection"]["false_matches"] == 0
    t = doc["detection"]["time"]
    assert t > doc["detection"]["watch_start"] > 0  # she arrived while TOMMY watched
    region = load_scenario("lab_west").scene.region("doorway")
    lx, ly = _at(doc["truth"]["tracks"]["lily"], t)
    assert region.distance(shapely.Point(lx, ly)) <= LILY.radius
    # Before that, while she crossed the corridor in view, nothing was accepted for her.
    assert doc["detection"]["accepted_unconfirmed_outside"] == 0


def test_a_fault_in_a_behaviour_is_reported_not_raised(tmp_path, monkeypatch):
    from sim import watch

    def broken(self, now):  # the vision loop breaks on its first frame
        raise RuntimeError("camera unplugged")

    monkeypatch.setattr(watch.WatchGoal, "on_tick", broken)
    report = run_scenario(load_scenario("lab_no_lily"), tmp_path / "out")
    assert report.outcome == "error"
    assert report.reason == "RuntimeError: camera unplugged"
    doc = json.loads((tmp_path / "out" / "report.json").read_text())
    assert doc["reason"] == report.reason and "camera unplugged" in doc["error_detail"]
    assert doc["motion"]["execution"]["status"] == "succeeded"  # what happened before is kept
    assert (tmp_path / "out" / "map.png").is_file()


def test_a_behaviour_that_reads_ground_truth_fails_the_run(tmp_path, monkeypatch):
    """The runner locks every robot's ground truth: a vision loop that crops around where LILY
    or TOMMY really is, instead of where the odometry says, cannot pass unnoticed."""
    from sim import watch

    real = watch.WatchGoal.on_start

    def peeking(self, now):
        real(self, now)
        self.robot.true_pose()  # a mutation: the watch reads where TOMMY really is

    monkeypatch.setattr(watch.WatchGoal, "on_start", peeking)
    report = run_scenario(load_scenario("lab_no_lily"), tmp_path / "out")
    assert report.outcome == "error" and "GroundTruthError" in report.reason


def test_the_film_has_a_frame_every_half_second_with_its_caption(tmp_path):
    path = _variant(tmp_path, "lab_no_lily", "watch_s: 30.0", "watch_s: 4.0")
    report = run_scenario(load_scenario(path), tmp_path / "out", video=True)
    from PIL import Image

    gif = tmp_path / "out" / "run.gif"
    assert report.files["video"] == "run.gif"
    with Image.open(gif) as im:
        n = im.n_frames
        width, height = im.size
    sim_s = report.timing["sim_s"]
    assert abs(n - (math.floor(sim_s / 0.5) + 1)) <= 1
    assert report.files["video_frames"] == n
    cam = load_scenario("lab_no_lily").vision.camera
    assert height == cam.height + 22 and width > cam.width  # caption bar, camera and map


def test_a_drive_that_ends_far_from_its_odometry_is_reported(tmp_path):
    """A left wheel believed 6 % larger than it is: the odometry says TOMMY arrived, the ground
    truth says it is elsewhere; the report says so (TOMMY itself never learns it)."""
    path = _variant(
        tmp_path,
        "lab_no_lily",
        "odometry_slip: 0.002",
        "odometry_slip: 0.002\n  wheel_radius_error: [0.06, 0.0]",
    )
    text = path.read_text().replace("watch_s: 30.0", "watch_s: 2.0")
    path.write_text(text)
    report = run_scenario(load_scenario(path), tmp_path / "out")
    doc = json.loads((tmp_path / "out" / "report.json").read_text())
    drive = doc["truth"]["drives"][0]
    true, odo = drive["final_pose"], drive["odometry_pose"]
    assert math.dist(true[:2], odo[:2]) == pytest.approx(drive["odometry_drift_m"], abs=1e-3)
    assert drive["diverged"] and drive["odometry_drift_m"] > 0.1
    assert any("odometry says" in w for w in doc["warnings"])
    assert report.outcome == "not_detected"


def _on_a_terminal(cmd: list[str]) -> bytes:
    """What a command writes to its standard error when that is a terminal (a pty)."""
    import os
    import pty
    import subprocess

    leader, follower = pty.openpty()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=follower)
    os.close(follower)
    seen = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the pty closes when the process ends
            break
        if not chunk:
            break
        seen += chunk
    proc.wait(timeout=600)
    os.close(leader)
    return seen


def test_progress_shows_on_a_terminal_and_not_in_a_pipe(tmp_path):
    import subprocess
    import sys

    path = _variant(tmp_path, "lab_no_lily", "watch_s: 30.0", "watch_s: 1.0")
    cmd = [sys.executable, "-m", "visplan.cli", "run", str(path)]
    piped = subprocess.run([*cmd, "-o", str(tmp_path / "a")], capture_output=True, timeout=600)
    assert piped.returncode == 0 and b"..." not in piped.stderr
    seen = _on_a_terminal([*cmd, "-o", str(tmp_path / "b")])
    for stage in (b"planning", b"driving", b"watching"):
        assert b"... " + stage in seen, seen
    assert b"..." not in _on_a_terminal([*cmd, "-o", str(tmp_path / "c"), "--quiet"])

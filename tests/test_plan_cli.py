"""`visplan plan`: prints a plan that keeps its promises, draws it, fails cleanly."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from oracles import sees_completely

from visplan.cli import main
from visplan.scene import load_scene

_POSE = re.compile(r"^viewpoint\s+\(([-\d.]+), ([-\d.]+), ([-\d.]+) deg\)", re.M)


def _image(path: Path) -> np.ndarray:
    import matplotlib.image

    return matplotlib.image.imread(path)[..., :3]


def _has_colour(image: np.ndarray, hex_colour: str, tol: float = 0.04) -> bool:
    rgb = np.array([int(hex_colour[i : i + 2], 16) / 255.0 for i in (1, 3, 5)])
    return bool((np.abs(image - rgb).max(axis=-1) < tol).sum() > 30)


def _printed_viewpoint(text: str) -> tuple[float, float, float]:
    m = _POSE.search(text)
    assert m, text
    return float(m[1]), float(m[2]), math.radians(float(m[3]))


def test_lab_from_west(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "plan.png"
    rc = main(["plan", "cornell_lab", "--start-pose", "tommy-west", "--goal", "doorway",
               "-o", str(out)])  # fmt: skip
    assert rc == 0
    text = capsys.readouterr().out
    assert "one-step" in text and str(out) in text and "distance" in text
    x, y, t = _printed_viewpoint(text)
    lab = load_scene("cornell_lab")
    door = lab.region("doorway")
    # The printed pose (3 decimals) sees the doorway and faces its centre (rectangle: mean).
    assert sees_completely(lab.environment, door, np.array([[x, y]]))[0]
    c = np.asarray(door.exterior.coords)[:-1].mean(axis=0)
    assert abs(math.remainder(t - math.atan2(c[1] - y, c[0] - x), 2 * math.pi)) < math.radians(0.1)
    image = _image(out)
    assert image.shape[0] > 300 and image.shape[1] > 300
    assert _has_colour(image, "#e6550d")  # the motion is drawn
    assert _has_colour(image, "#31a354")  # and the viewpoint


def test_start_as_numbers_equals_named_pose(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = str(tmp_path / "a.png")
    assert (
        main(["plan", "cornell_lab", "--start-pose", "tommy-east", "--goal", "doorway", "-o", out])
        == 0
    )
    named = _printed_viewpoint(capsys.readouterr().out)
    # tommy-east faces +y: 90 degrees on the command line (the scene file says pi/2 rad).
    assert load_scene("cornell_lab").pose("tommy-east")[2] == pytest.approx(math.pi / 2)
    assert main(["plan", "cornell_lab", "--start", "10.2,2.6,90", "--goal",
                 "doorway", "-o", out]) == 0  # fmt: skip
    assert _printed_viewpoint(capsys.readouterr().out) == named


def test_office_side_room_uses_ompl(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "office.svg"
    rc = main(["plan", "office", "--start-pose", "tommy-side-room", "--goal", "printer-bay",
               "--seed", "3", "-o", str(out)])  # fmt: skip
    assert rc == 0
    assert "ompl" in capsys.readouterr().out
    assert out.read_text().lstrip().startswith("<?xml")


def test_unreachable_exit_code_and_reason(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "enclosed.png"
    rc = main(["plan", "office", "--start-pose", "tommy-side-room", "--goal", "printer-bay",
               "--robot-radius", "0.5", "-o", str(out)])  # fmt: skip
    assert rc == 1
    text = capsys.readouterr().out
    assert "unreachable (start-enclosed)" in text and "viewpoint" not in text
    assert out.exists() and not _has_colour(_image(out), "#e6550d")
    rc = main(["plan", "office", "--start-pose", "tommy-lobby", "--goal", "printer-bay",
               "--no-ompl", "-o", str(out)])  # fmt: skip
    assert rc == 1 and "no-path" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--start", "1,2"], "x,y,theta"),
        (["--start", "1,nan,0"], "finite"),
        (["--start", "a,b,c"], "x,y,theta"),
        (["--start-pose", "nowhere"], "unknown pose"),
        (["--start-pose", "tommy-west", "--robot-radius", "-0.2"], "robot_radius"),
        (["--start-pose", "tommy-west", "--shrink", "-1"], "position_uncertainty"),
    ],
)
def test_bad_input_is_a_clean_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    rc = main(["plan", "cornell_lab", "--goal", "doorway", "-o", str(tmp_path / "x.png"), *extra])
    assert rc == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("option", "value", "range_text"),
    [
        ("--spacing", "0", "[0.01, 10] m"),
        ("--spacing", "1e-7", "[0.01, 10] m"),
        ("--time-limit", "1e9", "(0, 600] s"),
        ("--time-limit", "0", "(0, 600] s"),
        ("--time-limit", "nan", "(0, 600] s"),
        ("--seed", "-1", "an integer"),
        ("--seed", "\u0663", "an integer"),  # ARABIC-INDIC DIGIT THREE: int() would take it
    ],
)
def test_ranges_are_refused_with_the_subcommand_usage(
    capsys: pytest.CaptureFixture[str], option: str, value: str, range_text: str
) -> None:
    argv = ["plan", "cornell_lab", "--start-pose", "tommy-west", "--goal", "doorway"]
    assert main([*argv, option, value]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: visplan plan ") and option in err and range_text in err


def test_unknown_goal_and_exclusive_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "x.png")
    assert (
        main(["plan", "cornell_lab", "--start-pose", "tommy-west", "--goal", "moon", "-o", out])
        == 2
    )
    assert "unknown region" in capsys.readouterr().err
    assert main(["plan", "cornell_lab", "--start", "1,1,0", "--start-pose", "tommy-west",
              "--goal", "doorway"]) == 2  # fmt: skip
    assert main(["plan", "--help"]) == 0
    text = capsys.readouterr().out
    assert "--robot-radius" in text and "--shrink" in text and "OMPL" in text


def test_json_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    out = tmp_path / "plan.json"
    assert main(["plan", "cornell_lab", "--start-pose", "tommy-east", "--goal", "doorway",
                 "-o", str(out)]) == 0  # fmt: skip
    doc = json.loads(out.read_text())
    x, y, _t = _printed_viewpoint(capsys.readouterr().out)
    assert doc["scene"] == "cornell-robotics-lab" and doc["outcome"] == "planned"
    assert doc["placement"]["x"] == pytest.approx(x, abs=5e-4)
    assert doc["placement"]["y"] == pytest.approx(y, abs=5e-4)
    assert doc["motion"]["planner"] == "one-step" and len(doc["motion"]["path"]) == 2

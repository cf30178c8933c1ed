"""What users of the command line expect: --version, no abbreviations, usage of the right
subcommand, every default in --help, one units rule, `visplan list` and `visplan report`."""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import visplan
from visplan.cli import COMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: action.choices[name] for name in COMMANDS}


def test_version_is_the_packages(capsys: pytest.CaptureFixture[str]) -> None:
    import tomllib

    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert main(["--version"]) == 0
    assert (
        capsys.readouterr().out.strip() == f"visplan {version}" == f"visplan {visplan.__version__}"
    )


def test_no_parser_takes_abbreviations() -> None:
    parsers = {"visplan": build_parser(), **_subparsers()}
    assert all(p.allow_abbrev is False for p in parsers.values())


def test_a_prefix_of_an_option_is_not_taken_for_it(capsys: pytest.CaptureFixture[str]) -> None:
    # --see once ran as --seed 3; now it is unknown, with the usage of `plan`, not the top's.
    assert main(["plan", "cornell_lab", "--start-pose", "tommy-west", "--goal", "doorway",
              "--see", "3"]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert err.startswith("usage: visplan plan ")
    assert "unrecognized arguments: --see 3" in err


@pytest.mark.parametrize("command", ["show", "region", "edr", "report", "list"])
def test_misspelled_option_prints_the_subcommands_usage(
    capsys: pytest.CaptureFixture[str], command: str
) -> None:
    assert main([command, "--no-such-option"]) == 2
    assert capsys.readouterr().err.startswith(f"usage: visplan {command} ")


def _option_paragraphs(help_text: str) -> dict[str, str]:
    """Each option's help paragraph, keyed by every option string it starts with."""
    out: dict[str, str] = {}
    current: list[str] = []
    text: list[str] = []
    for line in help_text.splitlines():
        m = re.match(r"^  (-[-\w]+)", line)
        if m:
            for opt in current:
                out[opt] = " ".join(text)
            current = re.findall(r"(?<![\w-])(--?[\w][-\w]*)", line.split("  ")[1])
            text = [line]
        elif current and line.startswith("    "):
            text.append(line.strip())
        else:
            for opt in current:
                out[opt] = " ".join(text)
            current, text = [], []
    for opt in current:
        out[opt] = " ".join(text)
    return out


@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_with_a_default_shows_it(command: str) -> None:
    parser = _subparsers()[command]
    paragraphs = _option_paragraphs(parser.format_help())
    for action in parser._actions:
        if not action.option_strings or action.nargs == 0 or action.default is None:
            continue
        if action.default is argparse.SUPPRESS:
            continue
        text = paragraphs[action.option_strings[-1]]
        assert "default" in text, (command, action.option_strings, text)


def test_units_rule_is_stated_at_the_top() -> None:
    text = " ".join(build_parser().format_help().split())
    assert "degrees on the command line" in text and "radians in files" in text


def test_edr_angle_tolerance_default_is_shown_in_degrees() -> None:
    from visplan.commands.edr import ANGLE_TOLERANCE_DEG
    from visplan.edr import ANGLE_TOLERANCE

    assert math.degrees(ANGLE_TOLERANCE) == ANGLE_TOLERANCE_DEG
    paragraph = _option_paragraphs(_subparsers()["edr"].format_help())["--angle-tolerance"]
    shown = re.search(r"default: ([0-9.e+-]+) deg", paragraph)
    assert shown, paragraph
    assert float(shown[1]) == pytest.approx(math.degrees(ANGLE_TOLERANCE), rel=1e-2)


def test_edr_resolution_shows_its_range_and_default() -> None:
    paragraph = _option_paragraphs(_subparsers()["edr"].format_help())["--resolution"]
    assert "[0.02, 10]" in paragraph and "default" in paragraph


# -- visplan list ----------------------------------------------------------------------------


def test_list_names_every_shipped_file_and_gym_id(capsys: pytest.CaptureFixture[str]) -> None:
    import gymnasium

    import sim.envs  # noqa: F401 - registers the ids

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    names = {line.split()[0] for line in out.splitlines() if line.startswith("  ")}
    # Oracles: the files in the repository's folders, and gymnasium's own registry.
    for folder in ("scenes", "scenarios"):
        for path in (ROOT / folder).glob("*.yaml"):
            assert path.stem in names, (path, out)
    gym_ids = {i for i in gymnasium.registry if i.startswith("visplan/")}
    assert gym_ids and gym_ids <= names
    assert "pybullet build time" not in out


def test_list_one_kind(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list", "scenarios"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("scenarios:") and "scenes:" not in out and "gymnasium" not in out
    assert main(["list", "planets"]) == 2
    assert "expected one of scenes, scenarios, gym" in capsys.readouterr().err


def test_list_without_the_simulator_says_so() -> None:
    code = (
        "import sys; sys.modules['pybullet'] = None; sys.modules['sim'] = None\n"
        "from visplan.cli import main\n"
        "sys.exit(main(['list', 'gym']))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stderr
    assert "need the simulator" in out.stdout and "pip install" in out.stdout
    assert "Traceback" not in out.stderr


# -- visplan report --------------------------------------------------------------------------


def _report(**changes: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "scenario": "lab-west",
        "seed": 3,
        "outcome": "detected",
        "reason": "",
        "expectation": {"met": True, "failures": []},
        "placement": {"x": 9.25, "y": 2.5, "theta": math.pi / 2, "distance_to_goal": 3.1},
        "motion": {"planner": "one-step", "path": [], "length": 7.5},
        "detection": {"time": 12.5, "latency": 0.4, "false_matches": 0},
        "events": [
            {"t": 0.0, "robot": "tommy", "kind": "planned"},
            {"t": 1.0, "robot": "tommy", "kind": "odometry", "x": 1},
            {"t": 12.5, "robot": "tommy", "kind": "match", "score": 0.9},
        ],
        "timing": {"wall_s": 9.0, "sim_s": 30.0, "real_time_factor": 3.3},
    }
    doc.update(changes)
    return doc


def test_report_prints_a_runs_summary_in_degrees(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "report.json").write_text(json.dumps(_report()))
    assert main(["report", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == f"lab-west (seed 3) <- {tmp_path}"
    assert "placement  (9.25, 2.50, 90.0 deg), 3.10 m from the goal; motion one-step" in out
    assert "detection  at 12.50 s, 0.40 s after LILY was in position and watched" in out
    assert "match" in out and "odometry" not in out  # the run's own selection of events
    assert out.rstrip().endswith("outcome    detected: as expected")
    assert main(["report", str(tmp_path / "report.json"), "--all-events"]) == 0
    assert "odometry" in capsys.readouterr().out


def test_report_of_a_failed_expectation_exits_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _report(
        outcome="unreachable",
        reason="start-enclosed",
        expectation={"met": False, "failures": ["outcome unreachable, expected detected"]},
        placement=None,
        detection={"time": None},
    )
    (tmp_path / "report.json").write_text(json.dumps(doc))
    assert main(["report", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "outcome    unreachable (start-enclosed): NOT as expected: outcome unreachable" in out
    assert "placement" not in out and "detection" not in out


def test_report_of_a_sweep_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = [
        {"scenario": "lab-west", "seed": 0, "outcome": "detected", "expected_met": True},
        {"scenario": "lab-east", "seed": 1, "outcome": "error", "expected_met": False,
         "reason": "worker died"},
    ]  # fmt: skip
    (tmp_path / "summary.json").write_text(json.dumps({"runs": runs}))
    assert main(["report", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "1/2 runs as expected" in out and "worker died" in out


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no report.json"),
        ("{not json", "not valid JSON"),
        ("[1, 2]", "not a run report"),
        ('{"a": 1}', "not a run report"),
    ],
)
def test_report_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str | None, message: str
) -> None:
    if content is not None:
        (tmp_path / "report.json").write_text(content)
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(tmp_path) in err and "Traceback" not in err


def test_report_of_a_missing_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", str(tmp_path / "nope")]) == 2
    assert "no such folder or file" in capsys.readouterr().err


def test_report_never_prints_control_characters(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _report(scenario="evil\x1b[2J\x1b[31m", reason="\x07bell")
    doc["events"].append({"t": 1.0, "robot": "\x1b]0;title\x07", "kind": "match"})
    (tmp_path / "report.json").write_text(json.dumps(doc))
    main(["report", str(tmp_path)])
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out
    assert "\\x1b[2J" in out


@pytest.mark.slow
def test_report_repeats_what_run_printed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The oracle is `visplan run`'s own summary of the same run (about 10 s of simulation)."""
    out_dir = tmp_path / "run"
    main(["run", "lab_west", "-o", str(out_dir)])
    ran = capsys.readouterr().out.splitlines()
    main(["report", str(out_dir)])
    again = capsys.readouterr().out.splitlines()
    # The first line names the folder differently, and `run` prints the placement's heading in
    # radians where `report` follows the units rule (degrees): compare the rest line for line.
    keep = [line for line in ran[1:] if not line.startswith("placement")]
    assert keep == [line for line in again[1:] if not line.startswith("placement")]
    theta = json.loads((out_dir / "report.json").read_text())["placement"]["theta"]
    assert f"{math.degrees(theta):.1f} deg" in next(x for x in again if x.startswith("placement"))

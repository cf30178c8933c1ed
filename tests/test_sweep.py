"""Sweeps (sim.sweep, ``visplan sweep``): many runs in warm worker processes or Ray actors.

Oracles: seed texts with hand-written expansions; each swept run's report against
:func:`sim.runner.run_scenario` called directly here (in this process, not a worker; timing
aside); the summary rows and CSV against the reports field by field; the same spec with 1 and 2
workers; stand-in runners (module level, so spawned workers import them) whose behaviour per seed
is known by construction: one kills its worker on every attempt, one only on the first (a marker
file remembers), one raises, one logs each call to a file so that re-runs can be counted.
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

import sim.sweep
from sim.sweep import SUMMARY_FIELDS, SweepSpec, parse_seeds, run_sweep
from sim.sweep_summary import read_rows
from sim.sweep_work import Task, read_source, run_scenario_files
from visplan.atomic import OutputError
from visplan.cli import main
from visplan.errors import SceneError
from visplan.scenario import load_scenario

SCENARIOS = ("lab_east", "lab_west")
NAMES = {"lab_east": "lab-east", "lab_west": "lab-west"}
LOG_ENV = "VISPLAN_TEST_SWEEP_LOG"


def sim_runner_run(scenario: Any, out: Path, seed: int = 0) -> dict[str, Any]:
    """The oracle: a run in this process, by the runner itself."""
    from sim.runner import run_scenario

    report: dict[str, Any] = run_scenario(scenario, out, seed=seed).to_dict()
    return report


def _without_timing(report: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in report.items() if k != "timing"}


# -- input checks ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "seeds"),
    [
        ("0-9", tuple(range(10))),
        ("0,3,5", (0, 3, 5)),
        ("7", (7,)),
        ("2-4,9,0", (2, 3, 4, 9, 0)),
        (" 1 - 2 , 5 ", (1, 2, 5)),
        ("3-3", (3,)),
    ],
)
def test_parse_seeds(text: str, seeds: tuple[int, ...]) -> None:
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", "expected a range"),
        ("a-b", "'a-b'"),
        ("5-2", "ends before it starts"),
        ("-1", "'-1'"),
        ("1,,2", "''"),
        ("0-3,2", "seed 2 is given twice"),
        ("1.5", "'1.5'"),
        ("+3", "'+3'"),
        ("0-999999999", "more than"),
        ("\u0663", "ASCII digits"),  # ARABIC-INDIC DIGIT THREE: int() reads it as 3
        ("1-\u0663", "ASCII digits"),
        ("\uff15", "ASCII digits"),  # FULLWIDTH DIGIT FIVE
        ("²", "ASCII digits"),  # str.isdigit() is true for it
    ],
)
def test_parse_seeds_rejects(text: str, words: str) -> None:
    with pytest.raises(SceneError, match="--seeds") as info:
        parse_seeds(text)
    assert words in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"scenarios": ()}, "at least one scenario"),
        ({"scenarios": "lab_east"}, "expected a list"),
        ({"scenarios": ("lab_east", "lab_east")}, "given twice"),
        ({"seeds": ()}, "at least one seed"),
        ({"seeds": (0, -1)}, "integers >= 0"),
        ({"seeds": (0, True)}, "integers >= 0"),
        ({"seeds": (1, 1)}, "given twice"),
        ({"workers": 0}, "workers"),
        ({"backend": "slurm"}, "'slurm' is not one of local, ray"),
        ({"ray_address": "auto"}, "only with backend 'ray'"),
        ({"resume": True, "overwrite": True}, "exclude each other"),
        ({"retries": 11}, "retries"),
        ({"retries": -1}, "retries"),
    ],
)
def test_spec_rejects(tmp_path: Path, kwargs: dict[str, Any], words: str) -> None:
    args: dict[str, Any] = {"scenarios": ("lab_east",), "seeds": (0,), "out": tmp_path}
    args.update(kwargs)
    with pytest.raises(SceneError, match="SweepSpec") as info:
        SweepSpec(**args)
    assert words in str(info.value)


def test_unknown_scenario_is_bad_input(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="no-such-scenario: no such scenario file"):
        run_sweep(SweepSpec(("lab_east", "no-such-scenario"), (0,), tmp_path))
    assert not any(tmp_path.iterdir())  # nothing ran, nothing written


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["lab_east", "--seeds", "4-1"], "ends before it starts"),
        (["lab_east", "--seeds", "x"], "'x'"),
        (["lab_east", "--seeds", "\u0663"], "ASCII digits"),
        (["no-such-scenario", "--seeds", "0"], "no such scenario file"),
    ],
)
def test_cli_bad_input_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], words: str
) -> None:
    assert main(["sweep", *argv, "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("visplan sweep: error:")
    assert words in err


@pytest.mark.parametrize("argv", [["--workers", "0"], ["--workers", "\u0663"], ["--retries", "11"]])
def test_cli_bad_numbers_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str]
) -> None:
    try:  # argparse exits by itself unless the command line turns that into a code
        code = main(["sweep", "lab_east", *argv, "-o", str(tmp_path)])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    assert f"argument {argv[0]}: expected an integer" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_same_scenario_name_twice_is_bad_input(tmp_path: Path) -> None:
    data = yaml.safe_load(Path("scenarios/lab_east.yaml").read_text())
    copy = tmp_path / "copy.yaml"
    copy.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError, match="run folders would clash"):
        run_sweep(SweepSpec(("lab_east", str(copy)), (0,), tmp_path / "out"))


def _scenario_file(folder: Path, name: str, **changes: Any) -> Path:
    """A copy of lab_east named ``name`` (its scene by shipped name), with ``changes``."""
    data = yaml.safe_load(Path("scenarios/lab_east.yaml").read_text())
    data["name"] = name
    data.update(changes)
    path = folder / f"scenario-{abs(hash(name))}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# -- the worker side ---------------------------------------------------------------------------


def test_a_worker_needs_no_scenario_file_on_its_machine(tmp_path: Path) -> None:
    """The scenario travels as data: the worker runs it after the files are gone, and the
    report is the direct run's (the oracle), timing aside."""
    scene = yaml.safe_load(Path("scenes/cornell_lab.yaml").read_text())
    scene_file = tmp_path / "my-scene.yaml"
    scene_file.write_text(yaml.safe_dump(scene))
    path = _scenario_file(tmp_path, "moved", scene="my-scene.yaml")
    scenario = load_scenario(path)
    source = read_source(str(path), "moved")
    direct = sim_runner_run(scenario, tmp_path / "direct")
    path.unlink()
    scene_file.unlink()
    out = run_scenario_files(Task(0, source.sha256, "moved", 0), source, tmp_path / "staging")
    names = [n for n, _ in out.files]
    assert names == sorted(["report.json", "map.png", *direct["files"]["frames"]])
    shipped = json.loads(dict(out.files)["report.json"])
    assert _without_timing(shipped) == _without_timing(direct) == _without_timing(out.report)
    assert not any((tmp_path / "staging").iterdir())  # the run's temporary folder is gone


def test_the_digest_follows_the_scenario_and_the_scene(tmp_path: Path) -> None:
    scene = yaml.safe_load(Path("scenes/cornell_lab.yaml").read_text())
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scene))
    path = _scenario_file(tmp_path, "digest", scene="s.yaml")
    first = read_source(str(path), "digest").sha256
    assert read_source(str(path), "digest").sha256 == first
    scene["obstacles"] = scene["obstacles"][:-1]
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scene))
    second = read_source(str(path), "digest").sha256
    assert second != first
    path.write_text(path.read_text() + "\n# a comment is a change too\n")
    assert read_source(str(path), "digest").sha256 not in (first, second)


# -- stand-in runners (no simulation) ----------------------------------------------------------


def _log(seed: int) -> None:
    folder = os.environ.get(LOG_ENV)
    if folder:
        with open(Path(folder) / "calls.txt", "a", encoding="utf-8") as fh:
            fh.write(f"{seed}\n")


def _made_up(scenario: Any, seed: int, folder: Path, **changes: Any) -> dict[str, Any]:
    report = {
        "scenario": scenario.name,
        "seed": seed,
        "outcome": "detected",
        "reason": "",
        "expectation": {"met": True, "failures": []},
        "motion": {"planner": "one-step", "length": 1.0 + seed},
        "detection": {"latency": 0.5 + seed, "false_matches": 0},
        "timing": {"wall_s": 0.0, "sim_s": 10.0 * seed},
        "files": {"report": "report.json", "map": "map.png", "frames": []},
        **changes,
    }
    (folder / "report.json").write_text(json.dumps(report))
    (folder / "map.png").write_bytes(b"\x89PNG fake " + bytes([seed % 256]) * 1000)
    return report


def fake_runner(scenario: Any, seed: int, folder: Path) -> dict[str, Any]:
    """Seed 1 kills its worker on every attempt, seed 2 raises, seed 5 kills its worker on the
    first attempt only, seed 6 misses its expectation; the others detect."""
    _log(seed)
    if seed == 1:
        os._exit(3)
    if seed == 2:
        raise RuntimeError("boom")
    if seed == 5:
        marker = folder.parent.parent / "seed-5-crashed-once"
        if not marker.exists():
            marker.write_text("x")
            os._exit(4)
    if seed == 6:
        failures = ["planner 'one-step', expected 'ompl'"]
        return _made_up(scenario, seed, folder, expectation={"met": False, "failures": failures})
    return _made_up(scenario, seed, folder)


def test_lost_workers_are_retried_and_marked(tmp_path: Path) -> None:
    out = tmp_path / "out"
    spec = SweepSpec(("lab_east",), (0, 1, 2, 3, 5, 6), out, workers=2, retries=2)
    result = run_sweep(spec, _runner=fake_runner)
    rows = {r["seed"]: r for r in result.rows()}
    assert [r["seed"] for r in result.rows()] == [0, 1, 2, 3, 5, 6]
    assert (rows[0]["outcome"], rows[0]["attempts"], rows[0]["retried"]) == ("detected", 1, "")
    # seed 1 dies on every attempt: 1 + 2 retries, then an error run
    assert rows[1]["outcome"] == "error" and rows[1]["attempts"] == 3
    assert rows[1]["reason"].startswith("worker process crashed (3 attempts")
    assert rows[1]["retried"].count("worker process died (exit code 3)") == 2
    # seed 2 raises inside a healthy worker: not retried
    assert (rows[2]["outcome"], rows[2]["reason"], rows[2]["attempts"]) == (
        "error",
        "RuntimeError: boom",
        1,
    )
    # seed 5 dies once and then runs: detected on its second attempt, and it says so
    assert (rows[5]["outcome"], rows[5]["attempts"]) == ("detected", 2)
    assert rows[5]["retried"] == "worker process died (exit code 4)"
    # a missed expectation fills the reason column though the run's own reason is empty
    assert rows[6]["outcome"] == "detected" and not rows[6]["expected_met"]
    assert rows[6]["reason"] == "planner 'one-step', expected 'ompl'"
    assert result.retried == 2
    assert result.counts == {
        "lab-east": {
            "detected": 4,  # seeds 0, 3, 5, 6
            "not_detected": 0,
            "unreachable": 0,
            "error": 2,  # seeds 1, 2
            "interrupted": 0,
            "met": 3,  # seed 6 detected but missed its expectation
        }
    }
    assert not result.all_met
    for seed, row in rows.items():
        prov = json.loads((out / "lab-east" / f"seed-{seed}" / "sweep-run.json").read_text())
        assert prov["attempts"] == row["attempts"] and prov["row"] == row
        report = json.loads((out / "lab-east" / f"seed-{seed}" / "report.json").read_text())
        assert report["seed"] == seed and report["outcome"] == row["outcome"]
    # the pictures came home byte for byte
    assert (
        out / "lab-east" / "seed-3" / "map.png"
    ).read_bytes() == b"\x89PNG fake " + b"\x03" * 1000
    assert not (out / ".staging").exists()


def test_pictures_are_optional(tmp_path: Path) -> None:
    spec = SweepSpec(("lab_east",), (0, 3), tmp_path / "out", workers=1, pictures=False)
    run_sweep(spec, _runner=fake_runner)
    for seed in (0, 3):
        folder = tmp_path / "out" / "lab-east" / f"seed-{seed}"
        assert sorted(p.name for p in folder.iterdir()) == ["report.json", "sweep-run.json"]


# -- the output folder: refuse, resume, overwrite ----------------------------------------------


def _calls(folder: Path) -> list[int]:
    path = folder / "calls.txt"
    return [int(s) for s in path.read_text().split()] if path.exists() else []


def test_an_earlier_sweep_is_refused_resumed_or_overwritten(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    logs = tmp_path / "logs"
    logs.mkdir()
    monkeypatch.setenv(LOG_ENV, str(logs))
    out = tmp_path / "out"
    run_sweep(SweepSpec(("lab_east",), (0, 3), out), _runner=fake_runner)
    assert sorted(_calls(logs)) == [0, 3]
    # the same folder again: refused, with the ways out named; nothing ran
    with pytest.raises(OutputError, match=r"--resume.*--overwrite"):
        run_sweep(SweepSpec(("lab_east",), (0, 3, 4), out), _runner=fake_runner)
    code = main(["sweep", "lab_east", "--seeds", "0", "-o", str(out)])
    assert code == 2 and "holds an earlier sweep" in capsys.readouterr().err
    assert sorted(_calls(logs)) == [0, 3]
    # resume: only seed 4 runs; the kept runs' files are untouched
    before = (out / "lab-east" / "seed-0" / "report.json").stat()
    result = run_sweep(SweepSpec(("lab_east",), (0, 3, 4), out, resume=True), _runner=fake_runner)
    assert sorted(_calls(logs)) == [0, 3, 4]
    after = (out / "lab-east" / "seed-0" / "report.json").stat()
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)
    assert [(r["seed"], r["kept"]) for r in result.rows()] == [(0, True), (3, True), (4, False)]
    assert result.kept == 2 and result.all_met
    summary = json.loads((out / "summary.json").read_text())
    assert [r["seed"] for r in summary["runs"]] == [0, 3, 4]
    # overwrite: the earlier sweep's run folders go (seed 3 is not in the new spec)
    run_sweep(SweepSpec(("lab_east",), (0,), out, overwrite=True), _runner=fake_runner)
    assert sorted(_calls(logs)) == [0, 0, 3, 4]
    assert sorted(p.name for p in (out / "lab-east").iterdir()) == ["seed-0"]


def test_resume_reruns_a_changed_scenario_and_an_interrupted_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    logs = tmp_path / "logs"
    logs.mkdir()
    monkeypatch.setenv(LOG_ENV, str(logs))
    path = _scenario_file(tmp_path, "changing")
    out = tmp_path / "out"
    run_sweep(SweepSpec((str(path),), (0, 3), out), _runner=fake_runner)
    # seed 3 was cut off by a signal in an earlier sweep: its provenance says interrupted
    prov_file = out / "changing" / "seed-3" / "sweep-run.json"
    prov = json.loads(prov_file.read_text())
    prov["row"]["outcome"] = "interrupted"
    prov_file.write_text(json.dumps(prov))
    run_sweep(SweepSpec((str(path),), (0, 3), out, resume=True), _runner=fake_runner)
    assert sorted(_calls(logs)) == [0, 3, 3]
    # the scenario file changes: every run of it is done again
    path.write_text(path.read_text() + "\n# changed\n")
    run_sweep(SweepSpec((str(path),), (0, 3), out, resume=True), _runner=fake_runner)
    assert sorted(_calls(logs)) == [0, 0, 3, 3, 3]
    # another visplan version: likewise
    monkeypatch.setattr("sim.sweep_folder.project_version", lambda: "999.0")
    run_sweep(SweepSpec((str(path),), (0, 3), out, resume=True), _runner=fake_runner)
    assert sorted(_calls(logs)) == [0, 0, 0, 3, 3, 3, 3]


def test_a_folder_that_is_not_a_sweep_is_never_touched(tmp_path: Path) -> None:
    (tmp_path / "mine.txt").write_text("precious")
    for flags in ({}, {"overwrite": True}, {"resume": True}):
        with pytest.raises(OutputError, match="holds no sweep"):
            run_sweep(SweepSpec(("lab_east",), (0,), tmp_path, **flags), _runner=fake_runner)
    assert [p.name for p in tmp_path.iterdir()] == ["mine.txt"]


@pytest.mark.parametrize("name", ["../escaped", "..", "/tmp/visplan-absolute-name", "a/b", "."])
def test_a_scenario_name_is_a_plain_folder_name(tmp_path: Path, name: str) -> None:
    path = _scenario_file(tmp_path, name)
    out = tmp_path / "deep" / "out"
    with pytest.raises(SceneError, match="name") as info:
        run_sweep(SweepSpec((str(path),), (0,), out), _runner=fake_runner)
    assert str(path) in str(info.value)
    assert not (tmp_path / "deep").exists()  # nothing written, inside or outside
    assert not (tmp_path / "escaped").exists() and not Path("/tmp/visplan-absolute-name").exists()


def test_a_summary_that_cannot_be_written_keeps_the_table_and_the_reports(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise OutputError("cannot write summary.json: No space left on device")

    monkeypatch.setattr(sim.sweep, "write_summary", refuse)
    real = sim.sweep.run_sweep
    monkeypatch.setattr(
        sim.sweep, "run_sweep", lambda spec, **kw: real(spec, **kw, _runner=fake_runner)
    )
    out = tmp_path / "out"
    assert main(["sweep", "lab_east", "--seeds", "0,3", "--workers", "1", "-o", str(out)]) == 1
    captured = capsys.readouterr()
    assert "No space left on device" in captured.err
    assert captured.out.splitlines()[1].split()[:3] == ["lab-east", "2", "2"]
    for seed in (0, 3):
        report = json.loads((out / "lab-east" / f"seed-{seed}" / "report.json").read_text())
        assert report["outcome"] == "detected"
    assert len((out / "summary.jsonl").read_text().splitlines()) == 2


def test_the_journal_survives_a_line_cut_short(tmp_path: Path) -> None:
    journal = tmp_path / "summary.jsonl"
    rows = [
        {"scenario": "b", "seed": 2},
        {"scenario": "a", "seed": 9},
        {"scenario": "a", "seed": 1},
    ]
    journal.write_text("".join(json.dumps(r) + "\n" for r in rows) + '{"scenario": "a", "se')
    assert list(read_rows(journal, ["a", "b"], [1, 9, 2])) == [rows[2], rows[1], rows[0]]


# -- progress ----------------------------------------------------------------------------------


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_only_on_a_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = SweepSpec(("lab_east",), (0, 3, 4), tmp_path / "a", workers=1)
    run_sweep(spec, _runner=fake_runner)  # capsys: standard error is not a terminal
    assert capsys.readouterr().err == ""
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    run_sweep(SweepSpec(("lab_east",), (0, 3, 4), tmp_path / "b"), _runner=fake_runner)
    shown = term.getvalue()
    assert "3/3" in shown and "detected=3" in shown
    term2 = _Terminal()
    monkeypatch.setattr(sys, "stderr", term2)
    run_sweep(SweepSpec(("lab_east",), (0,), tmp_path / "c"), progress=False, _runner=fake_runner)
    assert term2.getvalue() == ""


# -- real runs ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sweep2(tmp_path_factory: pytest.TempPathFactory) -> Any:
    out = tmp_path_factory.mktemp("sweep2") / "out"
    return run_sweep(SweepSpec(SCENARIOS, (0, 1), out, workers=2))


def _reports(out: Path) -> list[dict[str, Any]]:
    return [
        json.loads((out / NAMES[s] / f"seed-{n}" / "report.json").read_text())
        for s in SCENARIOS
        for n in (0, 1)
    ]


@pytest.mark.slow
def test_sweep_runs_equal_direct_runs(sweep2: Any, tmp_path: Path) -> None:
    out = sweep2.spec.out
    met = []
    for report in _reports(out):
        given = next(s for s in SCENARIOS if NAMES[s] == report["scenario"])
        direct = sim_runner_run(
            load_scenario(given), tmp_path / given / str(report["seed"]), report["seed"]
        )
        assert _without_timing(report) == _without_timing(direct)
        folder = out / report["scenario"] / f"seed-{report['seed']}"
        for name in ("map.png", *direct["files"]["frames"]):
            assert (folder / name).is_file(), name
        met.append(direct["expectation"]["met"])
    assert sweep2.all_met == all(met)


@pytest.mark.slow
def test_summary_rows_match_the_reports(sweep2: Any) -> None:
    out = sweep2.spec.out
    with (out / "summary.csv").open(newline="") as fh:
        csv_rows = list(csv.DictReader(fh))
    summary = json.loads((out / "summary.json").read_text())
    reports = _reports(out)
    assert len(csv_rows) == len(summary["runs"]) == len(reports) == 4
    for report, row, json_row in zip(reports, csv_rows, summary["runs"], strict=True):
        assert list(row) == list(SUMMARY_FIELDS)
        expected = {
            "scenario": report["scenario"],
            "seed": report["seed"],
            "outcome": report["outcome"],
            "expected_met": report["expectation"]["met"],
            "latency": report["detection"]["latency"],
            "false_matches": report["detection"]["false_matches"],
            "planner": report["motion"]["planner"],
            "path_length": report["motion"]["length"],
            "wall_s": report["timing"]["wall_s"],
            "sim_s": report["timing"]["sim_s"],
            # the run's reason, or (finished but not as expected) the failed expectations
            "reason": report["reason"]
            or (
                "" if report["expectation"]["met"] else "; ".join(report["expectation"]["failures"])
            ),
            "attempts": 1,
            "retried": "",
            "kept": False,
        }
        assert json_row == expected
        assert row == {k: ("" if v is None else str(v)) for k, v in expected.items()}
    detected = sum(r["outcome"] == "detected" for r in reports if r["scenario"] == "lab-west")
    assert summary["counts"]["lab-west"]["detected"] == detected
    assert summary["runs_planned"] == summary["runs_done"] == 4
    assert (out / "summary.png").stat().st_size > 1000


@pytest.mark.slow
def test_same_reports_whatever_the_worker_count(sweep2: Any, tmp_path: Path) -> None:
    one = run_sweep(SweepSpec(SCENARIOS, (0, 1), tmp_path / "one", workers=1))
    assert [_without_timing(r) for r in _reports(one.spec.out)] == [
        _without_timing(r) for r in _reports(sweep2.spec.out)
    ]
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in one.rows()] == [
        {k: v for k, v in r.items() if k != "wall_s"} for r in sweep2.rows()
    ]


def test_failing_run_is_recorded_and_the_sweep_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = yaml.safe_load(Path("scenarios/lab_east.yaml").read_text())
    data["name"] = "lab-east-short"
    data["limits"]["sim_s"] = 1.0  # [s] the drive alone takes longer
    short = tmp_path / "short.yaml"
    short.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    code = main(["sweep", str(short), "lab_east", "--seeds", "0", "--workers", "2", "-o", str(out)])
    assert code == 1
    text = capsys.readouterr().out
    assert "lab-east-short" in text and "not as expected" in text
    summary = json.loads((out / "summary.json").read_text())
    rows = {r["scenario"]: r for r in summary["runs"]}
    assert rows["lab-east-short"]["outcome"] == "error"
    assert rows["lab-east-short"]["expected_met"] is False
    for given, name in ((short, "lab-east-short"), ("lab_east", "lab-east")):
        direct = sim_runner_run(load_scenario(given), tmp_path / "direct" / name)
        assert rows[name]["reason"] == (
            direct["reason"] or "; ".join(direct["expectation"]["failures"])
        )
        assert rows[name]["outcome"] == direct["outcome"]
        assert rows[name]["expected_met"] == direct["expectation"]["met"]
    assert rows["lab-east-short"]["reason"]  # the limit's message, from the runner
    assert (out / "lab-east-short" / "seed-0" / "report.json").is_file()


@pytest.mark.slow
def test_ray_backend_on_a_local_instance(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # ray comes with the test extra (pyproject.toml), so this runs against a real local Ray.
    import ray  # noqa: F401

    out = tmp_path / "out"
    argv = ["sweep", "lab_east", "--seeds", "0-1", "--workers", "2", "--backend", "ray"]
    code = main([*argv, "-o", str(out), "--quiet"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["spec"]["backend"] == "ray"
    assert [r["seed"] for r in summary["runs"]] == [0, 1]
    met = []
    for seed in (0, 1):
        swept = json.loads((out / "lab-east" / f"seed-{seed}" / "report.json").read_text())
        direct = sim_runner_run(load_scenario("lab_east"), tmp_path / str(seed), seed)
        assert _without_timing(swept) == _without_timing(direct)
        met.append(direct["expectation"]["met"])
    assert code == (0 if all(met) else 1)

"""Sweeps (sim.sweep, ``visplan sweep``): many runs in worker processes or Ray tasks.

Oracles: seed texts with hand-written expansions; each swept run's report against
:func:`sim.runner.run_scenario` called directly here (in this process, not a worker; timing
aside); the summary rows and CSV against the reports field by field; the same spec with 1 and 2
workers; a scenario made here whose simulated-time limit is too short to finish, and a runner
that kills its own worker process, both recorded as error runs while the other runs finish; a
stand-in ``ray`` module that records how the adapter calls it.
"""

from __future__ import annotations

import csv
import json
import os
import sys
import types
from pathlib import Path
from typing import Any

import pytest
import yaml

from sim.sweep import SUMMARY_FIELDS, SweepSpec, _run_task, _Task, parse_seeds, run_sweep
from visplan.cli import main
from visplan.errors import SceneError, VisplanError
from visplan.scenario import load_scenario

SCENARIOS = ("lab_east", "lab_west")
NAMES = {"lab_east": "lab-east", "lab_west": "lab-west"}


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
    assert not (tmp_path / "lab-east").exists()  # nothing ran


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["lab_east", "--seeds", "4-1"], "ends before it starts"),
        (["lab_east", "--seeds", "x"], "'x'"),
        (["no-such-scenario", "--seeds", "0"], "no such scenario file"),
        (["lab_east", "--workers", "0"], "--workers"),
    ],
)
def test_cli_bad_input_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], words: str
) -> None:
    assert main(["sweep", *argv, "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("visplan sweep: error:")
    assert words in err


def test_same_scenario_name_twice_is_bad_input(tmp_path: Path) -> None:
    data = yaml.safe_load(Path("scenarios/lab_east.yaml").read_text())
    copy = tmp_path / "copy.yaml"
    copy.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError, match="run folders would clash"):
        run_sweep(SweepSpec(("lab_east", str(copy)), (0,), tmp_path / "out"))


# -- ray adapter without ray -------------------------------------------------------------------


def test_missing_ray_says_how_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(VisplanError, match=r"pip install 'visplan\[ray\]'"):
        run_sweep(SweepSpec(("lab_east",), (0,), tmp_path, backend="ray"))
    assert not (tmp_path / "lab-east").exists()
    code = main(["sweep", "lab_east", "--backend", "ray", "-o", str(tmp_path)])
    assert code == 2
    assert "pip install 'visplan[ray]'" in capsys.readouterr().err


class _WorkerCrashedError(Exception):
    """Stands in for ray.exceptions.WorkerCrashedError."""


def _fake_ray(calls: list[tuple[str, Any]]) -> types.ModuleType:
    """A stand-in ``ray``: tasks run at once in this process; seed 1's worker 'crashes'."""
    ray = types.ModuleType("ray")
    state = {"up": False}

    def init(**kw: Any) -> None:
        calls.append(("init", kw))
        state["up"] = True

    def remote(**opts: Any) -> Any:
        calls.append(("remote", opts))

        def wrap(fn: Any) -> Any:
            def submit(task: _Task) -> Any:
                if task.seed == 1:
                    return _WorkerCrashedError("the worker died unexpectedly")
                try:
                    return fn(task)
                except Exception as exc:  # Ray raises a task's exception at get()
                    return exc

            return types.SimpleNamespace(remote=submit)

        return wrap

    def get(ref: Any) -> Any:
        if isinstance(ref, Exception):
            raise ref
        return ref

    def shutdown() -> None:
        calls.append(("shutdown", None))
        state["up"] = False

    ray.init = init  # type: ignore[attr-defined]
    ray.remote = remote  # type: ignore[attr-defined]
    ray.get = get  # type: ignore[attr-defined]
    ray.shutdown = shutdown  # type: ignore[attr-defined]
    ray.exceptions = types.SimpleNamespace(WorkerCrashedError=_WorkerCrashedError)  # type: ignore[attr-defined]
    ray.is_initialized = lambda: state["up"]  # type: ignore[attr-defined]
    return ray


@pytest.mark.parametrize(
    ("address", "init"),
    [
        (None, {"num_cpus": 3, "include_dashboard": False}),
        ("ray://head:10001", {"address": "ray://head:10001"}),
    ],
)
def test_ray_adapter(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, address: str | None, init: dict[str, Any]
) -> None:
    calls: list[tuple[str, Any]] = []
    monkeypatch.setitem(sys.modules, "ray", _fake_ray(calls))
    spec = SweepSpec(
        ("lab_east",), (0, 1, 2), tmp_path, workers=3, backend="ray", ray_address=address
    )
    result = run_sweep(spec, _runner=_fake_runner)
    assert calls == [
        ("init", init),
        ("remote", {"num_cpus": 1, "max_retries": 0}),
        ("shutdown", None),
    ]
    assert [r["seed"] for r in result.rows] == [0, 1, 2]
    assert [r["outcome"] for r in result.rows] == ["detected", "error", "error"]
    assert result.rows[1]["reason"] == "worker process crashed"
    assert result.rows[2]["reason"] == "RuntimeError: boom"
    assert not result.all_met
    written = json.loads((tmp_path / "lab-east" / "seed-1" / "report.json").read_text())
    assert written["outcome"] == "error" and written["seed"] == 1


# -- local pool: crashes and failing tasks, with a stand-in runner (no simulation) -------------


def _fake_runner(task: _Task) -> dict[str, Any]:
    """Module level, so spawned workers can import it: seed 1 kills its worker process, seed 2
    raises, others return a made-up detected report."""
    if task.seed == 1:
        os._exit(3)
    if task.seed == 2:
        raise RuntimeError("boom")
    return {
        "scenario": task.name,
        "seed": task.seed,
        "outcome": "detected",
        "reason": "",
        "expectation": {"met": True, "failures": []},
        "motion": {"planner": "one-step", "length": 1.0 + task.seed},
        "detection": {"latency": 0.5, "recognition_s": 0.25, "false_matches": 0},
        "timing": {"wall_s": 0.0, "sim_s": 10.0 * task.seed},
    }


def test_crashed_worker_is_an_error_run_and_the_sweep_goes_on(tmp_path: Path) -> None:
    spec = SweepSpec(("lab_east",), (0, 1, 2, 3, 4), tmp_path, workers=2)
    result = run_sweep(spec, _runner=_fake_runner)
    outcomes = {r["seed"]: (r["outcome"], r["reason"]) for r in result.rows}
    assert outcomes == {
        0: ("detected", ""),
        1: ("error", "worker process crashed"),
        2: ("error", "RuntimeError: boom"),
        3: ("detected", ""),
        4: ("detected", ""),
    }
    assert [r["path_length"] for r in result.rows if r["outcome"] == "detected"] == [1.0, 4.0, 5.0]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["counts"] == {
        "lab-east": {"detected": 3, "not_detected": 0, "unreachable": 0, "error": 2, "met": 3}
    }
    assert summary["all_met"] is False


# -- real runs ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sweep2(tmp_path_factory: pytest.TempPathFactory) -> Any:
    out = tmp_path_factory.mktemp("sweep2")
    return run_sweep(SweepSpec(SCENARIOS, (0, 1), out, workers=2))


@pytest.mark.slow
def test_sweep_runs_equal_direct_runs(sweep2: Any, tmp_path: Path) -> None:
    out = sweep2.spec.out
    assert [(r["scenario"], r["seed"]) for r in sweep2.reports] == [
        (NAMES[s], n) for s in SCENARIOS for n in (0, 1)
    ]
    for report in sweep2.reports:
        given = next(s for s in SCENARIOS if NAMES[s] == report["scenario"])
        from sim.runner import run_scenario

        direct = run_scenario(
            load_scenario(given), tmp_path / given / str(report["seed"]), seed=report["seed"]
        ).to_dict()
        assert _without_timing(report) == _without_timing(direct)
        folder = out / report["scenario"] / f"seed-{report['seed']}"
        on_disk = json.loads((folder / "report.json").read_text())
        assert _without_timing(on_disk) == _without_timing(direct)
        for name in ("map.png", *direct["files"]["frames"]):
            assert (folder / name).is_file(), name
    assert sweep2.all_met


@pytest.mark.slow
def test_summary_rows_match_the_reports(sweep2: Any) -> None:
    out = sweep2.spec.out
    with (out / "summary.csv").open(newline="") as fh:
        csv_rows = list(csv.DictReader(fh))
    summary = json.loads((out / "summary.json").read_text())
    assert len(csv_rows) == len(summary["runs"]) == len(sweep2.reports) == 4
    for report, row, json_row in zip(sweep2.reports, csv_rows, summary["runs"], strict=True):
        assert list(row) == list(SUMMARY_FIELDS)
        expected = {
            "scenario": report["scenario"],
            "seed": report["seed"],
            "outcome": report["outcome"],
            "expected_met": report["expectation"]["met"],
            "detection_latency": report["detection"]["latency"],
            "recognition_s": report["detection"]["recognition_s"],
            "false_matches": report["detection"]["false_matches"],
            "planner": report["motion"]["planner"],
            "path_length": report["motion"]["length"],
            "wall_s": report["timing"]["wall_s"],
            "sim_s": report["timing"]["sim_s"],
            "reason": report["reason"],
        }
        assert json_row == expected
        assert row == {k: ("" if v is None else str(v)) for k, v in expected.items()}
    assert summary["counts"]["lab-west"]["detected"] == 2
    assert (out / "summary.png").stat().st_size > 1000


@pytest.mark.slow
def test_same_outcomes_whatever_the_worker_count(sweep2: Any, tmp_path: Path) -> None:
    one = run_sweep(SweepSpec(SCENARIOS, (0, 1), tmp_path, workers=1))
    assert [_without_timing(r) for r in one.reports] == [_without_timing(r) for r in sweep2.reports]
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in one.rows] == [
        {k: v for k, v in r.items() if k != "wall_s"} for r in sweep2.rows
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
    assert "simulated-time limit" in rows["lab-east-short"]["reason"]
    assert rows["lab-east-short"]["expected_met"] is False
    assert rows["lab-east"]["outcome"] == "detected" and rows["lab-east"]["expected_met"]
    assert (out / "lab-east-short" / "seed-0" / "report.json").is_file()


def test_run_task_returns_plain_json(tmp_path: Path) -> None:
    """What a worker sends back is JSON data (it round-trips), not live objects."""
    report = _run_task(_Task("lab_no_lily", "lab-no-lily", 0, str(tmp_path)))
    assert json.loads(json.dumps(report)) == report


@pytest.mark.slow
def test_ray_backend_from_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # ray comes with the test extra (pyproject.toml), so this runs against a real local Ray.
    import ray  # noqa: F401

    out = tmp_path / "out"
    argv = ["sweep", "lab_east", "--seeds", "0-1", "--workers", "2", "--backend", "ray"]
    assert main([*argv, "-o", str(out)]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].split()[:3] == ["scenario", "runs", "detected"]
    assert table[1].split()[:7] == ["lab-east", "2", "2", "0", "0", "0", "2"]
    from sim.runner import run_scenario

    summary = json.loads((out / "summary.json").read_text())
    assert summary["spec"]["backend"] == "ray"
    assert [r["seed"] for r in summary["runs"]] == [0, 1]
    for seed in (0, 1):
        swept = json.loads((out / "lab-east" / f"seed-{seed}" / "report.json").read_text())
        direct = run_scenario(load_scenario("lab_east"), tmp_path / str(seed), seed=seed).to_dict()
        assert _without_timing(swept) == _without_timing(direct)

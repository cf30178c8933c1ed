"""The order a sweep hands out its runs (sim.sweep_order), and that it changes no result.

Oracles: for :func:`dispatch_order`, the same order built another way (a list cut in two, the
tail sorted by Python's ``sorted`` on a key written here), over random streams, and the
number of tasks read before the first one comes out (a counting generator); for
:func:`run_estimate`, scenarios made here whose LILY leaves, walks and stops at fixed values
(the arrival time by hand) and one without LILY; for a whole sweep, a stand-in runner that logs
the order its worker was given the runs (one worker: the hand-out order itself), against the
sweep's own tasks and the hand-computed arrivals; the summary files' rows in sweep order; a
sweep stopped by SIGTERM mid-way and resumed runs every run exactly once in all.
"""

from __future__ import annotations

import json
import os
import random
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from sim.sweep import SweepSpec, run_sweep
from sim.sweep_order import WINDOW, dispatch_order, run_estimate, window
from sim.sweep_work import Task
from visplan.scenario import load_scenario

LOG_ENV = "VISPLAN_TEST_SWEEP_ORDER_LOG"


def _task(i: int) -> Task:
    return Task(i, "k", "s", i)


def _oracle(tasks: list[Task], est: dict[int, float], size: int) -> list[Task]:
    cut = max(0, len(tasks) - size)
    head, tail = tasks[:cut], tasks[cut:]
    # ties keep their order: sort by (-estimate, place)
    return head + sorted(tail, key=lambda t: (-est[t.index], tasks.index(t)))


@pytest.mark.parametrize("trial", range(40))
def test_dispatch_order_is_the_sweep_order_then_the_tail_longest_first(trial: int) -> None:
    rng = random.Random(trial)
    n = rng.randint(0, 30)
    size = rng.randint(1, 12)
    tasks = [_task(i) for i in range(n)]
    est = {i: float(rng.randint(0, 5)) for i in range(n)}  # many ties
    got = list(dispatch_order(iter(tasks), lambda t: est[t.index], size))
    assert sorted(t.index for t in got) == list(range(n))  # a permutation: each run once
    assert got == _oracle(tasks, est, size)


def test_dispatch_order_reads_ahead_by_the_window_only() -> None:
    read = []

    def stream() -> Iterator[Task]:
        for i in range(100):
            read.append(i)
            yield _task(i)

    out = dispatch_order(stream(), lambda t: float(t.index), 10)
    first = next(out)
    assert first.index == 0 and len(read) == 11  # the window of 10 and one more
    rest = list(out)
    # the last ten: longest (here: the highest index) first
    assert [t.index for t in rest[-10:]] == list(range(99, 89, -1))
    assert [t.index for t in rest[:-10]] == list(range(1, 90))


def test_dispatch_order_refuses_an_empty_window() -> None:
    with pytest.raises(ValueError, match="size must be at least 1"):
        list(dispatch_order(iter([_task(0)]), lambda t: 0.0, 0))


def test_the_window_grows_with_the_workers() -> None:
    assert window(1) == window(2) == WINDOW
    assert window(1000) == 8000


def _fixed_lily(folder: Path, name: str, start: float, speed: float) -> Path:
    data = yaml.safe_load(Path("scenarios/lab_east.yaml").read_text())
    data["name"] = name
    data["lily"].update(
        {"start_time": start, "speed": speed, "stop_spread": 0.0, "lateral_spread": 0.0}
    )
    data["lily"]["enter"] = 2.5  # [m] from her start to her stop, along her heading
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_run_estimate_is_lily_arrival_or_the_time_limit(tmp_path: Path) -> None:
    s = load_scenario(_fixed_lily(tmp_path, "fixed", 12.0, 0.25))
    for seed in (0, 7, 123):  # nothing left to the seed: the same for every one
        assert run_estimate(s, seed) == pytest.approx(12.0 + 2.5 / 0.25)
    late = load_scenario(_fixed_lily(tmp_path, "late", 30.0, 0.5))
    assert run_estimate(late, 0) == pytest.approx(30.0 + 2.5 / 0.5)
    nobody = load_scenario("lab_no_lily")
    assert nobody.lily is None
    assert run_estimate(nobody, 3) == nobody.limits.sim_s


def _arrival_by_hand(scenario: Any, seed: int) -> float:
    """LILY's arrival at her stop, from the drawn values (the oracle of the estimate)."""
    from visplan.conditions import draw_conditions

    c = draw_conditions(scenario, seed)
    assert c.lily_start_time is not None and c.lily_enter is not None and c.lily_speed
    return c.lily_start_time + c.lily_enter / c.lily_speed


def order_runner(scenario: Any, seed: int, folder: Path) -> dict[str, Any]:
    """Logs ``name seed`` a call and writes a made-up report (module level: workers import
    it)."""
    log = os.environ.get(LOG_ENV)
    if log:
        with open(log, "a", encoding="utf-8") as fh:
            fh.write(f"{scenario.name} {seed}\n")
    stall = os.environ.get(LOG_ENV + "_STALL")
    if stall and Path(stall).exists() and seed >= 3:
        import time

        time.sleep(30)  # held here until the sweep is stopped (the test sends SIGTERM)
    report = {
        "scenario": scenario.name,
        "seed": seed,
        "outcome": "detected",
        "reason": "",
        "expectation": {"met": True, "failures": []},
        "placement": None,
        "motion": {"planner": "ompl", "path": [], "length": 1.0},
        "detection": {"time": 1.0, "latency": 0.1 * seed, "false_matches": 0},
        "events": [],
        "timing": {"wall_s": 0.0, "sim_s": 1.0, "real_time_factor": None},
        "truth": {},
        "files": {"report": "report.json"},
    }
    (folder / "report.json").write_text(json.dumps(report))
    return report


def _calls(log: Path) -> list[tuple[str, int]]:
    if not log.exists():
        return []
    return [(a, int(b)) for a, b in (line.split() for line in log.read_text().splitlines())]


def test_a_sweep_hands_out_its_runs_longest_first_and_writes_them_in_sweep_order(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = tmp_path / "calls.txt"
    monkeypatch.setenv(LOG_ENV, str(log))
    seeds = (4, 0, 7, 2, 5, 1)
    spec = SweepSpec(("lab_east", "lab_west"), seeds, tmp_path / "out", workers=1)
    result = run_sweep(spec, progress=False, _runner=order_runner)
    calls = _calls(log)
    sweep_order = [(n, s) for n in ("lab-east", "lab-west") for s in seeds]
    assert sorted(calls) == sorted(sweep_order) and len(calls) == len(sweep_order)
    scenarios = {"lab-east": load_scenario("lab_east"), "lab-west": load_scenario("lab_west")}
    arrivals = [_arrival_by_hand(scenarios[n], s) for n, s in calls]
    assert arrivals == sorted(arrivals, reverse=True)  # one worker: the hand-out order
    assert calls != sweep_order  # these seeds' arrivals are not in sweep order
    # every summary file in the sweep's order, whatever the order they ran in
    assert [(r["scenario"], r["seed"]) for r in result.rows()] == sweep_order
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [(r["scenario"], r["seed"]) for r in summary["runs"]] == sweep_order
    lines = (tmp_path / "out" / "summary.csv").read_text().splitlines()[1:]
    assert [tuple(x.split(",")[:2]) for x in lines] == [(n, str(s)) for n, s in sweep_order]


def test_a_sweep_stopped_midway_and_resumed_runs_each_run_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = tmp_path / "calls.txt"
    stall = tmp_path / "stall"
    stall.write_text("x")
    monkeypatch.setenv(LOG_ENV, str(log))
    monkeypatch.setenv(LOG_ENV + "_STALL", str(stall))
    seeds = tuple(range(6))
    out = tmp_path / "out"
    spec = SweepSpec(("lab_east",), seeds, out, workers=2)

    def stop_when_stalled() -> None:  # both workers held (seeds >= 3), or a few earlier ones
        import time

        for _ in range(600):
            time.sleep(0.05)
            if sum(s >= 3 for _, s in _calls(log)) >= 2 or len(_calls(log)) >= 6:
                break
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=stop_when_stalled, daemon=True).start()
    first = run_sweep(spec, progress=False, _runner=order_runner)
    assert first.interrupted == "SIGTERM"
    done_first = {
        r["seed"] for r in first.rows() if r["outcome"] != "interrupted" and not r["kept"]
    }
    stall.unlink()
    second = run_sweep(
        SweepSpec(("lab_east",), seeds, out, workers=2, resume=True),
        progress=False,
        _runner=order_runner,
    )
    assert second.interrupted is None and second.all_met
    rows = second.rows()
    assert [r["seed"] for r in rows] == list(seeds)  # complete, in sweep order
    assert {r["seed"] for r in rows if r["kept"]} == done_first
    # every run finished exactly once over the two sweeps: the interrupted ones ran again
    finished_second = {r["seed"] for r in rows if not r["kept"]}
    assert finished_second == set(seeds) - done_first


def dying_runner(scenario: Any, seed: int, folder: Path) -> dict[str, Any]:
    """Seed 9 kills its worker; the others as :func:`order_runner`."""
    if seed == 9:
        os._exit(5)
    return order_runner(scenario, seed, folder)


def test_retired_local_workers_exit_and_a_run_lost_after_still_has_a_worker(
    tmp_path: Path,
) -> None:
    from sim.sweep_events import Done, Lost
    from sim.sweep_local import LocalBackend
    from sim.sweep_work import read_source

    src = read_source("lab_east", "lab-east")
    backend = LocalBackend(2, tmp_path, dying_runner, pictures=False)
    try:
        backend.submit(Task(0, src.sha256, "lab-east", 9), src)
        idle = [s for s in backend._slots if s.task is None]
        assert len(idle) == 1
        backend.retire_idle()  # nothing left to hand out: the idle worker goes
        assert backend.free() == 0 and backend.workers == 1
        idle[0].proc.join(60.0)
        assert idle[0].proc.exitcode == 0  # it ended by itself, cleanly
        events: list[Any] = []
        while not events:
            events = backend.wait(0.2)
        assert isinstance(events[0], Lost) and "exit code 5" in events[0].reason
        assert backend.free() == 1  # the dead worker's slot has a fresh worker: a retry can run
        backend.submit(Task(0, src.sha256, "lab-east", 4), src)
        events = []
        while not events:
            events = backend.wait(0.2)
        assert isinstance(events[0], Done) and events[0].report["seed"] == 4
    finally:
        backend.close(kill=False)
    assert all(not s.proc.is_alive() for s in [*backend._retired, *backend._slots])

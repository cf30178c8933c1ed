"""Sweeps on a real two-node Ray cluster on this machine (:mod:`ray_cluster`): a head and a
worker node, each its own ``ray start`` process with its own working folder, TMPDIR and
``--temp-dir``, on loopback addresses and private ports; the driver is ``visplan sweep
--ray-address`` in a third folder. Nothing of the driver's output folder is named to the nodes.

Oracles: the reports against :func:`sim.runner.run_scenario` called directly here (timing
aside); each file a report lists exists under ``-o``; the provenance of the runs names both nodes,
each with its own temporary folder (one of the nodes' own, none shared); after the worker node is
killed mid-sweep, every run still has exactly one report and the runs that were in flight on the
dead node say so (``attempts`` 2, ``retried``); after the driver is interrupted, ``--resume``
runs exactly the runs that were not finished.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from ray_cluster import LocalRayCluster

pytestmark = pytest.mark.slow


@pytest.fixture
def cluster() -> Iterator[LocalRayCluster]:
    # A short root (not TMPDIR, which may be long): Ray's socket paths under --temp-dir must
    # stay within 107 bytes.
    root = Path(tempfile.mkdtemp(prefix="vsr-", dir="/tmp" if os.path.isdir("/tmp") else None))
    c = LocalRayCluster(root, nodes=2, cpus=1)
    try:
        c.start()
        yield c
    finally:
        c.stop()  # always, by the sessions of the pids started here
        shutil.rmtree(root, ignore_errors=True)


def _scenario(folder: Path, name: str, watch_s: float) -> Path:
    data = yaml.safe_load(Path("scenarios/lab_no_lily.yaml").read_text())
    data["name"] = name
    data["limits"]["watch_s"] = watch_s
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _sweep(c: LocalRayCluster, driver: Path, *args: str) -> subprocess.Popen[str]:
    argv = [sys.executable, "-m", "visplan.cli", "sweep", *args, "--ray-address", c.address]
    return subprocess.Popen(
        argv, cwd=driver, env=c.env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _rows(out: Path) -> list[dict[str, Any]]:
    path = out / "summary.jsonl"
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.endswith("}")]


def _wait_rows(proc: subprocess.Popen[str], out: Path, n: int) -> None:
    deadline = time.monotonic() + 300  # a guard against a hang, not a speed limit
    while len(_rows(out)) < n and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()


def _provenance(out: Path, name: str, seed: int) -> dict[str, Any]:
    return json.loads((out / name / f"seed-{seed}" / "sweep-run.json").read_text())


def test_every_file_comes_home_from_both_nodes(cluster: LocalRayCluster, tmp_path: Path) -> None:
    from sim.runner import run_scenario
    from visplan.scenario import load_scenario

    driver = tmp_path / "driver"
    driver.mkdir()
    short = _scenario(driver, "short", 0.5)
    out = driver / "out"
    proc = _sweep(cluster, driver, str(short), "lab_east", "--seeds", "0-3", "-o", "out")
    _, err = proc.communicate(timeout=900)
    assert proc.returncode in (0, 1), err  # 1: a run missed its scenario's expectation
    summary = json.loads((out / "summary.json").read_text())
    assert proc.returncode == (0 if summary["all_met"] else 1)
    assert [(r["scenario"], r["seed"]) for r in summary["runs"]] == [
        (n, s) for n in ("short", "lab-east") for s in range(4)
    ]
    places = set()
    for name, given in (("short", short), ("lab-east", "lab_east")):
        for seed in range(4):
            folder = out / name / f"seed-{seed}"
            report = json.loads((folder / "report.json").read_text())
            for file in ("map.png", *report["files"]["frames"]):
                assert (folder / file).stat().st_size > 1000, file
            places.add(_provenance(out, name, seed)["node"])
            if seed in (0, 3):  # the oracle, run here
                direct = run_scenario(load_scenario(given), tmp_path / "direct" / name, seed=seed)
                expected = {k: v for k, v in direct.to_dict().items() if k != "timing"}
                assert {k: v for k, v in report.items() if k != "timing"} == expected
    nodes = {p.split(":", 1)[0] for p in places}
    temps = {Path(p.split(":", 1)[1]) for p in places}
    assert len(nodes) == 2  # both nodes ran runs
    own = {cluster.node_dirs[i] / "tmp" for i in range(2)}
    assert temps == own  # each node worked in its own temporary folder, none in the driver's
    for folder in own:
        assert not any(folder.glob("run-*"))  # the nodes' run folders are cleaned up
    assert not any(p.is_relative_to(out) for p in temps)


def test_a_lost_node_costs_only_its_runs_in_flight(
    cluster: LocalRayCluster, tmp_path: Path
) -> None:
    driver = tmp_path / "driver"
    driver.mkdir()
    scenario = _scenario(driver, "watch", 3.0)  # runs of a few seconds: one is always in flight
    out = driver / "out"
    proc = _sweep(cluster, driver, str(scenario), "--seeds", "0-7", "-o", "out", "--quiet")
    _wait_rows(proc, out, 2)
    on_worker = {
        r["seed"]
        for r in _rows(out)
        if not _provenance(out, "watch", r["seed"])["node"].endswith(
            str(cluster.node_dirs[0] / "tmp")
        )
    }
    cluster.kill_node(1)
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["runs"]
    assert [r["seed"] for r in rows] == list(range(8))
    assert all(r["outcome"] == "not_detected" and r["expected_met"] for r in rows)
    retried = [r for r in rows if r["attempts"] > 1]
    assert retried, "the run in flight on the killed node was not retried"
    for r in retried:
        assert r["attempts"] == 2 and "ray worker lost" in r["retried"]
        prov = _provenance(out, "watch", r["seed"])
        assert prov["node"].endswith(str(cluster.node_dirs[0] / "tmp"))  # redone on the head
        assert r["seed"] not in on_worker  # a finished run is never redone
    assert summary["all_met"]


def test_resume_after_the_driver_is_interrupted(cluster: LocalRayCluster, tmp_path: Path) -> None:
    driver = tmp_path / "driver"
    driver.mkdir()
    scenario = _scenario(driver, "short", 0.5)
    out = driver / "out"
    proc = _sweep(cluster, driver, str(scenario), "--seeds", "0-9", "-o", "out", "--quiet")
    _wait_rows(proc, out, 3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    first = json.loads((out / "summary.json").read_text())
    assert first["interrupted"] == "SIGINT" and first["runs_done"] < 10
    done = {}
    for r in first["runs"]:
        if r["outcome"] != "interrupted":
            stat = (out / "short" / f"seed-{r['seed']}" / "report.json").stat()
            done[r["seed"]] = (stat.st_ino, stat.st_mtime_ns)
    again = _sweep(cluster, driver, str(scenario), "--seeds", "0-9", "-o", "out", "--resume")
    _, err = again.communicate(timeout=900)
    assert again.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert [r["seed"] for r in summary["runs"]] == list(range(10)) and summary["all_met"]
    assert {r["seed"] for r in summary["runs"] if r["kept"]} == set(done)
    for seed, before in done.items():
        stat = (out / "short" / f"seed-{seed}" / "report.json").stat()
        assert (stat.st_ino, stat.st_mtime_ns) == before

"""Signals to a running sweep (``visplan sweep`` as a subprocess, as a user's Ctrl-C or a job
scheduler's SIGTERM would reach it).

Oracles: the exit code convention (128 + the signal's number); the worker processes seen as the
driver's children before the signal are gone after it; every run in the partial summary has its
report on disk, and the runs cut off say ``interrupted``; ``--resume`` then runs exactly the runs
that were not finished (counted, and their files' inode and modification time unchanged) and the
whole sweep's summary covers every (scenario, seed).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

SEEDS = 12


def _short_scenario(folder: Path) -> Path:
    """A run of about half a second: LILY never comes, TOMMY watches 0.5 s of simulated time."""
    data = yaml.safe_load(Path("scenarios/lab_no_lily.yaml").read_text())
    data["name"] = "short"
    data["limits"]["watch_s"] = 0.5
    path = folder / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _sweep(scenario: Path, out: Path, *extra: str) -> subprocess.Popen[str]:
    argv = [sys.executable, "-m", "visplan.cli", "sweep", str(scenario)]
    argv += ["--seeds", f"0-{SEEDS - 1}", "--workers", "2", "-o", str(out), *extra]
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat[stat.rfind(")") + 2 :].split()[1]) == pid:
                kids.append(int(entry.name))
    return kids


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _running(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rfind(")") + 2] != "Z"


def _rows(out: Path) -> list[dict]:
    path = out / "summary.jsonl"
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.endswith("}")]


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_sweep_and_resume_completes_it(tmp_path: Path, sig: int) -> None:
    scenario = _short_scenario(tmp_path)
    out = tmp_path / "out"
    proc = _sweep(scenario, out)
    deadline = time.monotonic() + 300  # a guard against a hang, not a speed limit
    while len(_rows(out)) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    children = _children(proc.pid)
    workers = [pid for pid in children if "resource_tracker" not in _cmdline(pid)]
    assert len(workers) == 2  # the two warm workers (beside multiprocessing's resource tracker)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in err
    assert not [pid for pid in workers if _running(pid)]  # killed before the driver ended
    # multiprocessing's resource tracker ends by itself once the driver's end of its pipe closes
    deadline = time.monotonic() + 60
    while [pid for pid in children if _running(pid)] and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in children if _running(pid)]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] == signal.Signals(sig).name
    rows = summary["runs"]
    assert 2 <= len(rows) < SEEDS
    assert summary["runs_done"] == len(rows) and summary["runs_planned"] == SEEDS
    finished = {}
    for row in rows:
        folder = out / "short" / f"seed-{row['seed']}"
        report = json.loads((folder / "report.json").read_text())
        assert report["outcome"] == row["outcome"]
        if row["outcome"] == "interrupted":
            assert "stopped" in row["reason"]
        else:
            assert row["outcome"] == "not_detected" and row["expected_met"]
            stat = (folder / "report.json").stat()
            finished[row["seed"]] = (stat.st_ino, stat.st_mtime_ns)
    assert finished
    assert not (out / ".staging").exists()

    again = _sweep(scenario, out, "--resume", "--quiet")
    _, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert [r["seed"] for r in summary["runs"]] == list(range(SEEDS))
    assert summary["all_met"] and summary["interrupted"] is None
    kept = {r["seed"] for r in summary["runs"] if r["kept"]}
    assert kept == set(finished)
    for seed, before in finished.items():
        stat = (out / "short" / f"seed-{seed}" / "report.json").stat()
        assert (stat.st_ino, stat.st_mtime_ns) == before  # not run again
    for r in summary["runs"]:
        if not r["kept"]:
            report = json.loads((out / "short" / f"seed-{r['seed']}" / "report.json").read_text())
            assert report["outcome"] == "not_detected" and report["seed"] == r["seed"]

"""Signals during ``visplan run``: the run stops promptly and its report is written.

Oracles: the exit code the shell convention gives (128 + signal number), and report.json read
back from disk after the process ended.
"""

from __future__ import annotations

import json
import os
import pty
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.slow


def _long_scenario(folder: Path) -> Path:
    """The shipped ``lab_no_lily`` with an hour of watching: the run is surely still going when
    the signal comes, however fast the machine (it ran 46 s of simulated time in 4 s on one)."""
    doc = yaml.safe_load((ROOT / "scenarios" / "lab_no_lily.yaml").read_text())
    doc["limits"] = {"watch_s": 3600.0, "sim_s": 4000.0, "wall_s": 3600.0}
    path = folder / "long_watch.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _start(
    scenario: Path | str, out: Path, stderr: int = subprocess.PIPE
) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "visplan.cli", "run", str(scenario), "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=stderr,
    )


def _start_on_a_terminal(scenario: Path, out: Path) -> tuple[subprocess.Popen[bytes], int]:
    """Start the run with stderr on a pseudo-terminal: only then does it print its stages
    (``... watching``), which is how the test knows the run is inside the simulation."""
    leader, follower = pty.openpty()
    proc = _start(scenario, out, stderr=follower)
    os.close(follower)
    return proc, leader


def _read_until(leader: int, word: bytes, proc: subprocess.Popen[bytes]) -> bytes:
    """What the run printed on its terminal up to ``word``; fails if the run ends first."""
    seen = b""
    while word not in seen:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the run closed the terminal: it ended
            chunk = b""
        if not chunk:
            raise AssertionError(f"the run ended before {word!r}: {seen.decode()}")
        seen += chunk
    return seen


def _read_rest(leader: int) -> bytes:
    rest = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:
            return rest
        if not chunk:
            return rest
        rest += chunk


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_and_writes_its_report(tmp_path, sig, code):
    out = tmp_path / "run"
    proc, leader = _start_on_a_terminal(_long_scenario(tmp_path), out)
    try:
        _read_until(leader, b"watching", proc)
        assert proc.poll() is None
        t0 = time.monotonic()
        proc.send_signal(sig)
        proc.communicate(timeout=60)
        stderr = _read_rest(leader)
    finally:
        os.close(leader)
    assert time.monotonic() - t0 < 60
    assert proc.returncode == code, stderr.decode()
    assert b"Traceback" not in stderr
    doc = json.loads((out / "report.json").read_text())
    assert doc["outcome"] == "interrupted"
    assert ("SIGTERM" if sig == signal.SIGTERM else "KeyboardInterrupt") in doc["reason"]
    assert doc["expectation"]["met"] is False
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []  # no temporaries


def test_a_signal_during_start_up_is_not_a_traceback(tmp_path):
    proc = _start("lab_no_lily", tmp_path / "early")
    time.sleep(0.3)  # still importing
    proc.send_signal(signal.SIGINT)
    _stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode in (130, -signal.SIGINT), stderr.decode()
    assert b"Traceback" not in stderr

"""Signals during ``visplan run``: the run stops promptly and its report is written.

Oracles: the exit code the shell convention gives (128 + signal number), and report.json read
back from disk after the process ended.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("pybullet")

pytestmark = pytest.mark.slow


def _start(out: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "visplan.cli", "run", "lab_no_lily", "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


def _wait_for_world(out: Path, proc: subprocess.Popen[bytes]) -> None:
    """Give the run time to get into the simulation (it writes nothing before the end)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.5)
        if time.monotonic() > deadline - 110:  # about 10 s: calibrated, planned, driving
            return


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_and_writes_its_report(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = _start(out)
    _wait_for_world(out, proc)
    assert proc.poll() is None, proc.communicate()
    t0 = time.monotonic()
    proc.send_signal(sig)
    _stdout, stderr = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 60
    assert proc.returncode == code, stderr.decode()
    assert b"Traceback" not in stderr
    doc = json.loads((out / "report.json").read_text())
    assert doc["outcome"] == "interrupted"
    assert ("SIGTERM" if sig == signal.SIGTERM else "KeyboardInterrupt") in doc["reason"]
    assert doc["expectation"]["met"] is False
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []  # no temporaries


def test_a_signal_during_start_up_is_not_a_traceback(tmp_path):
    proc = _start(tmp_path / "early")
    time.sleep(0.3)  # still importing
    proc.send_signal(signal.SIGINT)
    _stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode in (130, -signal.SIGINT), stderr.decode()
    assert b"Traceback" not in stderr

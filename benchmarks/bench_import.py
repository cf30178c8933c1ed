"""Start-up cost: ``import visplan`` and ``visplan --help`` against a bare interpreter.

Run: ``python benchmarks/bench_import.py``. Each figure is the wall time of a fresh interpreter
(a subprocess) that does nothing (``python -c pass``, the floor), imports visplan, or prints
the command line's help, three repetitions each, interleaved so that a change in the machine's
load touches all three alike; the ratio of each median to the bare interpreter's median is
printed beside it. The package's bytecode is compiled first, as ``pip install`` does (this
machine sets ``PYTHONDONTWRITEBYTECODE``, under which every run would compile from source).

Also prints which heavy modules each start-up loaded (none is the goal: numpy, shapely,
matplotlib, OpenCV, yaml and the simulator load inside the functions that need them).
"""

from __future__ import annotations

import compileall
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 3
HEAVY = ("numpy", "shapely", "matplotlib", "cv2", "yaml", "ompl", "pybullet", "sim")

CASES = {
    "bare interpreter": "pass",
    "import visplan": "import visplan",
    "visplan --help": (
        "import sys, io, contextlib\n"
        "from visplan.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
    ),
}


def _run(code: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
    return time.perf_counter() - start


def _loaded(code: str) -> list[str]:
    probe = code + f"\nimport sys\nprint(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", probe], check=True, cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    return [m for m in out.splitlines()[-1].split(",") if m] if out else []


def main() -> None:
    compileall.compile_dir(str(ROOT / "visplan"), quiet=1)
    times: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(REPEATS):
        for name, code in CASES.items():
            times[name].append(_run(code))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{REPEATS} repetitions each, load average {load:.2f} on {os.cpu_count()} cores")
    floor = statistics.median(times["bare interpreter"])
    for name, values in times.items():
        med = statistics.median(values)
        runs = ", ".join(f"{v * 1000:.0f}" for v in values)
        heavy = ", ".join(_loaded(CASES[name])) or "none"
        print(
            f"{name:<17} median {med * 1000:6.1f} ms  ({runs} ms)  {med / floor:5.2f}x bare  "
            f"heavy modules loaded: {heavy}"
        )


if __name__ == "__main__":
    main()

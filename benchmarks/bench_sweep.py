"""Benchmark of sweeps (``visplan sweep``; :func:`sim.sweep.run_sweep`).

Prints, measured in this process on this machine: runs per minute of a sweep of N runs
(``lab_east`` and ``lab_west``, seeds 0..N/2-1) with 1 worker process (the baseline) and with 2
worker processes, and the ratio (2 workers / 1 worker). Both include the start of the worker
processes (spawn: each imports the simulator) and the summary files. The per-run outcomes of the
two sweeps are compared too (they must be the same: a sweep is deterministic).

The machine's cores may be shared with other work, which lowers the ratio below the ideal 2.

Run: ``python benchmarks/bench_sweep.py [N]`` (N = 8 by default; about a minute).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from sim.sweep import SweepResult, SweepSpec, run_sweep

SCENARIOS = ("lab_east", "lab_west")


def _sweep(n_runs: int, workers: int, out: Path) -> tuple[SweepResult, float]:
    seeds = tuple(range(max(1, n_runs // len(SCENARIOS))))
    t0 = time.perf_counter()
    result = run_sweep(SweepSpec(SCENARIOS, seeds, out, workers=workers))
    return result, time.perf_counter() - t0


def _mean_run(result: SweepResult) -> float:
    return sum(r["wall_s"] or 0.0 for r in result.rows) / len(result.rows)


def main(n_runs: int = 8) -> None:
    load = os.getloadavg()[0]
    print(f"{os.cpu_count()} CPUs, load average {load:.2f} before the benchmark")
    with tempfile.TemporaryDirectory() as tmp:
        base, base_s = _sweep(n_runs, 1, Path(tmp) / "w1")
        two, two_s = _sweep(n_runs, 2, Path(tmp) / "w2")
    n = len(base.rows)
    same = [{k: v for k, v in r.items() if k != "wall_s"} for r in base.rows] == [
        {k: v for k, v in r.items() if k != "wall_s"} for r in two.rows
    ]
    print(f"sweep of {n} runs ({', '.join(SCENARIOS)})")
    print(f"  1 worker  (baseline): {base_s:6.1f} s  {60.0 * n / base_s:6.1f} runs/min")
    print(f"  2 workers           : {two_s:6.1f} s  {60.0 * n / two_s:6.1f} runs/min")
    print(f"  ratio 2 workers / 1 worker: {base_s / two_s:.2f}x")
    # A run's own wall time grows when the workers share busy cores (other processes).
    print(
        f"  mean wall time of a run inside the sweep: {_mean_run(base):.2f} s (1 worker), "
        f"{_mean_run(two):.2f} s (2 workers)"
    )
    print(f"  same per-run outcomes: {same}; all as expected: {base.all_met and two.all_met}")


if __name__ == "__main__":  # the guard matters: spawned workers import this module
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 8)

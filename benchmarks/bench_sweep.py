"""Benchmark of sweeps (``visplan sweep``; :func:`sim.sweep.run_sweep`).

Prints, measured on this machine:

1. runs per minute of a sweep of N runs (``lab_east`` and ``lab_west``, seeds 0..N/2-1) with 1
   worker (the baseline) and 2 workers, on local processes and on a local two-node Ray cluster
   (``tests/ray_cluster.py``: two ``ray start`` processes of one CPU each, on loopback), and the
   ratio 2 workers / 1 worker for each. The local and the ``ray`` sweeps are driven from this
   process (:func:`sim.sweep.run_sweep`); the ``ray cli`` ones by ``visplan sweep
   --ray-address`` in a new process each, whose start (about 1.5 s of imports, matplotlib's
   0.4 s among them) is in their figures. Every figure includes the workers' start (each imports
   the simulator, builds its scenarios and calibrates LILY's model once) and the summary files;
   the reports of all four sweeps are compared (a sweep is deterministic: they must be equal).
   For the local sweeps it also prints the CPU seconds of the workers and of the driver
   (``getrusage``), and the workers' seconds not spent in CPU (``workers x wall - their CPU``:
   starting, waiting for the driver, idling in the tail): on a shared machine these say more
   than the wall clock (other processes' load inflates the wall, not the CPU a run needs);
2. the driver's memory over a sweep of M runs (default 1,000) of a short scenario made in the
   temporary folder (LILY never comes, 0.5 s of watching: about half a second a run): its
   resident set size sampled from ``/proc`` while it runs, at each quarter of the runs, and its
   peak (``ru_maxrss``); flat means the last quarter's figure is that of the first.

How busy the machine was is printed first and last (``uptime``, and the share of CPU time other
processes used over two seconds): the 2-worker figures need two idle cores.

   It then schedules the 1-worker sweep's runs, each costing its report's CPU seconds, on two
   workers as the driver does, in sweep order and in the dispatch order of
   :mod:`sim.sweep_order`: where the sweep would end and how long one worker would idle at the
   end (the tail), with no other process's load in the figure;
3. the fixed cost of a sweep, fitted as ``wall = fixed + runs x per run`` from the smallest and
   the largest size: the start-up and the tail that keep a short sweep below linear.

Run: ``python benchmarks/bench_sweep.py [N ...] [--memory-runs M]`` (sizes N = 16 48, M = 1000;
about a quarter of an hour idle), ``--no-ray`` to skip the cluster, ``--no-memory`` to skip the
memory sweep, ``--help`` for the options.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import secrets
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from sim.sweep import SweepSpec, run_sweep

SCENARIOS = ("lab_east", "lab_west")
TESTS = Path(__file__).resolve().parent.parent / "tests"
_TOKEN = secrets.token_hex(32)


def _cpu_busy(seconds: float = 2.0) -> float:
    """Share of all CPU time spent busy over ``seconds`` (from /proc/stat)."""

    def sample() -> tuple[int, int]:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
        idle = fields[3] + fields[4]
        return sum(fields), idle

    t0, i0 = sample()
    time.sleep(seconds)
    t1, i1 = sample()
    return 1.0 - (i1 - i0) / max(1, t1 - t0)


def _reports(out: Path) -> list[Any]:
    got = []
    for path in sorted(out.glob("*/seed-*/report.json")):
        report = json.loads(path.read_text())
        report.pop("timing", None)
        got.append(report)
    return got


#: CPU accounting of the local sweeps: label -> (driver CPU s, workers' CPU s, wall s, workers)
CPU: dict[str, tuple[float, float, float, int]] = {}


def _cpu_s(who: int) -> float:
    use = resource.getrusage(who)
    return use.ru_utime + use.ru_stime


def _local(n_runs: int, workers: int, out: Path) -> float:
    seeds = tuple(range(max(1, n_runs // len(SCENARIOS))))
    self0, kids0 = _cpu_s(resource.RUSAGE_SELF), _cpu_s(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    run_sweep(SweepSpec(SCENARIOS, seeds, out, workers=workers), progress=False)
    wall = time.perf_counter() - t0
    # the workers are this process's children, joined by the end of the sweep
    driver = _cpu_s(resource.RUSAGE_SELF) - self0
    kids = _cpu_s(resource.RUSAGE_CHILDREN) - kids0
    CPU[f"local {workers}"] = (driver, kids, wall, workers)
    return wall


def _ray(n_runs: int, workers: int, out: Path, address: str, env: dict[str, str]) -> float:
    seeds = f"0-{max(1, n_runs // len(SCENARIOS)) - 1}"
    argv = [sys.executable, "-m", "visplan.cli", "sweep", *SCENARIOS, "--seeds", seeds]
    argv += ["--workers", str(workers), "--ray-address", address, "-o", str(out), "--quiet"]
    t0 = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if done.returncode not in (0, 1):  # 1: a run missed its expectation (still a run)
        raise RuntimeError(f"ray sweep failed ({done.returncode}): {done.stderr[-2000:]}")
    return wall


def _ray_here(n_runs: int, workers: int, out: Path, address: str, env: dict[str, str]) -> float:
    """A Ray sweep driven from this process (as the local sweeps are: the driver's imports,
    matplotlib's among them, are paid once here, not per sweep); ``ray.init`` and
    ``ray.shutdown`` are in the figure."""
    seeds = tuple(range(max(1, n_runs // len(SCENARIOS))))
    saved = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)  # the cluster's token and settings
    try:
        t0 = time.perf_counter()
        spec = SweepSpec(SCENARIOS, seeds, out, workers=workers, backend="ray", ray_address=address)
        run_sweep(spec, progress=False)
        return time.perf_counter() - t0
    finally:
        os.environ.clear()
        os.environ.update(saved)


def _throughput(n_runs: int, tmp: Path, with_ray: bool) -> dict[str, float]:
    n = len(SCENARIOS) * max(1, n_runs // len(SCENARIOS))
    print(f"\nthroughput: sweeps of {n} runs ({', '.join(SCENARIOS)}), workers kept warm")
    walls: dict[str, float] = {}
    walls["local 1"] = _local(n, 1, tmp / "l1")
    walls["local 2"] = _local(n, 2, tmp / "l2")
    same = _reports(tmp / "l1") == _reports(tmp / "l2")
    if with_ray:
        sys.path.insert(0, str(TESTS))
        from ray_cluster import LocalRayCluster

        root = Path(
            tempfile.mkdtemp(prefix="vsr-", dir="/tmp" if os.path.isdir("/tmp") else None)
        )  # Ray's socket paths: <= 107 bytes
        cluster = LocalRayCluster(root, nodes=2, cpus=1)
        # Ray keeps the first auth token a process reads: every cluster of this process's
        # in-process sweeps gets the same one
        cluster.token = _TOKEN
        try:
            t0 = time.perf_counter()
            cluster.start()
            print(f"  (two-node Ray cluster started in {time.perf_counter() - t0:.1f} s)")
            env = cluster.env()
            walls["ray 1"] = _ray_here(n, 1, tmp / "r1", cluster.address, env)
            walls["ray 2"] = _ray_here(n, 2, tmp / "r2", cluster.address, env)
            walls["ray cli 1"] = _ray(n, 1, tmp / "c1", cluster.address, env)
            walls["ray cli 2"] = _ray(n, 2, tmp / "c2", cluster.address, env)
        finally:
            cluster.stop()
            shutil.rmtree(root, ignore_errors=True)
        ray_reports = [_reports(tmp / d) for d in ("r1", "r2", "c1", "c2")]
        same = same and all(r == _reports(tmp / "l1") for r in ray_reports)
    for label, wall in walls.items():
        print(f"  {label} worker(s): {wall:6.1f} s  {60.0 * n / wall:6.1f} runs/min")
    print(f"  ratio local, 2 workers / 1 worker: {walls['local 1'] / walls['local 2']:.2f}x")
    if with_ray:
        print(f"  ratio ray,   2 workers / 1 worker: {walls['ray 1'] / walls['ray 2']:.2f}x")
        cli = walls["ray cli 1"] / walls["ray cli 2"]
        print(f"  ratio ray through `visplan sweep` (a new driver process each): {cli:.2f}x")
    print(f"  same reports (timing aside) in every sweep: {same}")
    # Load-independent where the wall clock is not: CPU seconds spent, and how many of the
    # workers' seconds went unused (starting, waiting for the driver, the tail)
    for label, (driver, kids, wall, workers) in CPU.items():
        idle = workers * wall - kids
        print(
            f"  {label} worker(s), CPU: workers {kids:5.1f} s ({kids / n:4.2f} s a run), "
            f"driver {driver:4.1f} s; worker time not spent in CPU {idle:4.1f} s "
            f"({100 * idle / (workers * wall):3.0f} %)"
        )
    CPU.clear()
    _schedules(tmp / "l1")
    return walls


def _schedules(out: Path) -> None:
    """The tail without the machine's load: the 1-worker sweep's runs, each costing its
    report's CPU seconds, scheduled on 2 workers as the driver does (each run to the first
    free worker) in sweep order and in the dispatch order (:mod:`sim.sweep_order`)."""
    import heapq

    try:
        from sim.sweep_order import dispatch_order, run_estimate, window
    except ImportError:  # a release before the dispatch order (comparing against it)
        return
    from sim.sweep_work import Task
    from visplan.scenario import load_scenario

    scenarios = {load_scenario(s).name: load_scenario(s) for s in SCENARIOS}
    cost: dict[tuple[str, int], float] = {}
    for path in out.glob("*/seed-*/report.json"):
        report = json.loads(path.read_text())
        cost[(report["scenario"], report["seed"])] = float(report["timing"]["cpu_s"])
    seeds = sorted({s for _, s in cost})
    tasks = [Task(i, n, n, s) for i, (n, s) in enumerate((n, s) for n in scenarios for s in seeds)]

    def estimate(t: Task) -> float:
        return run_estimate(scenarios[t.name], t.seed)

    orders = {
        "sweep order": tasks,
        "dispatch order": list(dispatch_order(iter(tasks), estimate, window(2))),
    }
    total = sum(cost.values())
    print(f"  the runs' CPU seconds ({total:.1f} s in all) scheduled on 2 workers:")
    for label, order in orders.items():
        free = [0.0, 0.0]
        for t in order:
            start = heapq.heappop(free)
            heapq.heappush(free, start + cost[(t.name, t.seed)])
        end, idle = max(free), max(free) - min(free)
        print(f"    {label:14s}: ends at {end:5.1f} s, the tail {idle:4.2f} s, {total / end:.2f}x")


_DRIVER = """
import resource, sys, json
from sim.sweep import SweepSpec, run_sweep
spec = SweepSpec((sys.argv[1],), tuple(range(int(sys.argv[2]))), sys.argv[3], workers=2)
result = run_sweep(spec, progress=False)
print(json.dumps({"peak_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "done": result.runs_done, "met": result.all_met}))
"""


def _rss_kib(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def _memory(m_runs: int, tmp: Path) -> None:
    data = yaml.safe_load((TESTS.parent / "scenarios" / "lab_no_lily.yaml").read_text())
    data["name"] = "short"
    data["limits"]["watch_s"] = 0.5
    scenario = tmp / "short.yaml"
    scenario.write_text(yaml.safe_dump(data))
    out = tmp / "memory"
    print(f"\ndriver memory: a sweep of {m_runs} runs of a short scenario, 2 local workers")
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-c", _DRIVER, str(scenario), str(m_runs), str(out)],
        stdout=subprocess.PIPE,
        text=True,
    )
    journal = out / "summary.jsonl"
    marks = {round(m_runs * q) for q in (0.1, 0.25, 0.5, 0.75, 1.0)}
    seen: dict[int, int] = {}
    while proc.poll() is None:
        rss = _rss_kib(proc.pid)
        try:
            with journal.open("rb") as fh:
                done = sum(1 for _ in fh)
        except OSError:
            done = 0
        for mark in sorted(marks):
            if done >= mark and mark not in seen and rss is not None:
                seen[mark] = rss
        time.sleep(0.5)
    result = json.loads(proc.stdout.read().strip().splitlines()[-1]) if proc.stdout else {}
    wall = time.perf_counter() - t0
    for mark in sorted(seen):
        print(f"  driver RSS after {mark:5d} runs: {seen[mark] / 1024:6.1f} MiB")
    print(f"  driver peak RSS (ru_maxrss): {result.get('peak_kib', 0) / 1024:.1f} MiB")
    print(f"  {result.get('done')} runs in {wall:.0f} s ({60 * m_runs / wall:.0f} runs/min)")
    print(f"  all as expected: {result.get('met')}")


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="bench_sweep.py", description=__doc__.split("\n\n")[0] if __doc__ else None
    )
    p.add_argument(
        "runs",
        nargs="*",
        type=int,
        default=[16, 48],
        help="sweep sizes for the throughput figures (default: 16 48; the fixed cost of a "
        "sweep is fitted from the first and the last)",
    )
    p.add_argument("--memory-runs", type=int, default=1000, help="runs of the memory sweep")
    p.add_argument("--no-ray", action="store_true", help="skip the two-node Ray cluster")
    p.add_argument("--no-memory", action="store_true", help="skip the memory sweep")
    args = p.parse_args(argv)
    if any(n < len(SCENARIOS) for n in args.runs) or args.memory_runs < 1:
        p.error(f"sweep sizes must be at least {len(SCENARIOS)}, the memory runs at least 1")
    return args


def main(argv: list[str]) -> None:
    args = parse(argv)
    load = os.getloadavg()
    print(f"uptime: {_uptime()}")
    busy = _cpu_busy()
    print(f"{os.cpu_count()} CPUs; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; ")
    print(f"CPU busy over 2 s before the benchmark: {100 * busy:.0f} % (other processes)")
    with tempfile.TemporaryDirectory() as tmp:
        walls = {}
        for n in args.runs:
            (Path(tmp) / f"n{n}").mkdir()
            walls[n] = _throughput(n, Path(tmp) / f"n{n}", not args.no_ray)
        _fixed_cost(walls)
        if not args.no_memory:
            _memory(args.memory_runs, Path(tmp))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"\nthis process's peak RSS: {peak:.0f} MiB")
    print(f"load average after: {os.getloadavg()[0]:.2f}; uptime: {_uptime()}")


def _uptime() -> str:
    done = subprocess.run(["uptime"], capture_output=True, text=True, check=False)
    return done.stdout.strip() or "(uptime not available)"


def _fixed_cost(walls: dict[int, dict[str, float]]) -> None:
    """Fit wall = fixed + runs x per-run for each backend and worker count (first and last
    size): the fixed part (start-up, the last run's tail) is what keeps a short sweep's
    ratio below the number of workers."""
    sizes = sorted(walls)
    if len(sizes) < 2 or sizes[0] == sizes[-1]:
        return
    a, b = sizes[0], sizes[-1]
    print(f"\nfixed cost of a sweep (wall = fixed + runs x per run, fitted on {a} and {b} runs):")
    for label in walls[a]:
        per_run = (walls[b][label] - walls[a][label]) / (b - a)
        fixed = walls[a][label] - a * per_run
        print(f"  {label} worker(s): fixed {fixed:5.1f} s, {per_run:5.2f} s a run")


if __name__ == "__main__":  # the guard matters: spawned workers import this module
    main(sys.argv[1:])

"""Where a Ray sweep's CPU goes: per process CPU time of the cluster and the driver.

Starts the two-node cluster of ``tests/ray_cluster.py`` (two ``ray start`` processes of one CPU
each, on loopback), measures the cluster's CPU while it idles (``--idle`` seconds), then runs
one ``visplan sweep --ray-address`` of N runs (``lab_east`` and ``lab_west``) with 2 actors and
prints, per kind of process (GCS, raylet, dashboard agent, log monitor, the actors, the idle
pooled workers, the driver...), the CPU seconds (``utime + stime`` from ``/proc/<pid>/stat``)
over the sweep and its share of the total. Processes are sampled every ``--every`` seconds and
each one's last figure kept, so processes that end during the sweep (the actors) are counted.

Run: ``python benchmarks/bench_sweep_ray_cpu.py [N] [--idle S]`` (default 8 runs, 10 s idle).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

SCENARIOS = ("lab_east", "lab_west")
TESTS = Path(__file__).resolve().parent.parent / "tests"
_TICK = os.sysconf("SC_CLK_TCK")

#: (pattern in the command line, kind), first match wins.
_KINDS = (
    (r"gcs_server", "gcs_server"),
    (r"raylet", "raylet"),
    (r"DashboardAgent|dashboard/agent\.py", "dashboard agent (+metrics)"),
    (r"RuntimeEnvAgent|runtime_env/agent", "runtime env agent"),
    (r"dashboard/dashboard\.py", "dashboard"),
    (r"log_monitor\.py", "log monitor"),
    (r"monitor\.py", "autoscaler monitor"),
    (r"ray::SweepActor", "actors (SweepActor)"),
    (r"ray::IDLE|default_worker\.py", "idle pooled workers"),
    (r"ray start", "ray start --block"),
    (r"visplan\.cli", "driver (visplan sweep)"),
)


_ACTOR = "actors (SweepActor)"
_DRIVER = "driver (visplan sweep)"


def _kind(cmdline: str) -> str:
    for pattern, kind in _KINDS:
        if re.search(pattern, cmdline):
            return kind
    return "other: " + cmdline[:60]


def _stat(pid: int) -> tuple[int, int, float] | None:
    """(session id, parent pid, CPU seconds) of ``pid``."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rfind(")") + 2 :].split()
    return int(fields[3]), int(fields[1]), (int(fields[11]) + int(fields[12])) / _TICK


def _cmdline(pid: int) -> str:
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return ""
    return raw.replace(b"\0", b" ").decode(errors="replace")


class Sampler:
    """CPU seconds of every process in the given sessions (and their names), kept per pid."""

    def __init__(self, sessions: set[int]) -> None:
        self.sessions = sessions
        self.base: dict[int, float] = {}
        self.last: dict[int, float] = {}
        self.names: dict[int, str] = {}
        self.threads: dict[tuple[int, int], tuple[str, float]] = {}  # (pid, tid) -> (comm, CPU s)
        self.thread_base: dict[tuple[int, int], float] = {}

    def sample(self) -> None:
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            pid = int(entry.name)
            got = _stat(pid)
            if got is None or got[0] not in self.sessions:
                continue
            # a pooled worker renames itself once it becomes an actor: the actor's name wins
            if self.names.get(pid) != _ACTOR:
                self.names[pid] = _kind(_cmdline(pid))
            self.last[pid] = got[2]
            if self.names[pid] in (_ACTOR, _DRIVER):
                self._threads(pid)

    def _threads(self, pid: int) -> None:
        with contextlib.suppress(OSError):
            for task in Path(f"/proc/{pid}/task").iterdir():
                try:
                    text = (task / "stat").read_text()
                except OSError:
                    continue
                comm = text[text.find("(") + 1 : text.rfind(")")]
                fields = text[text.rfind(")") + 2 :].split()
                cpu = (int(fields[11]) + int(fields[12])) / _TICK
                self.threads[(pid, int(task.name))] = (comm, cpu)

    def start(self) -> None:
        self.sample()
        self.base = dict(self.last)
        self.thread_base = {k: cpu for k, (_, cpu) in self.threads.items()}

    def by_thread(self, kind: str) -> dict[str, float]:
        """CPU seconds of the threads of the processes of ``kind``, by thread name."""
        out: dict[str, float] = defaultdict(float)
        for (pid, tid), (comm, cpu) in self.threads.items():
            if self.names.get(pid) == kind:
                # the main thread is named like the process: call it that
                name = "main thread" if pid == tid else re.sub(r"[0-9]+$", "N", comm)
                out[name] += cpu - self.thread_base.get((pid, tid), 0.0)
        return dict(out)

    def by_kind(self) -> dict[str, tuple[float, int]]:
        out: dict[str, list[float]] = defaultdict(lambda: [0.0, 0])
        for pid, cpu in self.last.items():
            row = out[self.names[pid]]
            row[0] += cpu - self.base.get(pid, 0.0)
            row[1] += 1
        return {k: (v[0], int(v[1])) for k, v in out.items()}


def _print(title: str, wall: float, kinds: dict[str, tuple[float, int]]) -> None:
    total = sum(cpu for cpu, _ in kinds.values())
    print(f"\n{title}: {wall:.1f} s wall, {total:.1f} CPU s ({100 * total / wall:.0f} % of a core)")
    for kind, (cpu, n) in sorted(kinds.items(), key=lambda kv: -kv[1][0]):
        share = 100 * cpu / total if total else 0.0
        print(f"  {kind:34s} {n:2d} proc  {cpu:7.2f} CPU s  {share:5.1f} %")


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="bench_sweep_ray_cpu.py", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="?", type=int, default=8)
    p.add_argument("--idle", type=float, default=10.0, help="seconds of the idle cluster")
    p.add_argument("--every", type=float, default=0.5, help="sampling period [s]")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    sys.path.insert(0, str(TESTS))
    from ray_cluster import LocalRayCluster

    print(f"load average {os.getloadavg()[0]:.2f}")
    root = Path(tempfile.mkdtemp(prefix="vsr-", dir="/tmp"))
    cluster = LocalRayCluster(root, nodes=2, cpus=1)
    try:
        cluster.start()
        sessions = {proc.pid for proc in cluster.procs if proc is not None}
        idle = Sampler(sessions)
        idle.start()
        t0 = time.perf_counter()
        time.sleep(args.idle)
        idle.sample()
        _print("the idle cluster", time.perf_counter() - t0, idle.by_kind())

        seeds = f"0-{max(1, args.runs // len(SCENARIOS)) - 1}"
        out = root / "out"
        argv2 = [sys.executable, "-m", "visplan.cli", "sweep", *SCENARIOS, "--seeds", seeds]
        argv2 += ["--workers", str(args.workers), "--ray-address", cluster.address]
        argv2 += ["-o", str(out), "--quiet"]
        sweep = Sampler(sessions)
        sweep.start()
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv2, env=cluster.env(), start_new_session=True)
        sweep.sessions.add(proc.pid)
        while proc.poll() is None:
            sweep.sample()
            time.sleep(args.every)
        sweep.sample()
        wall = time.perf_counter() - t0
        _print(f"a sweep of {args.runs} runs, {args.workers} actors", wall, sweep.by_kind())
        for kind in (_ACTOR, _DRIVER):
            threads = sweep.by_thread(kind)
            print(f"\n  {kind}, by thread:")
            for name, cpu in sorted(threads.items(), key=lambda kv: -kv[1])[:8]:
                print(f"    {name:32s} {cpu:7.2f} CPU s")
    finally:
        cluster.stop()
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main(sys.argv[1:])

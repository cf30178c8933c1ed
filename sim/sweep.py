"""Sweeps: many scenario runs, in worker processes on one machine or as tasks on a Ray cluster.

The paper's experiment (section 6.5) was repeated from several starts and reports what
*typically* happened ("the recognition component typically took 2-4 seconds"); a sweep does
that for the simulator: one run of :func:`sim.runner.run_scenario` per (scenario, seed) pair,
each in ``out/<scenario name>/seed-<n>/`` (``report.json``, ``map.png``, frames, as the runner
writes them), and a summary of all of them (``summary.json``, ``summary.csv``,
``summary.png``).

Runs execute in separate worker processes (``concurrent.futures.ProcessPoolExecutor`` with the
``spawn`` context, so each worker imports the simulator afresh and builds its own PyBullet
clients) or as Ray tasks (``backend="ray"``). What comes back from a worker is the run's JSON
report (a plain dict), never a live object. A run that fails is recorded with its reason by the
runner itself; a worker process that dies (a segfault in a native library, ``os._exit``) breaks
the pool, and every run that had not finished is then re-run alone in a fresh single-worker
pool, so that the run that crashed is known exactly and reported as an ``error`` run with the
reason ``worker process crashed``; the sweep goes on. Each run's outcome depends only on its
scenario and seed, so the same spec gives the same per-run outcomes whatever the worker count.

With Ray on a multi-node cluster, each run's files are written on the node that ran it, under
the same path (use a shared file system, or read the summary, which the driver writes from the
returned reports). Scenario files given by path must exist at the same path on every node;
shipped scenarios (``lab_west``) resolve anywhere.
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from visplan.errors import SceneError, VisplanError
from visplan.scenario import OUTCOMES, load_scenario

__all__ = [
    "BACKENDS",
    "SUMMARY_FIELDS",
    "SweepResult",
    "SweepSpec",
    "format_table",
    "parse_seeds",
    "run_sweep",
]

#: Where runs can execute.
BACKENDS = ("local", "ray")

#: The columns of ``summary.csv`` (and the keys of each row of ``summary.json``).
SUMMARY_FIELDS = (
    "scenario",
    "seed",
    "outcome",
    "expected_met",
    "detection_latency",
    "recognition_s",
    "false_matches",
    "planner",
    "path_length",
    "wall_s",
    "sim_s",
    "reason",
)

#: The most seeds one range may expand to (a typo such as ``0-99999999`` is an error).
MAX_SEEDS = 100_000

_RAY_MISSING = "the ray backend needs Ray: pip install 'visplan[ray]'"


def parse_seeds(text: str) -> tuple[int, ...]:
    """Seeds from ``"0-9"`` (inclusive), ``"0,3,5"`` or a mix (``"0-3,7"``), in the given order.

    Raises
    ------
    SceneError
        Empty text, a part that is not an integer >= 0 or a range ``a-b`` with ``a <= b``, a seed
        given twice, or more than :data:`MAX_SEEDS` seeds.

    Examples
    --------
    >>> parse_seeds("0-3,7")
    (0, 1, 2, 3, 7)
    >>> parse_seeds("5")
    (5,)
    """
    if not isinstance(text, str) or not text.strip():
        raise SceneError(
            f"--seeds: expected a range such as 0-9 or a list such as 0,3,5, got {text!r}"
        )
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        lo, sep, hi = part.partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise SceneError(
                f"--seeds: {part!r} is not an integer >= 0 or a range a-b (in {text!r})"
            ) from None
        if a < 0 or b < 0 or not lo.strip().isdigit() or (sep and not hi.strip().isdigit()):
            raise SceneError(f"--seeds: {part!r}: seeds are integers >= 0 (in {text!r})")
        if b < a:
            raise SceneError(f"--seeds: {part!r}: the range ends before it starts (in {text!r})")
        if len(seeds) + b - a + 1 > MAX_SEEDS:
            raise SceneError(f"--seeds: {text!r} gives more than {MAX_SEEDS} seeds")
        seeds.extend(range(a, b + 1))
    seen: set[int] = set()
    for s in seeds:
        if s in seen:
            raise SceneError(f"--seeds: seed {s} is given twice (in {text!r})")
        seen.add(s)
    return tuple(seeds)


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep.

    Attributes
    ----------
    scenarios : tuple of str
        Scenario files or shipped names (``"lab_west"``, ``"scenarios/lab_east.yaml"``).
    seeds : tuple of int
        Each scenario runs once per seed (integers >= 0).
    out : Path
        The output folder: ``out/<scenario name>/seed-<n>/`` per run and the summary files.
    workers : int
        Worker processes (local) or concurrent Ray tasks' CPUs on a local Ray instance (>= 1).
    backend : str
        ``"local"`` (a process pool) or ``"ray"``.
    ray_address : str or None
        A Ray cluster's address (``"ray://head:10001"``, ``"auto"``); None: a local Ray instance
        with ``workers`` CPUs. Only with ``backend="ray"``.
    """

    scenarios: tuple[str, ...]
    seeds: tuple[int, ...]
    out: Path
    workers: int = 1
    backend: str = "local"
    ray_address: str | None = None

    def __post_init__(self) -> None:
        scenarios = self.scenarios
        if isinstance(scenarios, (str, Path)) or not isinstance(scenarios, Iterable):
            raise SceneError(f"SweepSpec.scenarios: expected a list of names, got {scenarios!r}")
        scenarios = tuple(str(s) for s in scenarios)
        if not scenarios:
            raise SceneError("SweepSpec.scenarios: give at least one scenario")
        if len(set(scenarios)) < len(scenarios):
            raise SceneError(f"SweepSpec.scenarios: a scenario is given twice in {scenarios}")
        object.__setattr__(self, "scenarios", scenarios)
        seeds = self.seeds
        if isinstance(seeds, (str, int)) or not isinstance(seeds, Iterable):
            raise SceneError(f"SweepSpec.seeds: expected a list of integers, got {seeds!r}")
        seeds = tuple(seeds)
        for s in seeds:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise SceneError(f"SweepSpec.seeds: seeds are integers >= 0, got {s!r}")
        if not seeds:
            raise SceneError("SweepSpec.seeds: give at least one seed")
        if len(set(seeds)) < len(seeds):
            raise SceneError(f"SweepSpec.seeds: a seed is given twice in {seeds}")
        object.__setattr__(self, "seeds", seeds)
        if not isinstance(self.out, (str, Path)):
            raise SceneError(f"SweepSpec.out: expected a folder path, got {self.out!r}")
        object.__setattr__(self, "out", Path(self.out))
        w = self.workers
        if isinstance(w, bool) or not isinstance(w, int) or w < 1:
            raise SceneError(f"SweepSpec.workers: expected an integer >= 1, got {w!r}")
        if self.backend not in BACKENDS:
            raise SceneError(
                f"SweepSpec.backend: {self.backend!r} is not one of {', '.join(BACKENDS)}"
            )
        if self.ray_address is not None:
            if self.backend != "ray":
                raise SceneError("SweepSpec.ray_address: only with backend 'ray'")
            if not isinstance(self.ray_address, str) or not self.ray_address.strip():
                raise SceneError(
                    f"SweepSpec.ray_address: expected an address, got {self.ray_address!r}"
                )


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did.

    Attributes
    ----------
    spec : SweepSpec
    reports : tuple of dict
        Each run's report (``report.json``'s content), in spec order: scenarios as given, then
        seeds as given.
    rows : tuple of dict
        One summary row per run (keys :data:`SUMMARY_FIELDS`), in the same order.
    wall_s : float
        The sweep's wall time [s].
    files : dict
        ``summary_json``, ``summary_csv``, ``summary_png``: paths of the files written.
    """

    spec: SweepSpec
    reports: tuple[dict[str, Any], ...]
    rows: tuple[dict[str, Any], ...]
    wall_s: float
    files: dict[str, str] = field(default_factory=dict)

    @property
    def all_met(self) -> bool:
        """Every run met its scenario's expectation."""
        return all(bool(r["expected_met"]) for r in self.rows)

    def counts(self) -> dict[str, dict[str, int]]:
        """Outcome counts per scenario name: ``{scenario: {outcome: n, ..., "met": n}}``."""
        out: dict[str, dict[str, int]] = {}
        for r in self.rows:
            c = out.setdefault(r["scenario"], {**{o: 0 for o in OUTCOMES}, "met": 0})
            c[r["outcome"]] = c.get(r["outcome"], 0) + 1
            c["met"] += int(bool(r["expected_met"]))
        return out


# -- one run (executed in a worker) ------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    """One run, as sent to a worker: plain values only (picklable, and fine for Ray)."""

    scenario: str  # a shipped name, or an absolute path
    name: str  # the scenario's name: the run folder's parent
    seed: int
    out_dir: str


def _run_task(task: _Task) -> dict[str, Any]:
    """Load the scenario and run it; returns the JSON report (a plain dict)."""
    from sim.runner import run_scenario

    scenario = load_scenario(task.scenario)
    return run_scenario(scenario, task.out_dir, seed=task.seed).to_dict()


def _crash_report(task: _Task, reason: str) -> dict[str, Any]:
    """The report of a run whose worker died (written beside where the run's would be)."""
    report: dict[str, Any] = {
        "scenario": task.name,
        "seed": task.seed,
        "outcome": "error",
        "reason": reason,
        "expectation": {"met": False, "failures": [f"the run did not finish: {reason}"]},
        "placement": None,
        "motion": {"planner": None, "path": [], "length": None},
        "detection": {"time": None, "latency": None, "false_matches": None},
        "events": [],
        "timing": {"wall_s": None, "sim_s": None, "real_time_factor": None},
        "truth": {},
        "files": {"report": "report.json"},
    }
    try:
        folder = Path(task.out_dir)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "report.json").write_text(json.dumps(report, indent=2), encoding="utf-8")
    except OSError:
        pass  # the summary still has the run
    return report


# -- backends ----------------------------------------------------------------------------------

Runner = Callable[[_Task], dict[str, Any]]


def _pool(workers: int) -> ProcessPoolExecutor:
    # spawn: no inherited PyBullet client or OpenGL state from the parent; each worker
    # connects its own.
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))


def _run_local(tasks: Sequence[_Task], workers: int, runner: Runner) -> list[dict[str, Any]]:
    results: dict[int, dict[str, Any]] = {}
    suspects: list[int] = []
    with _pool(min(workers, len(tasks))) as ex:
        futures: list[Future[dict[str, Any]]] = [ex.submit(runner, t) for t in tasks]
        for i, f in enumerate(futures):
            try:
                results[i] = f.result()
            except BrokenProcessPool:
                suspects.append(i)
            except Exception as exc:  # the task itself raised (runner faults are caught inside)
                results[i] = _crash_report(tasks[i], f"{type(exc).__name__}: {exc}")
    # A dead worker takes the pool down with every unfinished run: re-run those one at a time,
    # each alone in a fresh pool, so that only the run that really crashes is an error.
    for i in suspects:
        with _pool(1) as ex:
            try:
                results[i] = ex.submit(runner, tasks[i]).result()
            except BrokenProcessPool:
                results[i] = _crash_report(tasks[i], "worker process crashed")
            except Exception as exc:
                results[i] = _crash_report(tasks[i], f"{type(exc).__name__}: {exc}")
    return [results[i] for i in range(len(tasks))]


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise VisplanError(_RAY_MISSING) from None
    return ray


def _run_ray(tasks: Sequence[_Task], spec: SweepSpec, runner: Runner) -> list[dict[str, Any]]:
    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        try:
            if spec.ray_address is not None:
                ray.init(address=spec.ray_address)
            else:
                ray.init(num_cpus=spec.workers, include_dashboard=False)
        except Exception as exc:  # a wrong address, an unreachable head
            where = spec.ray_address or "a local instance"
            raise VisplanError(f"ray: cannot connect to {where}: {exc}") from None
        started = True
    try:
        # max_retries=0: a crashed worker is an error run, not silently re-run.
        errors = getattr(ray, "exceptions", None)
        crash_names = ("WorkerCrashedError", "NodeDiedError", "LocalRayletDiedError")
        crashes = tuple(c for n in crash_names if (c := getattr(errors, n, None)) is not None)
        remote = ray.remote(num_cpus=1, max_retries=0)(runner)
        refs = [remote.remote(t) for t in tasks]
        out: list[dict[str, Any]] = []
        for t, ref in zip(tasks, refs, strict=True):
            try:
                out.append(ray.get(ref))
            except Exception as exc:  # the task raised (RayTaskError) or its worker died
                if crashes and isinstance(exc, crashes):
                    reason = "worker process crashed"
                else:
                    lines = str(exc).strip().splitlines()
                    reason = f"{type(exc).__name__}: {lines[0] if lines else ''}"
                out.append(_crash_report(t, reason))
        return out
    finally:
        if started:
            ray.shutdown()


# -- the sweep ---------------------------------------------------------------------------------


def _tasks(spec: SweepSpec) -> list[_Task]:
    """The runs in spec order; loads every scenario once here so bad input fails up front."""
    names: dict[str, str] = {}
    tasks = []
    for given in spec.scenarios:
        scenario = load_scenario(given)  # SceneError: unknown or malformed
        if scenario.name in names:
            raise SceneError(
                f"{given}: its scenario name {scenario.name!r} is also that of "
                f"{names[scenario.name]} (the run folders would clash)"
            )
        names[scenario.name] = given
        p = Path(given)
        ref = str(p.resolve()) if p.is_file() else given
        for seed in spec.seeds:
            out_dir = spec.out / scenario.name / f"seed-{seed}"
            tasks.append(_Task(ref, scenario.name, seed, str(out_dir.resolve())))
    return tasks


def _row(report: dict[str, Any]) -> dict[str, Any]:
    detection = report.get("detection") or {}
    motion = report.get("motion") or {}
    timing = report.get("timing") or {}
    return {
        "scenario": report["scenario"],
        "seed": report["seed"],
        "outcome": report["outcome"],
        "expected_met": bool((report.get("expectation") or {}).get("met")),
        "detection_latency": detection.get("latency"),
        "recognition_s": detection.get("recognition_s"),
        "false_matches": detection.get("false_matches"),
        "planner": motion.get("planner"),
        "path_length": motion.get("length"),
        "wall_s": timing.get("wall_s"),
        "sim_s": timing.get("sim_s"),
        "reason": report.get("reason", ""),
    }


def run_sweep(spec: SweepSpec, *, _runner: Runner = _run_task) -> SweepResult:
    """Run every (scenario, seed) of ``spec`` and write the summary (paper section 6.5).

    Parameters
    ----------
    spec : SweepSpec

    Returns
    -------
    SweepResult
        Every run's report and summary row, in spec order. A run that fails (``error``,
        ``unreachable``, ``not_detected``) or whose worker crashes is recorded; the sweep goes
        on.

    Raises
    ------
    SceneError
        An unknown or malformed scenario, two scenarios of the same name, an output folder that
        cannot be created.
    VisplanError
        ``backend="ray"`` without Ray installed (``pip install 'visplan[ray]'``), or a Ray
        cluster that cannot be reached.
    """
    if not isinstance(spec, SweepSpec):
        raise SceneError(f"run_sweep: expected a SweepSpec, got {type(spec).__name__}")
    if spec.backend == "ray":
        _import_ray()  # fail before any work
    tasks = _tasks(spec)
    try:
        spec.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SceneError(f"run_sweep: cannot create {spec.out}: {exc}") from None
    t0 = time.perf_counter()
    if spec.backend == "ray":
        reports = _run_ray(tasks, spec, _runner)
    else:
        reports = _run_local(tasks, spec.workers, _runner)
    wall = time.perf_counter() - t0
    rows = tuple(_row(r) for r in reports)
    result = SweepResult(spec, tuple(reports), rows, wall)
    files = _write_summary(result)
    return SweepResult(spec, result.reports, rows, wall, files)


# -- summary files -----------------------------------------------------------------------------


def _write_summary(result: SweepResult) -> dict[str, str]:
    out = result.spec.out
    spec = result.spec
    summary = {
        "spec": {
            "scenarios": list(spec.scenarios),
            "seeds": list(spec.seeds),
            "workers": spec.workers,
            "backend": spec.backend,
            "ray_address": spec.ray_address,
        },
        "wall_s": round(result.wall_s, 3),
        "all_met": result.all_met,
        "counts": result.counts(),
        "runs": list(result.rows),
    }
    paths = {
        "summary_json": out / "summary.json",
        "summary_csv": out / "summary.csv",
        "summary_png": out / "summary.png",
    }
    paths["summary_json"].write_text(json.dumps(summary, indent=2), encoding="utf-8")
    with paths["summary_csv"].open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=SUMMARY_FIELDS)
        writer.writeheader()
        for row in result.rows:
            writer.writerow({k: "" if row[k] is None else row[k] for k in SUMMARY_FIELDS})
    _draw_summary(result, paths["summary_png"])
    return {k: str(v) for k, v in paths.items()}


def _draw_summary(result: SweepResult, path: Path) -> None:
    """Outcome counts per scenario (stacked bars) and the detection latencies [s]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    counts = result.counts()
    names = list(counts)
    colours = {
        "detected": "#2a9d8f",
        "not_detected": "#e9c46a",
        "unreachable": "#f4a261",
        "error": "#e76f51",
    }
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    bottom = [0] * len(names)
    for outcome in OUTCOMES:
        heights = [counts[n].get(outcome, 0) for n in names]
        ax1.bar(names, heights, bottom=bottom, label=outcome, color=colours.get(outcome))
        bottom = [b + h for b, h in zip(bottom, heights, strict=True)]
    ax1.set_ylabel("runs")
    ax1.set_ylim(0, 1.3 * max([*bottom, 1]))  # room for the legend
    ax1.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax2.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax1.set_title("outcomes per scenario")
    ax1.legend(fontsize=8)
    ax1.tick_params(axis="x", labelrotation=20)
    latencies = {
        n: [
            r["detection_latency"]
            for r in result.rows
            if r["scenario"] == n
            and isinstance(r["detection_latency"], (int, float))
            and math.isfinite(r["detection_latency"])
        ]
        for n in names
    }
    shown = {n: v for n, v in latencies.items() if v}
    if shown:
        ax2.hist(list(shown.values()), bins=12, label=list(shown), stacked=True)
        ax2.legend(fontsize=8)
    else:
        ax2.text(0.5, 0.5, "no detections", ha="center", va="center", transform=ax2.transAxes)
    ax2.set_xlabel("detection latency [s] (after LILY is in the doorway)")
    ax2.set_ylabel("runs")
    ax2.set_title("latency distribution")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def format_table(result: SweepResult) -> str:
    """A plain-text table of outcomes per scenario (what ``visplan sweep`` prints)."""
    counts = result.counts()
    width = max([len("scenario")] + [len(n) for n in counts])
    head = f"{'scenario':<{width}}  runs  " + "  ".join(f"{o:>12}" for o in OUTCOMES)
    head += "   met  median latency [s]"
    lines = [head]
    for name, c in counts.items():
        lat = sorted(
            r["detection_latency"]
            for r in result.rows
            if r["scenario"] == name and isinstance(r["detection_latency"], (int, float))
        )
        med = f"{_median(lat):.2f}" if lat else "-"
        runs = sum(c[o] for o in OUTCOMES)
        lines.append(
            f"{name:<{width}}  {runs:>4}  "
            + "  ".join(f"{c[o]:>12}" for o in OUTCOMES)
            + f"  {c['met']:>4}  {med:>18}"
        )
    return "\n".join(lines)


def _median(values: Sequence[float]) -> float:
    n = len(values)
    mid = n // 2
    return float(values[mid]) if n % 2 else 0.5 * (values[mid - 1] + values[mid])

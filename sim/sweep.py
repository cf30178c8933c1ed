"""Sweeps: many scenario runs, in warm worker processes on one machine or on a Ray cluster.

The paper's experiment (section 6.5) was repeated from several starts and reports what
*typically* happened ("the recognition component typically took 2-4 seconds"); a sweep does
that for the simulator: one run of :func:`sim.runner.run_scenario` per (scenario, seed) pair,
each into ``OUT/<scenario name>/seed-<n>/`` (the folder rule of ``visplan run``), and a summary
of all of them. The pieces:

- :mod:`sim.sweep_work`: what a worker does with a run (it never sees a path of the driver's:
  it runs into a temporary folder of its own and sends the files back as bytes);
- :mod:`sim.sweep_local` and :mod:`sim.sweep_ray`: warm workers as local processes or Ray
  actors (results come home through Ray's object store in chunks: no shared file system);
- :mod:`sim.sweep_folder`: the output folder (refuse, ``resume`` or ``overwrite`` an earlier
  sweep; every name checked to stay inside; atomic writes);
- :mod:`sim.sweep_order`: the order runs are handed out in (the last ones longest first, by
  an estimate from the scenario and the seed);
- :mod:`sim.sweep_summary`: the rows, appended to ``summary.jsonl`` as runs finish, and
  ``summary.json``, ``.csv``, ``.png`` written at the end.

The driver (:func:`run_sweep`) streams the runs: it holds no list of them and no report, so its
memory stays flat however many runs there are. A run whose worker dies (a crashed process, a
lost Ray node) is retried elsewhere, at most ``retries`` more times, and its row says so
(``attempts``, ``retried``). SIGINT or SIGTERM stops the sweep at once: the workers are killed,
the runs in flight are recorded as ``interrupted``, and the summary of what was done is written
(``--resume`` completes it later). Each run's report depends only on its scenario and seed, so
the same spec gives the same reports whatever the backend and the number of workers.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim.sweep_events import Done, Event, Failed, Lost
from sim.sweep_folder import SweepFolder
from sim.sweep_order import dispatch_order, run_estimate, window
from sim.sweep_ray import import_ray
from sim.sweep_summary import (
    SUMMARY_FIELDS,
    Journal,
    Tally,
    prepare_drawing,
    read_rows,
    summary_row,
    write_summary,
)
from sim.sweep_summary import format_table as _format_counts
from sim.sweep_work import Runner, ScenarioSource, Task, crash_report, read_source
from visplan.atomic import OutputError, inside
from visplan.errors import SceneError
from visplan.scenario import Scenario, load_scenario

__all__ = [
    "BACKENDS",
    "MAX_SEEDS",
    "SUMMARY_FIELDS",
    "SweepResult",
    "SweepSpec",
    "format_table",
    "parse_seeds",
    "run_sweep",
]

#: Where runs can execute.
BACKENDS = ("local", "ray")

#: The most seeds one ``--seeds`` text may expand to (a typo such as ``0-99999999`` is an error).
MAX_SEEDS = 100_000

#: How often [s] the driver looks up from waiting (for a signal); no result depends on it.
_POLL_S = 0.2

_SEED = re.compile(r"[0-9]+", re.ASCII)


def _seed_part(text: str, part: str, whole: str) -> int:
    digits = text.strip()
    if not _SEED.fullmatch(digits):
        raise SceneError(
            f"--seeds: {part!r} is not an integer >= 0 (ASCII digits) or a range a-b (in {whole!r})"
        )
    return int(digits)


def parse_seeds(text: str) -> tuple[int, ...]:
    """Seeds from ``"0-9"`` (inclusive), ``"0,3,5"`` or a mix (``"0-3,7"``), in the given order.

    Only ASCII digits are seeds (``"٣"`` is refused, though Python's ``int`` reads it).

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
            f"--seeds: expected a range such as 0-9 or a list such as 0,3,5, got {text!r:.40}"
        )
    if len(text) > 10_000:
        raise SceneError(f"--seeds: {len(text)} characters; write ranges (0-999) instead")
    seeds: list[int] = []
    seen: set[int] = set()
    for part in text.split(","):
        lo, sep, hi = part.partition("-")
        a = _seed_part(lo, part.strip(), text)
        b = _seed_part(hi, part.strip(), text) if sep else a
        if b < a:
            raise SceneError(f"--seeds: {part.strip()!r}: the range ends before it starts")
        if len(seeds) + b - a + 1 > MAX_SEEDS:
            raise SceneError(f"--seeds: {text!r:.60} gives more than {MAX_SEEDS} seeds")
        for s in range(a, b + 1):
            if s in seen:
                raise SceneError(f"--seeds: seed {s} is given twice (in {text!r:.60})")
            seen.add(s)
            seeds.append(s)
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
    workers : int or None
        Warm worker processes (local) or Ray actors; None: one per CPU (of this machine, or of
        the Ray cluster).
    backend : str
        ``"local"`` (worker processes) or ``"ray"``.
    ray_address : str or None
        A Ray cluster's address (``"127.0.0.1:6379"``, ``"ray://head:10001"``, ``"auto"``);
        None: a local Ray instance with ``workers`` CPUs. Only with ``backend="ray"``.
    resume : bool
        Complete the earlier sweep in ``out``: keep each run whose report exists and whose
        scenario and scene files and visplan version are unchanged; run the rest.
    overwrite : bool
        Remove the earlier sweep in ``out`` (its run folders and summary) first.
    retries : int
        How many more times a run whose worker or node died is tried (0-10).
    pictures : bool
        Bring ``map.png`` and the frames home too (else only ``report.json``).
    """

    scenarios: tuple[str, ...]
    seeds: tuple[int, ...]
    out: Path
    workers: int | None = 1
    backend: str = "local"
    ray_address: str | None = None
    resume: bool = False
    overwrite: bool = False
    retries: int = 2
    pictures: bool = True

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
            raise SceneError("SweepSpec.seeds: a seed is given twice")
        object.__setattr__(self, "seeds", seeds)
        if not isinstance(self.out, (str, Path)):
            raise SceneError(f"SweepSpec.out: expected a folder path, got {self.out!r}")
        object.__setattr__(self, "out", Path(self.out))
        w = self.workers
        if w is not None and (isinstance(w, bool) or not isinstance(w, int) or w < 1):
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
        if self.resume and self.overwrite:
            raise SceneError("SweepSpec: resume and overwrite exclude each other")
        r = self.retries
        if isinstance(r, bool) or not isinstance(r, int) or not 0 <= r <= 10:
            raise SceneError(f"SweepSpec.retries: expected an integer in 0-10, got {r!r}")

    def as_dict(self) -> dict[str, Any]:
        """Plain values (for ``summary.json`` and ``sweep.json``)."""
        return {
            "scenarios": list(self.scenarios),
            "seeds": list(self.seeds),
            "workers": self.workers,
            "backend": self.backend,
            "ray_address": self.ray_address,
            "retries": self.retries,
            "pictures": self.pictures,
        }


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did (no report is held: read them under ``spec.out``).

    Attributes
    ----------
    spec : SweepSpec
    runs_planned : int
        Scenarios times seeds.
    counts : dict
        ``{scenario name: {outcome: n, ..., "met": n}}`` over the runs done (outcomes
        :data:`sim.sweep_summary.ALL_OUTCOMES`).
    medians : dict
        Median detection latency [s] per scenario name (scenarios with a detection).
    wall_s : float
        The sweep's wall time [s].
    files : dict
        ``summary_json``, ``summary_csv``, ``summary_png``, ``journal``: paths written.
    interrupted : str or None
        The signal that stopped the sweep (``"SIGINT"``, ``"SIGTERM"``), or None.
    summary_error : str or None
        Why the summary files could not be written (the per-run files and the journal stay).
    retried, kept : int
        Runs retried after a lost worker; runs kept from an earlier sweep (``resume``).
    """

    spec: SweepSpec
    runs_planned: int
    counts: dict[str, dict[str, int]]
    medians: dict[str, float]
    wall_s: float
    files: dict[str, str] = field(default_factory=dict)
    interrupted: str | None = None
    summary_error: str | None = None
    retried: int = 0
    kept: int = 0

    @property
    def runs_done(self) -> int:
        """Runs with a row in the summary (interrupted ones included)."""
        return sum(c.get(o, 0) for c in self.counts.values() for o in c if o != "met")

    @property
    def all_met(self) -> bool:
        """Every planned run ran and met its scenario's expectation."""
        met = sum(c["met"] for c in self.counts.values())
        return self.interrupted is None and met == self.runs_done == self.runs_planned

    def iter_rows(self) -> Iterator[dict[str, Any]]:
        """Every run's summary row in sweep order, read back from ``summary.jsonl`` one at a
        time."""
        names = list(self.counts)
        yield from read_rows(Path(self.files["journal"]), names, self.spec.seeds)

    def rows(self) -> list[dict[str, Any]]:
        """:meth:`iter_rows` as a list (for small sweeps)."""
        return list(self.iter_rows())


def format_table(result: SweepResult) -> str:
    """A plain-text table of outcomes per scenario (what ``visplan sweep`` prints)."""
    return _format_counts(result.counts, result.medians)


# -- the driver --------------------------------------------------------------------------------


class _Stop:
    """SIGINT and SIGTERM set a flag the driver checks between waits (main thread only)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def _handler(self, signum: int, frame: Any) -> None:
        self.signum = signum

    def install(self) -> None:
        """(Re)install the handlers: Ray's ``init`` sets a SIGTERM handler of its own."""
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                old = signal.signal(s, self._handler)
                self._old.setdefault(s, old)

    def __enter__(self) -> _Stop:
        self.install()
        return self

    def __exit__(self, *exc: object) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)

    @property
    def name(self) -> str | None:
        return None if self.signum is None else signal.Signals(self.signum).name


class _Progress:
    """Runs done, outcomes so far and time left, on a terminal only (tqdm)."""

    def __init__(self, total: int, enabled: bool) -> None:
        stream = sys.stderr
        self.bar: Any = None
        if enabled and hasattr(stream, "isatty") and stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", file=stream, dynamic_ncols=True)

    def update(self, tally: Tally) -> None:
        if self.bar is not None:
            self.bar.set_postfix(tally.outcomes(), refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _sources(spec: SweepSpec) -> list[tuple[ScenarioSource, Scenario]]:
    """Every scenario loaded once here, so bad input fails before any work (and kept, for the
    dispatch order's estimates)."""
    names: dict[str, str] = {}
    out = []
    for given in spec.scenarios:
        scenario = load_scenario(given)  # SceneError: unknown or malformed
        try:
            inside(spec.out, scenario.name)
        except OutputError as exc:
            raise SceneError(f"{given}: name: {exc}") from None
        if scenario.name in names:
            raise SceneError(
                f"{given}: its scenario name {scenario.name!r} is also that of "
                f"{names[scenario.name]} (the run folders would clash)"
            )
        names[scenario.name] = given
        out.append((read_source(given, scenario.name), scenario))
    return out


def _backend(spec: SweepSpec, folder: SweepFolder, runner: Runner | None) -> Any:
    if spec.backend == "ray":
        from sim.sweep_ray import RayBackend

        return RayBackend(spec.workers, spec.ray_address, runner, pictures=spec.pictures)
    from sim.sweep_local import LocalBackend

    workers = spec.workers or max(1, os.cpu_count() or 1)
    runs = len(spec.scenarios) * len(spec.seeds)
    return LocalBackend(min(workers, runs), folder.staging, runner, pictures=spec.pictures)


class _Driver:
    """One sweep's bookkeeping: the runs to do, the journal, the counts."""

    def __init__(
        self, spec: SweepSpec, folder: SweepFolder, sources: list[tuple[ScenarioSource, Scenario]]
    ):
        self.spec = spec
        self.folder = folder
        self.sources = {s.sha256: s for s, _ in sources}
        self.scenarios = {s.sha256: sc for s, sc in sources}
        self.order = [s for s, _ in sources]
        self.tally = Tally()
        self.journal = Journal(folder.journal)
        self.progress: _Progress | None = None
        self.backend_name = spec.backend

    def dispatch(self, workers: int) -> Iterator[Task]:
        """The runs still to do in the order they are handed out: sweep order, the last ones
        longest first (:mod:`sim.sweep_order`: fewer idle workers at the end)."""
        return dispatch_order(self.tasks(), self.estimate, window(workers))

    def estimate(self, task: Task) -> float:
        """The run's expected length (:func:`sim.sweep_order.run_estimate`)."""
        return run_estimate(self.scenarios[task.key], task.seed)

    def tasks(self) -> Iterator[Task]:
        """The runs still to do, in sweep order; kept runs (``resume``) are recorded here."""
        index = 0
        for source in self.order:
            for seed in self.spec.seeds:
                kept = self.folder.kept_row(source.name, seed, source.sha256)
                if kept is not None:
                    kept["kept"] = True
                    self._record(kept)
                else:
                    yield Task(index, source.sha256, source.name, seed)
                index += 1

    def _record(self, row: dict[str, Any]) -> None:
        self.journal.append(row)
        self.tally.add(row)
        if self.progress is not None:
            self.progress.update(self.tally)

    def finish(self, task: Task, report: dict[str, Any], files: Any, node: str) -> None:
        """Write a run's files and provenance under OUT and add its row."""
        row = summary_row(report, retries=task.retries)
        source = self.sources[task.key]
        provenance = {
            "scenario": task.name,
            "seed": task.seed,
            "scenario_file": source.given,
            "scenario_sha256": source.sha256,
            "version": self.folder.version,
            "attempts": task.attempt,
            "retried": list(task.retries),
            "backend": self.backend_name,
            "node": node,
            "row": row,
        }
        try:
            self.folder.write_run(task.name, task.seed, files, provenance)
        except OutputError as exc:  # e.g. a full disk: the row says so, the sweep goes on
            row = {**row, "outcome": "error", "expected_met": False}
            row["reason"] = f"its files could not be written: {exc}"
        self._record(row)

    def stub(self, task: Task, outcome: str, reason: str) -> None:
        """A run that did not finish: its stub report and row."""
        report = crash_report(task, outcome, reason)
        data = (("report.json", _json_bytes(report)),)
        self.finish(task, report, data, "-")


def _json_bytes(doc: dict[str, Any]) -> bytes:
    import json

    return json.dumps(doc, indent=1).encode("utf-8")


def run_sweep(
    spec: SweepSpec, *, progress: bool = True, _runner: Runner | None = None
) -> SweepResult:
    """Run every (scenario, seed) of ``spec`` and write the summary (paper section 6.5).

    Parameters
    ----------
    spec : SweepSpec
    progress : bool
        Show a progress bar (runs done, outcomes so far, time left) when standard error is a
        terminal.

    Returns
    -------
    SweepResult
        Counts of the runs done. A run that fails (``error``, ``unreachable``,
        ``not_detected``) or whose worker crashes is recorded; the sweep goes on. After SIGINT
        or SIGTERM, ``interrupted`` names the signal and the summary covers what was done.

    Raises
    ------
    SceneError
        An unknown or malformed scenario, a scenario name that is not a plain folder name, two
        scenarios of the same name.
    OutputError
        The output folder cannot be created, or holds an earlier sweep (without ``resume`` or
        ``overwrite``) or other files.
    VisplanError
        ``backend="ray"`` without Ray installed (``pip install 'visplan[ray]'``), or a Ray
        cluster that cannot be reached.
    """
    if not isinstance(spec, SweepSpec):
        raise SceneError(f"run_sweep: expected a SweepSpec, got {type(spec).__name__}")
    if spec.backend == "ray":
        import_ray()  # fail before any work
    sources = _sources(spec)
    mode = "resume" if spec.resume else "overwrite" if spec.overwrite else "new"
    folder = SweepFolder(spec.out, mode)
    names = [s.name for s, _ in sources]
    folder.write_manifest(spec.as_dict(), names, "running")
    planned = len(sources) * len(spec.seeds)
    t0 = time.perf_counter()
    driver = _Driver(spec, folder, sources)
    with _Stop() as stop:  # kept until the summary is written: a second Ctrl-C changes nothing
        _execute(spec, folder, driver, stop, _runner, progress, planned)
        wall = time.perf_counter() - t0
        header = {
            "spec": spec.as_dict(),
            "version": folder.version,
            "wall_s": round(wall, 3),
            "runs_planned": planned,
            "interrupted": stop.name,
        }
        files = {"journal": str(folder.journal)}
        summary_error = None
        try:
            files.update(write_summary(spec.out, folder.journal, header, names, spec.seeds))
        except (OutputError, OSError) as exc:
            summary_error = str(exc)
        with contextlib.suppress(OutputError):
            folder.write_manifest(spec.as_dict(), names, "interrupted" if stop.signum else "done")
    counts = {n: driver.tally.counts[n] for n in names if n in driver.tally.counts}
    return SweepResult(
        spec,
        planned,
        counts,
        _medians(folder.journal, names, spec.seeds),
        wall,
        files,
        stop.name,
        summary_error,
        driver.tally.retried,
        driver.tally.kept,
    )


def _execute(
    spec: SweepSpec,
    folder: SweepFolder,
    driver: _Driver,
    stop: _Stop,
    runner: Runner | None,
    progress: bool,
    planned: int,
) -> None:
    """Start the workers, drive the runs, and stop the workers (killed after a signal or an
    error in the driver, when the runs in flight are recorded as interrupted)."""
    backend = None
    clean = False
    try:
        backend = _backend(spec, folder, runner)
        stop.install()  # again: Ray's init sets a SIGTERM handler of its own
        driver.progress = _Progress(planned, progress)
        _drive(driver, backend, stop)
        clean = stop.signum is None
    finally:
        if backend is not None:
            if not clean:
                why = stop.name or "an error in the driver"
                for task in backend.busy():
                    driver.stub(task, "interrupted", f"the sweep was stopped ({why})")
            backend.close(kill=not clean)
        if driver.progress is not None:
            driver.progress.close()
        driver.journal.close()
        folder.finish()


def _medians(journal: Path, names: list[str], seeds: tuple[int, ...]) -> dict[str, float]:
    values: dict[str, list[float]] = {}
    for row in read_rows(journal, names, seeds):
        lat = row.get("latency")
        if isinstance(lat, (int, float)):
            values.setdefault(row["scenario"], []).append(float(lat))
    out = {}
    for name, v in values.items():
        v.sort()
        mid = len(v) // 2
        out[name] = v[mid] if len(v) % 2 else 0.5 * (v[mid - 1] + v[mid])
    return out


def _drive(driver: _Driver, backend: Any, stop: _Stop) -> None:
    """Keep every worker busy until the runs are done or a signal arrives.

    Runs are handed out in sweep order, the last ones longest first (:mod:`sim.sweep_order`),
    so that the workers end together rather than one idling through another's long last run.

    A finished run's files are written only after its worker has been given its next task, so
    that no worker waits on the driver's disk (the order of the rows in ``summary.jsonl`` is
    that of completion either way; the summary files are in sweep order)."""
    todo = driver.dispatch(backend.workers)
    retry: deque[Task] = deque()
    exhausted = False
    tail = False
    finished: list[Event] = []  # runs done or failed, not yet written
    while stop.signum is None:
        while backend.free() > 0 and stop.signum is None:
            task = retry.popleft() if retry else None
            if task is None and not exhausted:
                task = next(todo, None)
                exhausted = task is None
            if task is None:
                break
            backend.submit(task, driver.sources[task.key])
        for event in finished:
            _handle(driver, event, retry)
        finished = []
        if exhausted and not retry:
            if not backend.busy():
                return
            # The tail: nothing left to hand out. Idle workers go now, and the driver imports
            # what the summary draws with while the last runs end (a core is free).
            backend.retire_idle()
            if not tail:
                tail = True
                with contextlib.suppress(ImportError):  # then the summary says so, as before
                    prepare_drawing()
        if not backend.alive():  # every worker (node) is gone: the rest cannot run
            for task in [*retry, *todo]:
                driver.stub(task, "error", "no worker is left to run it")
            return
        for event in backend.wait(_POLL_S):
            if isinstance(event, Lost):  # retried at once, before any new task
                _handle(driver, event, retry)
            else:
                finished.append(event)
    for event in finished:  # a signal came while they ended: they are still recorded
        _handle(driver, event, retry)


def _handle(driver: _Driver, event: Event, retry: deque[Task]) -> None:
    task = event.task
    if isinstance(event, Done):
        driver.finish(task, event.report, event.files, event.node)
    elif isinstance(event, Failed):
        driver.stub(task, "error", event.reason)
    elif isinstance(event, Lost):
        if task.attempt <= driver.spec.retries:
            retry.append(task.retried(event.reason))
        else:
            driver.stub(
                task, "error", f"worker process crashed ({task.attempt} attempts; {event.reason})"
            )

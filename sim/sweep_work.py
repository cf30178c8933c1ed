"""What a sweep's worker does with one run: the same code in a local process and a Ray actor.

The driver never sends a worker a path to read or to write. It sends a :class:`ScenarioSource`
(the scenario file's parsed YAML and its scene file's bytes, so that no file has to exist on the
worker's machine) and a :class:`Task` (which run, which attempt). The worker

1. builds the :class:`visplan.scenario.Scenario` once per source and keeps it
   (:class:`WorkerState`); :func:`sim.runner.calibrate_model` caches LILY's edge model per
   process, so a warm worker neither reloads the scene nor recalibrates (paper 6.4);
2. runs :func:`sim.runner.run_scenario` into a fresh temporary folder of its own (under
   ``staging``: the output folder's ``.staging`` for local workers, the node's temporary
   folder on a Ray node);
3. reads back every file the run wrote (``report.json``, and ``map.png`` and frames unless
   pictures are off), removes the folder, and returns them as bytes (:class:`RunOutput`).

The driver writes them under the output folder itself, so no shared file system is needed.
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from visplan.errors import SceneError
from visplan.scene import read_yaml, resolve_data_file

__all__ = [
    "RunOutput",
    "Runner",
    "ScenarioSource",
    "Task",
    "WorkerState",
    "crash_report",
    "read_source",
    "run_scenario_files",
]

#: The file name the scene gets in a worker's folder (the scenario's ``scene:`` is pointed there).
_SCENE_COPY = "scene.yaml"
_SCENARIO_COPY = "scenario.yaml"


@dataclass(frozen=True)
class ScenarioSource:
    """A scenario as shipped to workers: its parsed YAML and its scene file's bytes.

    Attributes
    ----------
    given : str
        The scenario as the user named it (``lab_west``, ``scenarios/x.yaml``).
    name : str
        The scenario's ``name:`` (the run folders' parent under the output folder).
    source : str
        How error messages name the scenario file.
    sha256 : str
        Hex digest of the scenario file's bytes followed by its scene file's bytes: a changed
        scenario or scene gives another digest (``--resume`` re-runs it).
    text : str
        The scenario file's YAML (as parsed, dumped again) with ``scene:`` pointing at the
        shipped copy of the scene.
    scene_bytes : bytes
        The scene file's content.
    """

    given: str
    name: str
    source: str
    sha256: str
    text: str
    scene_bytes: bytes


def read_source(given: str, name: str) -> ScenarioSource:
    """Read the scenario file ``given`` (a path or a shipped name) and its scene file.

    The scene is found by the scenario loader's rule (:func:`visplan.scenario.load_scenario`):
    ``scene:`` relative to the scenario file's folder when such a file exists, else a path or a
    shipped scene name.

    Raises
    ------
    SceneError
        The file cannot be found or read, or its YAML is malformed.
    """
    file = resolve_data_file(given, "scenarios")
    try:
        raw = file.read_bytes()
    except OSError as exc:
        raise SceneError(f"{given}: cannot read: {exc.strerror or exc}") from None
    data = read_yaml(file, given)
    if not isinstance(data, dict) or not isinstance(data.get("scene"), str):
        raise SceneError(f"{given}: scene: expected the name or path of a scene file")
    scene = Path(data["scene"])
    if not scene.is_absolute() and (file.parent / scene).is_file():
        scene = file.parent / scene
    scene_file = resolve_data_file(scene, "scenes")
    try:
        scene_bytes = scene_file.read_bytes()
    except OSError as exc:
        raise SceneError(
            f"{given}: scene: cannot read {scene_file}: {exc.strerror or exc}"
        ) from None
    digest = hashlib.sha256(raw + b"\0" + scene_bytes).hexdigest()
    # Parsed by visplan's strict reader above (and validated by load_scenario before this is
    # called), so dumping it again is safe; comments do not travel, the digest covers them.
    text = yaml.safe_dump({**data, "scene": _SCENE_COPY}, sort_keys=False)
    return ScenarioSource(given, name, given, digest, text, scene_bytes)


@dataclass(frozen=True)
class Task:
    """One run as a worker receives it: plain values only (picklable, fine for Ray).

    Attributes
    ----------
    index : int
        The run's place in the sweep (scenarios as given, then seeds as given).
    key : str
        The :attr:`ScenarioSource.sha256` of its scenario.
    name : str
        The scenario's name.
    seed : int
    retries : tuple of str
        Why earlier attempts of this run were lost (a worker or node died); empty at first.
    """

    index: int
    key: str
    name: str
    seed: int
    retries: tuple[str, ...] = field(default=())

    @property
    def attempt(self) -> int:
        """1 for the first attempt."""
        return len(self.retries) + 1

    def retried(self, reason: str) -> Task:
        """The next attempt, after one lost for ``reason``."""
        return replace(self, retries=(*self.retries, reason))


@dataclass(frozen=True)
class RunOutput:
    """What a worker sends back for one run: the report and every file's bytes."""

    report: dict[str, Any]
    files: tuple[tuple[str, bytes], ...]


#: What runs one scenario into a folder and returns its report (``report.json``'s content).
Runner = Callable[[Any, int, Path], dict[str, Any]]


def _run_scenario(scenario: Any, seed: int, folder: Path) -> dict[str, Any]:
    from sim.runner import run_scenario

    report: dict[str, Any] = run_scenario(scenario, folder, seed=seed).to_dict()
    return report


class WorkerState:
    """A warm worker's memory: each scenario built once, reused across runs.

    Parameters
    ----------
    runner : callable, optional
        ``runner(scenario, seed, folder) -> report`` (default: :func:`sim.runner.run_scenario`);
        tests pass stand-ins.
    pictures : bool
        Ship ``map.png`` and the frames too (else only ``report.json``).
    """

    def __init__(self, runner: Runner | None = None, *, pictures: bool = True) -> None:
        self.runner: Runner = runner or _run_scenario
        self.pictures = pictures
        self._scenarios: dict[str, Any] = {}

    def scenario(self, source: ScenarioSource, staging: Path) -> Any:
        """The :class:`Scenario` of ``source``, built on first use (the scene written once)."""
        got = self._scenarios.get(source.sha256)
        if got is None:
            from visplan.scenario import load_scenario

            folder = Path(tempfile.mkdtemp(prefix="scenario-", dir=staging))
            try:
                (folder / _SCENE_COPY).write_bytes(source.scene_bytes)
                (folder / _SCENARIO_COPY).write_text(source.text, encoding="utf-8")
                got = load_scenario(folder / _SCENARIO_COPY)
            finally:
                shutil.rmtree(folder, ignore_errors=True)
            self._scenarios[source.sha256] = got
        return got

    def run(self, task: Task, source: ScenarioSource, staging: str | Path | None) -> RunOutput:
        """Run ``task`` in a temporary folder under ``staging`` (None: the system's) and read
        its files back; the folder is removed."""
        root = Path(staging) if staging is not None else Path(tempfile.gettempdir())
        root.mkdir(parents=True, exist_ok=True)
        scenario = self.scenario(source, root)
        folder = Path(tempfile.mkdtemp(prefix=f"run-{task.index}-", dir=root))
        try:
            report = self.runner(scenario, task.seed, folder)
            files = []
            for path in sorted(folder.iterdir()):
                if not path.is_file():
                    continue
                if not self.pictures and path.name != "report.json":
                    continue
                files.append((path.name, path.read_bytes()))
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        return RunOutput(report, tuple(files))


def run_scenario_files(
    task: Task,
    source: ScenarioSource,
    staging: str | Path | None = None,
    *,
    runner: Runner | None = None,
    pictures: bool = True,
) -> RunOutput:
    """One run with a cold :class:`WorkerState` (for callers that run a single task)."""
    return WorkerState(runner, pictures=pictures).run(task, source, staging)


def crash_report(task: Task, outcome: str, reason: str) -> dict[str, Any]:
    """The report of a run that did not finish (``error`` or ``interrupted``), in the shape of
    :class:`sim.runner.RunReport`'s."""
    return {
        "scenario": task.name,
        "seed": task.seed,
        "outcome": outcome,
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

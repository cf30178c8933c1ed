"""The Ray backend's driver side and its headless settings, on a stand-in for ``ray``.

What is checked, and against what:

- the headless options reach ``ray start`` (the tests' and the benchmark's cluster) and the
  local ``ray.init`` of :class:`sim.sweep_ray.RayBackend`: against a hand-written list of flags
  and settings, and each flag against ``ray start --help`` of the installed Ray, each ``RAY_``
  setting against the names compiled into Ray's core (a misspelt one would be silently ignored);
- the driver does not busy-poll: on a stand-in ``ray`` with a clock of its own, every
  ``ray.wait`` either returns a finished run (or a placed actor) or waits its whole timeout,
  and there is one call per finished run, not two;
- a finished run's worker gets its next task before the driver writes the run's files;
- a run's files come home with its report (no second call to the actor) when they fit in one
  chunk, and in chunks otherwise; byte for byte either way (oracle: the bytes the stand-in
  runner wrote, made from the seed by a rule of its own).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

import sim.sweep
import sim.sweep_ray
from sim.sweep import SweepSpec, run_sweep
from sim.sweep_events import Done
from sim.sweep_folder import SweepFolder
from sim.sweep_ray import RayBackend
from sim.sweep_ray_options import HEADLESS_ENV, start_command
from sim.sweep_work import Task, read_source

TESTS = Path(__file__).resolve().parent


def _payload(seed: int, n: int) -> bytes:
    return bytes((seed * 13 + i * 5) % 253 for i in range(n))


def picture_runner(scenario: Any, seed: int, folder: Path) -> dict[str, Any]:
    """A stand-in run: a report and a ``map.png`` of 3,000 + 100 x seed bytes."""
    report = {"scenario": scenario.name, "seed": seed, "outcome": "detected"}
    (folder / "report.json").write_text(json.dumps(report))
    (folder / "map.png").write_bytes(_payload(seed, 3000 + 100 * seed))
    return report


# -- a stand-in for ray ------------------------------------------------------------------------


class _Ref:
    def __init__(self, value: Any, at: float) -> None:
        self.value = value
        self.at = at  # the stand-in clock's time [s] at which the object is ready


class _TaskError(Exception):
    pass


class _Method:
    def __init__(self, actor: _Actor, name: str) -> None:
        self.actor = actor
        self.name = name

    def options(self, **kw: Any) -> _Method:
        return self

    def remote(self, *args: Any) -> Any:
        return self.actor.call(self.name, args)


class _Actor:
    """Runs its calls at once, in this process, and stamps them with the stand-in clock: a run
    takes ``duration(seed)`` stand-in seconds after the actor's previous call ends."""

    def __init__(self, ray: FakeRay, instance: Any) -> None:
        self.ray = ray
        self.instance = instance
        self.free_at = ray.clock + 0.5  # placing the actor takes half a second

    def __getattr__(self, name: str) -> _Method:
        return _Method(self, name)

    def call(self, name: str, args: tuple[Any, ...]) -> Any:
        start = max(self.ray.clock, self.free_at)
        if name == "ready":
            return _Ref("node-a:/tmp", self.free_at)
        if name == "run":
            task, source = args
            self.ray.runs_submitted += 1
            self.free_at = start + self.ray.duration(task.seed)
            return _Ref(self.instance.run(task, source.value), self.free_at)
        if name == "stream":
            self.ray.streams += 1
            return iter([_Ref(piece, start) for piece in self.instance.stream()])
        raise AssertionError(name)


class FakeRay:
    """The few calls of ``ray`` that :class:`RayBackend` makes, on a clock of its own."""

    def __init__(self, duration: Any = lambda seed: 1.0 + 0.3 * seed) -> None:
        self.duration = duration
        self.clock = 0.0
        self.initialized = False
        self.inits: list[tuple[dict[str, Any], dict[str, str | None]]] = []
        self.waits: list[tuple[float | None, int, float]] = []  # (timeout, ready, clock moved)
        self.runs_submitted = 0
        self.streams = 0
        self.exceptions = SimpleNamespace(RayTaskError=_TaskError)

    def is_initialized(self) -> bool:
        return self.initialized

    def init(self, **kw: Any) -> None:
        self.inits.append((kw, {k: os.environ.get(k) for k in HEADLESS_ENV}))
        self.initialized = True

    def shutdown(self) -> None:
        self.initialized = False

    def cluster_resources(self) -> dict[str, float]:
        return {"CPU": 2.0}

    def nodes(self) -> list[dict[str, Any]]:
        return [{"Alive": True, "Resources": {"CPU": 1.0}}]

    def put(self, obj: Any) -> _Ref:
        return _Ref(obj, self.clock)

    def remote(self, **opts: Any) -> Any:
        ray = self

        def wrap(cls: Any) -> Any:
            return SimpleNamespace(remote=lambda *args: _Actor(ray, cls(*args)))

        return wrap

    def wait(
        self, refs: list[_Ref], *, num_returns: int = 1, timeout: float | None = None
    ) -> tuple[list[_Ref], list[_Ref]]:
        if len(self.waits) > 10_000:  # far more than any sweep here needs: a busy loop
            raise AssertionError("ray.wait called over and over: the driver busy-polls")
        before = self.clock
        ready = [r for r in refs if r.at <= self.clock]
        if not ready:
            first = min(r.at for r in refs)
            if timeout is None or self.clock + timeout >= first:
                self.clock = max(self.clock, first)
            else:
                self.clock += timeout
            ready = [r for r in refs if r.at <= self.clock]
        ready = ready[:num_returns]
        self.waits.append((timeout, len(ready), self.clock - before))
        return ready, [r for r in refs if r not in ready]

    def get(self, ref: _Ref) -> Any:
        return ref.value

    def kill(self, actor: Any, no_restart: bool = True) -> None:
        pass


@pytest.fixture
def fake_ray(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeRay]:
    fake = FakeRay()
    monkeypatch.setattr(sim.sweep, "import_ray", lambda: fake)
    monkeypatch.setattr(sim.sweep_ray, "import_ray", lambda: fake)
    for name in HEADLESS_ENV:
        monkeypatch.delenv(name, raising=False)
    yield fake


def _ray_sweep(tmp_path: Path, seeds: range, workers: int = 2) -> Any:
    spec = SweepSpec(("lab_east",), tuple(seeds), tmp_path / "out", workers=workers, backend="ray")
    return run_sweep(spec, progress=False, _runner=picture_runner)


# -- the headless settings ---------------------------------------------------------------------

#: The settings, written out here by hand (the oracle for sim.sweep_ray_options).
FLAGS_EVERY_NODE = {"--disable-usage-stats", "--include-log-monitor=false"}
ENV = {
    "RAY_USAGE_STATS_ENABLED": "0",
    "RAY_enable_metrics_collection": "0",
    "RAY_event_stats": "0",
    "RAY_enable_task_events": "0",
}


def test_the_headless_options_reach_ray_start(tmp_path: Path) -> None:
    sys.path.insert(0, str(TESTS))
    from ray_cluster import LocalRayCluster

    cluster = LocalRayCluster(tmp_path, nodes=2)
    head = cluster.node_args(0, tmp_path / "node-0")
    worker = cluster.node_args(1, tmp_path / "node-1")
    assert FLAGS_EVERY_NODE | {"--include-dashboard=false", "--head"} <= set(head)
    assert set(worker) >= FLAGS_EVERY_NODE and "--head" not in worker
    for node_env in (cluster.env(tmp_path), cluster.env()):  # the nodes' and the driver's
        assert {k: node_env.get(k) for k in ENV} == ENV
    assert all(f"{k}={v}" in start_command(head=True, cpus=2) for k, v in ENV.items())


def test_every_option_is_one_the_installed_ray_knows() -> None:
    import ray._raylet

    ray_cli = str(Path(sys.executable).with_name("ray"))
    help_text = subprocess.run(
        [ray_cli, "start", "--help"], capture_output=True, text=True, check=True
    ).stdout
    for flag in (*FLAGS_EVERY_NODE, "--include-dashboard=false"):
        assert flag.split("=")[0] + " " in help_text, flag
    # RAY_<name> sets Ray's system configuration entry <name>: the names are compiled in
    core = Path(ray._raylet.__file__).read_bytes()
    for key in ENV:
        if key != "RAY_USAGE_STATS_ENABLED":  # read by Ray's Python side (usage_lib)
            assert b"\0" + key.removeprefix("RAY_").encode() + b"\0" in core, key
    usage = Path(ray.__file__).parent / "_common" / "usage" / "usage_constants.py"
    assert "RAY_USAGE_STATS_ENABLED" in usage.read_text()


def test_a_local_ray_instance_is_started_headless(fake_ray: FakeRay, tmp_path: Path) -> None:
    backend = RayBackend(2, None, picture_runner)
    backend.close(kill=True)
    ((kwargs, env_then),) = fake_ray.inits
    assert kwargs == {"num_cpus": 2, "include_dashboard": False, "log_to_driver": False}
    assert env_then == ENV  # the processes ray.init starts inherit these
    assert not any(k in os.environ for k in ENV)  # and the driver's environment is as it was


def test_a_given_cluster_is_joined_as_it_is(fake_ray: FakeRay) -> None:
    RayBackend(None, "127.0.0.1:1", picture_runner).close(kill=True)
    ((kwargs, env_then),) = fake_ray.inits
    assert kwargs == {"address": "127.0.0.1:1", "log_to_driver": False}
    assert set(env_then.values()) == {None}


# -- the driver --------------------------------------------------------------------------------


def test_the_driver_waits_instead_of_polling(fake_ray: FakeRay, tmp_path: Path) -> None:
    result = _ray_sweep(tmp_path, range(7))
    assert result.runs_done == 7
    productive = [w for w in fake_ray.waits if w[1] > 0]
    idle = [w for w in fake_ray.waits if w[1] == 0]
    # a wait that found nothing waited its whole timeout (which is > 0) on the stand-in clock
    assert all(t is None or (t > 0 and moved == pytest.approx(t)) for t, _, moved in idle)
    assert all(t is None or t > 0 for t, _, _ in fake_ray.waits)
    # one call for each finished run or placed actor, no second look
    assert len(productive) == 7 + 2


def test_a_worker_gets_its_next_task_before_the_files_are_written(
    fake_ray: FakeRay, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    submitted_at_write: list[int] = []
    real = SweepFolder.write_run

    def spy(self: SweepFolder, *args: Any, **kw: Any) -> Any:
        submitted_at_write.append(fake_ray.runs_submitted)
        return real(self, *args, **kw)

    monkeypatch.setattr(SweepFolder, "write_run", spy)
    _ray_sweep(tmp_path, range(6))
    # the k-th write (k = 1, 2, ...) comes after the runs of both actors' next tasks were sent
    assert submitted_at_write == [min(6, k + 2) for k in range(1, 7)]


def test_files_come_with_the_report_when_they_fit(fake_ray: FakeRay, tmp_path: Path) -> None:
    _ray_sweep(tmp_path, range(4))
    assert fake_ray.streams == 0  # no second call to an actor
    for seed in range(4):
        folder = tmp_path / "out" / "lab-east" / f"seed-{seed}"
        assert (folder / "map.png").read_bytes() == _payload(seed, 3000 + 100 * seed)
        assert json.loads((folder / "report.json").read_text())["seed"] == seed


@pytest.mark.parametrize(("chunk", "streams"), [(1000, 1), (10**6, 0)])
def test_bigger_files_come_in_chunks(fake_ray: FakeRay, chunk: int, streams: int) -> None:
    source = read_source("lab_east", "lab-east")
    backend = RayBackend(1, None, picture_runner, chunk_bytes=chunk)
    try:
        while not backend.free():
            backend.wait(1.0)
        with tempfile.TemporaryDirectory() as tmp:
            os.environ["TMPDIR"] = tmp  # the stand-in actor's run folders
            try:
                backend.submit(Task(0, source.sha256, "lab-east", 3), source)
                (event,) = backend.wait(10.0)
            finally:
                del os.environ["TMPDIR"]
    finally:
        backend.close(kill=True)
    assert isinstance(event, Done)
    assert dict(event.files)["map.png"] == _payload(3, 3300)
    assert fake_ray.streams == streams

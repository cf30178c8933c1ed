"""The Ray backend's file transfer (:class:`sim.sweep_ray.RayBackend`) on a real local Ray
instance: files larger than a chunk come home through the object store in several pieces and are
put back together byte for byte; an empty file arrives empty; a run that raises in its actor is a
failed run and the actor stays in use.

Oracle: the bytes the stand-in runner wrote, made here from the seed by a rule of their own.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from sim.sweep_events import Done, Failed
from sim.sweep_ray import RayBackend
from sim.sweep_work import Task, read_source

pytestmark = pytest.mark.slow

CHUNK = 1000  # bytes: far below the files' sizes


def _payload(seed: int, n: int) -> bytes:
    return bytes((seed * 31 + i * 7) % 251 for i in range(n))


def chunky_runner(scenario: Any, seed: int, folder: Path) -> dict[str, Any]:
    """Writes a 10,500-byte picture, an empty file and a report; seed 9 raises."""
    if seed == 9:
        raise ValueError("nine is refused")
    report = {"scenario": scenario.name, "seed": seed, "outcome": "detected"}
    (folder / "report.json").write_text(json.dumps(report))
    (folder / "map.png").write_bytes(_payload(seed, 10_500))
    (folder / "empty.png").write_bytes(b"")
    return report


@pytest.fixture
def backend() -> Any:
    import ray
    import ray.cloudpickle

    # the stand-in runner travels by value: Ray's workers cannot import this test module
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    b = RayBackend(1, None, chunky_runner, chunk_bytes=CHUNK)
    try:
        yield b
    finally:
        b.close(kill=True)


def _events(b: RayBackend, n: int) -> list[Any]:
    got: list[Any] = []
    deadline = time.monotonic() + 300  # a guard against a hang, not a speed limit
    while len(got) < n and time.monotonic() < deadline:
        got += b.wait(0.2)
    return got


def test_files_come_home_in_chunks_byte_for_byte(backend: RayBackend) -> None:
    source = read_source("lab_east", "lab-east")
    _events(backend, 0)
    deadline = time.monotonic() + 300
    while backend.free() == 0 and time.monotonic() < deadline:
        backend.wait(0.2)  # the actor is being placed
    for seed in (4, 9, 5):
        backend.submit(Task(seed, source.sha256, "lab-east", seed), source)
        (event,) = _events(backend, 1)
        if seed == 9:
            assert isinstance(event, Failed)
            assert event.reason == "ValueError: nine is refused"
            continue
        assert isinstance(event, Done)
        files = dict(event.files)
        assert sorted(files) == ["empty.png", "map.png", "report.json"]
        assert files["map.png"] == _payload(seed, 10_500)
        assert files["empty.png"] == b""
        assert json.loads(files["report.json"]) == event.report
        assert event.report["seed"] == seed

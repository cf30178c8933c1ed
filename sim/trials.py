"""Recognition trials: many seeded runs over a matrix of conditions, judged by ground truth.

The paper's one experimental claim (section 6.5) is that TOMMY never reported a false match,
neither with the doorway empty nor with people in it, from two starts. :func:`matrix` builds
the conditions to test that claim against: where TOMMY starts (both lab starts, the office's
side room, the seminar room), when LILY arrives (before TOMMY watches, or while it does),
what else is there (nobody, people in any clothes, copies of LILY), and how good the camera is
(clean, moderate and strong noise). :func:`run_trials` runs ``(condition, seed)`` pairs in
worker processes (each run's conditions drawn from its seed within the condition's ranges),
and :func:`tabulate` counts, by ground truth, false matches, detections, misses and the latency
after LILY is in position.

A run is a **false match** when the detection came while LILY's base did not reach the goal; a
**miss** when LILY came to rest in the goal during the watch and was not detected by its end.
Runs stop at the detection (``until="detection"``): the approach is not what is measured.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from collections.abc import Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from visplan.scenario import (
    CameraNoise,
    DecoySettings,
    PersonSettings,
    Scenario,
    load_scenario,
)
from visplan.schema import Span

__all__ = ["NOISE_LEVELS", "Condition", "Trial", "matrix", "run_trials", "tabulate"]

#: The camera's imperfections at three levels (``visplan.scenario.CameraNoise``).
NOISE_LEVELS: dict[str, CameraNoise] = {
    "clean": CameraNoise(),
    "moderate": CameraNoise(
        sigma=Span(1.0, 3.0),
        gain=Span(0.85, 1.15),
        bias=Span(-10.0, 10.0),
        blur=Span(0.0, 0.6),
        flicker=0.02,
    ),
    "strong": CameraNoise(
        sigma=Span(4.0, 8.0),
        gain=Span(0.7, 1.3),
        bias=Span(-25.0, 25.0),
        blur=Span(0.5, 1.2),
        flicker=0.05,
    ),
}

#: Where TOMMY starts: the shipped scenario each start comes from.
STARTS = {
    "lab-west": "lab_west",
    "lab-east": "lab_east",
    "office": "office_side_room",
    "seminar": "seminar_watch",
}


@dataclass(frozen=True)
class Condition:
    """One cell of the matrix: a start, LILY's arrival, the distractors and the camera."""

    start: str
    arrival: str
    distractors: str
    noise: str

    @property
    def label(self) -> str:
        return f"{self.start}/{self.arrival}/{self.distractors}/{self.noise}"


@dataclass(frozen=True)
class Trial:
    """One run's verdict, by ground truth."""

    condition: Condition
    seed: int
    outcome: str
    false_match: bool
    detected: bool
    missed: bool
    latency: float | None  # [s] after LILY was in position and watched; 0 if seen before
    in_position: bool  # she came to rest in the goal during the watch (or was seen there)
    reason: str
    wall_s: float


def matrix(
    starts: Iterable[str] = tuple(STARTS),
    arrivals: Iterable[str] = ("before", "during"),
    distractors: Iterable[str] = ("none", "people", "decoys"),
    noises: Iterable[str] = tuple(NOISE_LEVELS),
) -> list[Condition]:
    """Every combination of the given settings."""
    return [
        Condition(s, a, d, n) for s in starts for a in arrivals for d in distractors for n in noises
    ]


def scenario_for(condition: Condition) -> Scenario:
    """The scenario of a condition: the start's shipped scenario, with LILY's arrival, the
    distractors and the camera of the condition (every range drawn by each run's seed)."""
    base = load_scenario(STARTS[condition.start])
    assert base.lily is not None
    scene = base.scene
    from visplan.conditions import nearest_door

    door = nearest_door(scene, base.goal)
    # LILY: arriving before TOMMY watches (as it sets off), or while it watches (after its
    # drive, which takes 15-40 s of simulated time; up to 30 s later).
    start_time: float | Span = 0.0 if condition.arrival == "before" else Span(45.0, 75.0)
    lily = dataclasses.replace(base.lily, start_time=start_time, speed=Span(0.18, 0.3))
    people: tuple[PersonSettings, ...] = ()
    decoys: tuple[DecoySettings, ...] = ()
    if condition.distractors == "people":
        people = (
            PersonSettings(
                "visitor",
                "through-door",
                start_time=Span(2.0, 20.0),
                door=door.name,
                inside=1.0,
                clothing="random",
                height=Span(1.55, 1.9),
            ),
            PersonSettings(
                "fan",
                "stop-in-door",
                start_time=Span(5.0, 25.0),
                door=door.name,
                wait=5.0,
                depth=-0.4,
                clothing="lily",
            ),
        )
        if condition.arrival == "before":
            # People must not stand where LILY stops (she would take it for TOMMY's bump):
            # with LILY in place first, they walk past outside the door only.
            people = tuple(
                dataclasses.replace(p, kind="through-door", inside=0.0, outside=1.6) for p in people
            )
    elif condition.distractors == "decoys":
        decoys = _decoys(base)
    noise = dataclasses.replace(base.noise, camera=NOISE_LEVELS[condition.noise])
    limits = dataclasses.replace(base.limits, watch_s=90.0, sim_s=220.0, wall_s=600.0)
    return dataclasses.replace(
        base,
        name=f"trial-{condition.start}-{condition.arrival}-{condition.distractors}-{condition.noise}",
        lily=lily,
        people=people,
        decoys=decoys,
        noise=noise,
        limits=limits,
    )


def _decoys(base: Scenario) -> tuple[DecoySettings, ...]:
    """Copies of LILY in the corridor behind the door and in the room beside the goal."""
    from visplan.conditions import door_normal, nearest_door

    scene = base.scene
    door = nearest_door(scene, base.goal)
    n = door_normal(scene, door)
    mx, my = door.midpoint
    inward = math.atan2(-n[1], -n[0])
    t = (-n[1], n[0])  # along the door
    goal = scene.region(base.goal)
    env = scene.environment
    corridor = (mx + 1.5 * n[0] + 0.25 * t[0], my + 1.5 * n[1] + 0.25 * t[1], inward)
    out = [DecoySettings("twin-corridor", "lily", corridor)]
    c = goal.centroid
    for side in (1.0, -1.0):  # beside the goal, along the door, where there is room
        for d in (0.75, 0.9, 1.05):
            x, y = c.x + side * d * t[0], c.y + side * d * t[1]
            if env.disc_is_free(x, y, 0.3):
                out.append(DecoySettings("twin-room", "lily", (x, y, inward)))
                break
        if len(out) > 1:
            break
    return tuple(out)


def _judge(condition: Condition, seed: int, doc: dict[str, Any]) -> Trial:
    det = doc.get("detection", {})
    truth = doc.get("truth", {})
    at = truth.get("at_detection") or {}
    detected = doc.get("outcome") == "detected"
    false_match = bool(det.get("false_matches", 0)) or (detected and not at.get("lily_in_goal"))
    in_position = truth.get("lily_in_position") is not None
    watch_end = det.get("watch_start")
    missed = (not detected) and in_position and watch_end is not None
    latency = det.get("latency")
    if detected and latency is None and truth.get("lily_reached_goal") is not None:
        latency = 0.0  # recognized in the goal before she came to rest there
    elif latency is not None:
        latency = max(0.0, float(latency))
    return Trial(
        condition=condition,
        seed=seed,
        outcome=str(doc.get("outcome")),
        false_match=false_match,
        detected=detected and not false_match,
        missed=missed,
        latency=latency,
        in_position=in_position or (detected and latency is not None),
        reason=str(doc.get("reason", "")),
        wall_s=float(doc.get("timing", {}).get("wall_s", 0.0)),
    )


def _one(job: tuple[Condition, int, str, str]) -> Trial:
    condition, seed, folder, rule = job
    from sim.runner import run_scenario

    scenario = scenario_for(condition)
    if rule == "paper":  # the paper's own rule, for comparison: no sensing, no footprint
        scenario = dataclasses.replace(
            scenario,
            name=scenario.name + "-paper",
            planner=dataclasses.replace(scenario.planner, sensing="paper"),
            vision=dataclasses.replace(scenario.vision, rule="paper"),
        )
    out = Path(folder) / rule / condition.label.replace("/", "-") / f"seed-{seed}"
    report = run_scenario(scenario, out, seed=seed, until="detection")
    return _judge(condition, seed, report.to_dict())


def run_trials(
    jobs: Iterable[tuple[Condition, int]],
    *,
    workers: int = 2,
    folder: str | Path | None = None,
    rule: str = "footprint",
) -> Iterator[Trial]:
    """Run ``(condition, seed)`` pairs in ``workers`` processes; the trials as they finish (in
    the order given). Reports go to ``folder`` (a temporary folder by default). ``rule``:
    ``footprint`` (the shipped rule and the sensing-aware planner) or ``paper`` (the paper's
    translation-only match from the paper's viewpoint, for comparison)."""
    tmp = None
    if folder is None:
        tmp = tempfile.TemporaryDirectory(prefix="visplan-trials-")
        folder = tmp.name
    items = [(c, s, str(folder), rule) for c, s in jobs]
    try:
        if workers <= 1:
            for job in items:
                yield _one(job)
        else:
            import multiprocessing

            ctx = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
                yield from pool.map(_one, items)
    finally:
        if tmp is not None:
            tmp.cleanup()


def tabulate(trials: Iterable[Trial], by: str = "condition") -> list[dict[str, Any]]:
    """Rows of counts by ``by`` (``condition``, or one of its fields: ``start``, ``arrival``,
    ``distractors``, ``noise``), plus a last row over everything: runs, false matches,
    detections, misses, runs where LILY never came to rest in the goal, median and 95th
    percentile latency [s]."""
    groups: dict[str, list[Trial]] = {}
    everything: list[Trial] = []
    for t in trials:
        key = t.condition.label if by == "condition" else str(getattr(t.condition, by))
        groups.setdefault(key, []).append(t)
        everything.append(t)
    rows = [_row(k, v) for k, v in groups.items()]
    rows.append(_row("all", everything))
    return rows


def _row(key: str, trials: list[Trial]) -> dict[str, Any]:
    lat = [t.latency for t in trials if t.detected and t.latency is not None]
    return {
        "condition": key,
        "runs": len(trials),
        "false_matches": sum(t.false_match for t in trials),
        "detections": sum(t.detected for t in trials),
        "misses": sum(t.missed for t in trials),
        "lily_not_in_position": sum(not t.in_position for t in trials),
        "median_latency_s": float(np.median(lat)) if lat else None,
        "p95_latency_s": float(np.percentile(lat, 95)) if lat else None,
    }


def default_workers() -> int:
    """Worker processes for trials: the machine's cores, at most 2 (PyBullet is single-core)."""
    return max(1, min(2, os.cpu_count() or 1))

"""Benchmark of whole scenario runs (``visplan run``; paper section 6) against their floor.

For each of the lab's two starts and three seeds, prints the run's wall time, simulated time,
real-time factor, frames grabbed and the vision loop's cost per frame; and beside it the
**floor**: the same world (the same scene, TOMMY, and LILY from the time she arrives in the
run, the same camera and its noise) stepped for the same simulated time with nothing but the
physics, and the same number of frames rendered (the watch's and the centring frame). Two
ratios: run / floor, with the report's ``timing.wall_s`` (from the start of the run to its
report, before its files are written), and the whole call / floor, with ``map.png``, the
frames and ``report.json`` written: what the run adds to the simulator itself (planning,
behaviours, the footprint search, recorders, the report and the map). Wall times on a shared
machine are noisy: each case runs a few times, run and floor one after the other, and the
fastest of each is kept.

Run: ``python benchmarks/bench_run.py [REPEAT]`` (three repetitions by default; a few minutes).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from sim.calibration import camera_spec, target_model
from sim.report import RunReport
from sim.robots import LILY, TOMMY
from sim.runner import run_scenario
from sim.world import World
from visplan.conditions import draw_conditions
from visplan.scenario import load_scenario


def floor(name: str, seed: int, sim_s: float, frames: int) -> float:
    """Wall time [s] of the bare simulator for the same simulated time and frames.

    The same world as the run's (scene, TOMMY with the camera and its noise, the light); LILY
    appears at the start time the seed drew for her, as in the run (never, if the run has no
    LILY); ``frames`` renders spread over the time. Nothing else: no plan, no behaviour, no
    vision, no recorder.
    """
    sc = load_scenario(name)
    c = draw_conditions(sc, seed)
    cam = camera_spec(sc)
    t0 = time.perf_counter()
    with World(sc.scene, seed=seed, lighting=c.lighting) as w:
        tommy = w.add_robot(TOMMY.with_camera(cam), c.tommy_start, camera_noise=c.camera)
        lily_at = c.lily_start_time if c.lily_start is not None else None
        steps = round(sim_s / w.time_step)
        every = max(1, steps // max(frames, 1))
        grabbed = 0
        for i in range(steps):
            if lily_at is not None and w.time >= lily_at - 1e-9:
                assert c.lily_start is not None
                w.add_robot(LILY, c.lily_start)
                lily_at = None
            w.step()
            if i % every == 0 and grabbed < frames:
                assert tommy.camera is not None
                tommy.camera.capture()
                grabbed += 1
    return time.perf_counter() - t0


def renders(report: RunReport) -> int:
    """Frames the run rendered: the watch's, and the one after centring on LILY."""
    return int(report.timing["frames"]) + ("frame-centred.png" in report.files["frames"])


def main(repeat: int = 3) -> None:
    """Each case ``repeat`` times, the run and its floor one after the other; the fastest of
    each is kept (another job on the machine only ever slows a repetition down)."""
    target_model(camera_spec(load_scenario("lab_west")), 4.0)  # calibrated once, as a warm run
    ratios, wholes = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("lab_west", "lab_east"):
            for seed in (0, 1, 2):
                walls, whole_s, bases = [], [], []
                for _ in range(repeat):
                    t0 = time.perf_counter()
                    report = run_scenario(
                        load_scenario(name), Path(tmp) / f"{name}-{seed}", seed=seed
                    )
                    whole_s.append(time.perf_counter() - t0)  # with the map, frames, report
                    t = report.timing
                    walls.append(t["wall_s"])
                    bases.append(floor(name, seed, t["sim_s"], renders(report)))
                wall, whole, base = min(walls), min(whole_s), min(bases)
                frames = int(t["frames"])
                ratio = wall / base
                ratios.append(ratio)
                wholes.append(whole / base)
                print(
                    f"{name:9s} seed {seed}  {report.outcome:12s} wall {wall:6.2f} s  "
                    f"sim {t['sim_s']:6.1f} s  ({t['sim_s'] / wall:5.1f}x real time)  "
                    f"frames {frames:4d}  watch {1e3 * t['vision_s'] / max(frames, 1):5.1f} "
                    f"ms/frame  floor {base:6.2f} s  run/floor {ratio:4.2f}  with files "
                    f"{whole:5.2f} s, {whole / base:4.2f}x",
                    flush=True,
                )
    print(
        f"\nrun / floor (fastest of {repeat} each): median {statistics.median(ratios):.2f}, "
        f"range {min(ratios):.2f}-{max(ratios):.2f}; with the files written (map.png, frames, "
        f"report.json): median {statistics.median(wholes):.2f}, range {min(wholes):.2f}-"
        f"{max(wholes):.2f} (goal: at most 1.3)"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
